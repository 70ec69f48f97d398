"""Live parameter changes applied to the flight core and the commander, at a control-step boundary.

The registry moved (a PARAM_SET was accepted): rebuild the typed configs from
it, retune the core in place when the controller kind is unchanged, or build
a new core around the same estimator when ATT_CTRL switched it, and give the
commander its new config. Shared by the daemon and the in-process tests.
"""

from __future__ import annotations

import logging

from autopilot.commander import Commander
from autopilot.commander_config import (altitude_gains, commander_config, controller_config, controller_kind,
                                        retune_core)
from autopilot.controller_config import ControllerConfig, build_core
from autopilot.params import ParamRegistry
from autopilot.vehicle import Vehicle

log = logging.getLogger(__name__)


def apply_param_changes(params: ParamRegistry, c: Commander, controller: ControllerConfig, vehicle: Vehicle) -> None:
    """Retune (or rebuild) the core and the commander's config from the registry's changed values."""
    changed = params.take_changes()
    cc = controller_config(params, controller)
    kind = controller_kind(params)
    if not retune_core(c.core, cc, altitude_gains(params), kind):
        q, z, vz = c.core.estimator.q, c.core.estimator.z_m, c.core.estimator.vz_m_s
        est = c.core.estimator
        c.core = build_core(kind, vehicle, cc, altitude_gains(params))
        c.core.estimator = est
        c.core.reanchor(reset_controller=True)
        log.info("rate controller switched to %s (q %s, z %.2f, vz %.2f)", kind, q, z, vz)
    c.cfg = commander_config(params, vehicle, controller.rate_hz)
    log.info("parameters applied: %s", ", ".join(changed))
