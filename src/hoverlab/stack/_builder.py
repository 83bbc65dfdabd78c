"""Assemble the standard Sense-Think-Act stack for a planar or 3D quadrotor in one call."""

from __future__ import annotations

from typing import Callable

import numpy as np

from .._validate import HoverlabError, choice
from ..control import Actuator, AttitudeController, LQRHover, Mixer, PositionController
from ..models import Model, PlanarQuadrotor, Quadrotor
from ..sensing import PerfectEstimator
from ..world import Disturbance, SumOfDisturbances
from ._loop import FlightLoop
from ._planning import PolicyBlock, PolicyLevel, Waypoints

#: default loop rates (Hz), from Lecture 1: attitude 500 Hz-1 kHz, position 50-100 Hz, planning 1-10 Hz
DEFAULT_RATES = {"plant": 1000.0, "world": 1000.0, "estimator": 500.0, "planner": 5.0, "position": 100.0,
                 "attitude": 500.0, "actuator": 1000.0}


def flight_stack(plant: Model, nominal: Model | None = None, *, waypoints=None, policy: Callable | None = None,
                 policy_level: PolicyLevel | str | None = None, rates: dict | None = None, sensors=(),
                 estimator=None, disturbances=(), motor_tau: float = 0.0, lqr_gain=None,
                 position_gains: dict | None = None, attitude_gains: dict | None = None,
                 method: str = "rk4", max_tilt: float | None = np.pi / 2) -> FlightLoop:
    """The closed loop world -> sensors -> estimator -> planner -> position -> attitude -> mixer -> motors.

    ``plant`` is the true vehicle; controllers use ``nominal`` (default: the plant), so model mismatch
    is one argument. ``policy`` replaces the block named by ``policy_level`` ("planner", "position" or
    "attitude"), called as ``policy(t, x_hat, waypoint)`` at that block's rate. ``lqr_gain`` swaps the
    cascaded PID for LQR about hover (it then consumes waypoints directly). ``rates`` overrides
    :data:`DEFAULT_RATES`. A tilt beyond ``max_tilt`` (rad; ``None`` for no limit) stops the run as a
    crash.
    """
    if not isinstance(plant, (PlanarQuadrotor, Quadrotor)):
        raise HoverlabError(f"flight_stack needs a planar or 3D quadrotor, got {plant.name}")
    nominal = plant if nominal is None else nominal
    if type(nominal) is not type(plant):
        raise HoverlabError(f"nominal must be the same kind of model as the plant ({plant.name}), got {nominal.name}")
    unknown = set(rates or {}) - set(DEFAULT_RATES)
    if unknown:
        raise HoverlabError(f"unknown rate names {sorted(unknown)}; expected some of {sorted(DEFAULT_RATES)}")
    r = {**DEFAULT_RATES, **(rates or {})}
    planar = isinstance(plant, PlanarQuadrotor)
    level = None if policy is None else choice("policy_level", policy_level or "position", PolicyLevel)
    if policy_level is not None and policy is None:
        raise HoverlabError("policy_level is given but policy is None; pass the callable to plug in")

    blocks = []
    if disturbances:
        parts = list(disturbances)
        for d in parts:
            if not isinstance(d, Disturbance):
                raise HoverlabError(f"disturbances must be hoverlab.world blocks, got {type(d).__name__}")
        blocks.append(SumOfDisturbances(parts, rate_hz=r["world"]))
    blocks.extend(sensors)
    blocks.append(estimator if estimator is not None else PerfectEstimator(nominal, rate_hz=r["estimator"]))

    def policy_block(lvl: PolicyLevel, size, names, units):
        return PolicyBlock(policy, lvl, size, r[lvl.value], names, units)

    wp_dim = 2 if planar else 3
    planner = Waypoints(waypoints or [(0.0, np.zeros(wp_dim))], rate_hz=r["planner"])
    blocks.append(policy_block(PolicyLevel.PLANNER, wp_dim, *planner.outputs["waypoint"])
                  if level is PolicyLevel.PLANNER else planner)
    if level is PolicyLevel.ATTITUDE:
        blocks.append(policy_block(PolicyLevel.ATTITUDE, plant.nu, plant.input.names, ("N",) * plant.nu))
    elif lqr_gain is not None:
        if level is PolicyLevel.POSITION:
            raise HoverlabError("with lqr_gain there is no position loop to replace; use policy_level "
                                "'planner' or 'attitude'")
        blocks.append(LQRHover(nominal, lqr_gain, rate_hz=r["attitude"]))
    else:
        position = PositionController(nominal, rate_hz=r["position"], **(position_gains or {}))
        blocks.append(policy_block(PolicyLevel.POSITION, 2 if planar else 4, *position.outputs["attitude_sp"])
                      if level is PolicyLevel.POSITION else position)
        blocks.append(AttitudeController(nominal, rate_hz=r["attitude"], **(attitude_gains or {})))
        blocks.append(Mixer(nominal, rate_hz=r["attitude"]))
    blocks.append(Actuator(plant, rate_hz=r["actuator"], motor_tau=motor_tau))
    return FlightLoop(plant, blocks, plant_rate_hz=r["plant"], method=method, max_tilt=max_tilt)
