"""FrameSplitter (autopilot/mavlink/framing.py): a byte stream cut anywhere gives back the same frames."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink import codec
from autopilot.mavlink.framing import FrameSplitter

M = mavlink


def frames() -> list[bytes]:
    mav = M.MAVLink(None, 1, 51)
    signer = M.MAVLink(None, 1, 51)
    signer.signing.secret_key = bytes(range(32))
    signer.signing.sign_outgoing = True
    sensor = M.MAVLink_hil_sensor_message(2000, 0.0, 0.0, -9.81, 0, 0, 0, 0.2, 0, 0.4, 1013.25, 0, 0, 15, 0x1BFF, 0)
    return [
        bytes(sensor.pack(mav)),
        bytes(sensor.pack(mav, force_mavlink1=True)),
        bytes(sensor.pack(signer)),
        bytes(M.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(mav)),
        codec.encode_hil_actuator_controls(3, 1, 1, 4000, [0.5] * 16, 128, 1),
    ]


FRAMES = frames()


def feed_in_pieces(splitter: FrameSplitter, stream: bytes, cuts: list[int]) -> list[bytes]:
    out: list[bytes] = []
    last = 0
    for c in sorted(set(cuts)) + [len(stream)]:
        out += splitter.feed(stream[last:c])
        last = c
    return out


@settings(max_examples=200, deadline=None)
@given(order=st.lists(st.integers(0, len(FRAMES) - 1), min_size=1, max_size=12),
       cuts=st.lists(st.integers(0, 12 * 90), max_size=20))
def test_frames_come_back_whole_and_in_order_wherever_the_stream_is_cut(order, cuts):
    stream = b"".join(FRAMES[i] for i in order)
    got = feed_in_pieces(FrameSplitter(), stream, [c for c in cuts if c < len(stream)])
    assert got == [FRAMES[i] for i in order]


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_junk_between_frames_comes_out_as_separate_runs_and_the_frames_still_do(seed):
    rng = random.Random(seed)
    parts, want = [], []
    for _ in range(8):
        junk = rng.randbytes(rng.randint(0, 30))
        f = rng.choice(FRAMES)
        parts += [junk, f]
        want.append(f)
    # A false magic byte in the last junk may claim a frame longer than what follows: the stream goes on,
    # and 280 bytes (the longest frame) of good frames after it settle the claim.
    parts += [FRAMES[4]] * 4
    want += [FRAMES[4]] * 4
    splitter = FrameSplitter()
    stream = b"".join(parts)
    got = feed_in_pieces(splitter, stream, [rng.randint(0, 400) for _ in range(6)])
    # Nothing lost, nothing made up: every byte comes out once, in order, in a frame or a junk run.
    assert b"".join(got) == stream[:len(stream) - splitter.buffered]
    # Random junk can, rarely, hold a valid frame of its own; every real frame is there, in order.
    it = iter(got)
    assert all(any(g == f for g in it) for f in want)


def test_a_false_magic_byte_with_an_unknown_message_never_holds_good_frames_back():
    splitter = FrameSplitter()
    fake = bytes((0xFD, 200, 0, 0, 0, 1, 1, 0xEE, 0xEE, 0xEE))  # unknown id, 200-byte payload claimed
    got = splitter.feed(fake + FRAMES[0])
    assert got == [fake, FRAMES[0]]
    assert splitter.buffered == 0 and splitter.junk_bytes == len(fake)


def test_an_incomplete_frame_waits_for_the_rest_and_reset_forgets_it():
    splitter = FrameSplitter()
    assert splitter.feed(FRAMES[0][:20]) == []
    assert splitter.buffered == 20
    splitter.reset()
    assert splitter.feed(FRAMES[1]) == [FRAMES[1]]
