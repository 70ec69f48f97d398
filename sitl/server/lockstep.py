"""``python -m sitl serve`` in lockstep (the default): one physics step per HIL_ACTUATOR_CONTROLS.

After each answer the plant steps once and sends the next HIL_SENSOR. After
100 ms without one the current HIL_SENSOR is sent again (new seq, same
time_usec, time does not advance), so a restarted controller picks up. A
controller answering both the original and a resend would double-step the
plant, so after k resends of a sample, up to k further replies carrying
that sample's time_usec are dropped as duplicates. ``--speed F`` > 0 sleeps
before each HIL_SENSOR that would run ahead of F x wall time (a stall > 0.1 s
re-anchors instead of racing).

With --loss, --delay-ms, --jitter-ms or --stall-at the link is impaired in
simulated time (sitl/plant/link_fates.py SimTimeLink), created at the first armed
answer so a flight is the same from arming on: a lost sample is not sent and
the plant steps on with the command it holds, a lost answer is not applied,
a late one acts from the next step on; a stall holds samples back while the
plant integrates the command it holds, as a vehicle flies on when its IMU
goes quiet (--stall-after-arming: --stall-at counts from that first armed
answer, so a stall can be aimed at a phase of the flight).

Owns the loop and what it holds between datagrams (the acting command); the
socket, peer, heartbeat, counters and truth log are the server's
(sitl/server/serve.py), which it reaches through ``LockstepHost``
(sitl/server/loop_host.py).
"""

from __future__ import annotations

import logging
import time

from sitl.plant.link_fates import SimTimeLink
from sitl.plant.rotors import MOTORS_OFF, Motors
from sitl.plant.sensors import ImuSample
from sitl.server.config import RESEND_AFTER_S
from sitl.server.hil_messages import motors_from
from sitl.server.loop_host import LockstepHost

log = logging.getLogger(__name__)
_RECV_BYTES = 4096
_MAX_LAG_S = 0.1  # paced runs re-anchor after falling this far behind
_MAX_RTT_SAMPLES = 200_000


def lockstep(server: LockstepHost) -> None:
    """Step the plant once per answer until the duration elapses or a signal arrives."""
    _Lockstep(server).run()


class _Lockstep:
    def __init__(self, server: LockstepHost) -> None:
        self.server = server
        self.held: tuple[Motors, bool] = (MOTORS_OFF, False)  # the command acting over the step
        self.imp = server.cfg.impairment  # anchored at arming (an arming-relative stall gets its time then)

    def answered(self, motors: Motors, armed: bool) -> tuple[Motors, bool]:
        """The command acting over this step, given the answer to its sample."""
        srv = self.server
        link = srv.sim_link
        if link is None:
            if armed and self.imp.active:
                self.imp = self.imp.anchored(srv.sim.t_s)
                srv.sim_link = SimTimeLink(self.imp, srv.sim.dt_s)
            self.held = (motors, armed)
            return self.held
        link.answer((motors, armed))
        self.held = link.acting(srv.sim.k, self.held)  # type: ignore[assignment]
        return self.held

    def next_sample(self) -> ImuSample | None:
        """The next sample to send, stepping on over those the simulated-time link loses or the
        stall holds back (the plant holds its command); None when the run ends first."""
        srv = self.server
        sim, imp = srv.sim, self.imp
        while True:
            imu = sim.sample()
            link = srv.sim_link
            if imp.stalled(sim.t_s):
                srv.stats.stalled_samples += 1
            elif link is None or link.sample_reaches_controller(sim.k):
                return imu
            if link is not None:
                self.held = link.acting(sim.k, self.held)  # type: ignore[assignment]
            srv.step_plant(*self.held)
            if sim.k >= sim.n_steps:
                return None

    def run(self) -> None:
        srv = self.server
        sim, codec, stats, sock = srv.sim, srv.codec, srv.stats, srv.sock
        recv, classify, clock = sock.recvfrom, codec.classify, time.monotonic
        rtt, rtt_tx = srv.rtt_ns, srv.rtt_tx_s
        sock.settimeout(RESEND_AFTER_S)
        speed = srv.cfg.speed
        wall_per_step = sim.dt_s / speed if speed > 0.0 else 0.0
        n = sim.n_steps
        impaired = srv.cfg.impairment.active
        next_imu = self.next_sample()
        if next_imu is None:
            return
        imu = next_imu
        srv.send_sample(imu)
        last_tx = t0_wall = clock()
        resends = dup_budget = 0
        dup_time = -1
        while not srv.stop_requested:
            try:
                data, addr = recv(_RECV_BYTES)
            except TimeoutError:
                data = None
            except OSError as exc:
                log.debug("recv failed: %s", exc)
                data = None
            now = clock()
            if now >= srv.next_heartbeat_s:
                srv.heartbeat_if_due(now)
            if data is not None:
                inc = classify(data)
                if not inc.valid:
                    stats.garbage += 1
                else:
                    if addr != srv.peer:
                        srv.new_peer(addr)
                    act = inc.actuator
                    if act is not None:
                        if act.time_usec == dup_time and dup_budget > 0:
                            dup_budget -= 1
                            stats.duplicates_dropped += 1
                            continue
                        if resends == 0 and len(rtt) < _MAX_RTT_SAMPLES:
                            rtt.append(int((now - last_tx) * 1e9))
                            rtt_tx.append(last_tx)
                        motors, armed, bad = motors_from(act)
                        if bad:
                            stats.non_finite_commands += 1
                        if impaired:
                            motors, armed = self.answered(motors, armed)
                        srv.step_plant(motors, armed)
                        if sim.k >= n:
                            return
                        dup_time, dup_budget, resends = round((sim.k - 1) * sim.us_per_step), resends, 0
                        next_imu = self.next_sample() if impaired else sim.sample()
                        if next_imu is None:
                            return
                        imu = next_imu
                        if wall_per_step:
                            ahead = t0_wall + sim.k * wall_per_step - clock()
                            if ahead > 0.0:
                                time.sleep(ahead)
                            elif ahead < -_MAX_LAG_S:
                                t0_wall -= ahead
                        srv.send_sample(imu)
                        last_tx = clock()
                        continue
            if now - last_tx >= RESEND_AFTER_S:
                srv.resend_sample(imu)
                stats.resends += 1
                resends += 1
                last_tx = now
