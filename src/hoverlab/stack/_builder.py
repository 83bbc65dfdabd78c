"""Assemble the standard Sense-Think-Act stack for a planar or 3D quadrotor in one call."""

from __future__ import annotations

from typing import Callable

import numpy as np

from .._block import Block
from .._validate import HoverlabError, as_array, as_matrix, as_vector, callable_, choice, describe, scalar
from ..control import Actuator, AttitudeController, LQRHover, Mixer, PositionController
from ..models import Model, PlanarQuadrotor, Quadrotor
from ..sensing import PerfectEstimator
from ..world import Disturbance, SumOfDisturbances
from ._loop import FlightLoop
from ._planning import REPLACED_BLOCK, PolicyBlock, PolicyLevel, Waypoints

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
    is one argument. ``policy`` plugs in at ``policy_level`` (Lecture 1's three points, the same
    :class:`hoverlab.engine.ActionLevel` as the RL environments): ``"waypoint"`` replaces the planner,
    ``"attitude"`` the position controller (it outputs ``[F, attitude]``), ``"motors"`` the attitude controller
    and mixer (it outputs rotor thrusts); it is called as ``policy(t, x_hat, waypoint)`` at the rate of the
    block it replaces. ``lqr_gain`` swaps the
    cascaded PID for LQR about hover (it then consumes waypoints directly). ``rates`` overrides
    :data:`DEFAULT_RATES`. A tilt beyond ``max_tilt`` (rad; ``None`` for no limit) stops the run as a
    crash.
    """
    if not isinstance(plant, (PlanarQuadrotor, Quadrotor)):
        raise HoverlabError(f"plant must be a PlanarQuadrotor or a Quadrotor, got "
                            f"{getattr(plant, 'name', None) or describe(plant)}", "plant")
    nominal = plant if nominal is None else nominal
    if type(nominal) is not type(plant):
        raise HoverlabError(f"nominal must be the same kind of model as the plant ({plant.name}), got "
                            f"{getattr(nominal, 'name', None) or describe(nominal)}", "nominal")
    if rates is not None and not isinstance(rates, dict):
        raise HoverlabError(f"rates must be a dict of block name -> Hz, got {describe(rates)}", "rates")
    unknown = set(rates or {}) - set(DEFAULT_RATES)
    if unknown:
        raise HoverlabError(f"unknown rate names {sorted(unknown)}; expected some of {sorted(DEFAULT_RATES)}", "rates")
    r = {**DEFAULT_RATES, **{k: scalar(f"rates[{k!r}]", v, unit="Hz", low=0.0, low_open=True)
                             for k, v in (rates or {}).items()}}
    if isinstance(disturbances, Block):
        disturbances = [disturbances]
    if isinstance(sensors, Block):
        sensors = [sensors]
    if not isinstance(disturbances, (list, tuple)) or not isinstance(sensors, (list, tuple)):
        bad, what = (("disturbances", disturbances) if not isinstance(disturbances, (list, tuple))
                     else ("sensors", sensors))
        raise HoverlabError(f"{bad} must be a list of blocks, got {describe(what)}", bad)
    planar = isinstance(plant, PlanarQuadrotor)
    wp_dim = 2 if planar else 3
    force_dim = 2 if planar else 3
    if policy is not None:
        callable_("policy", policy, "policy(t, x_hat, waypoint) -> action")
    motor_tau = scalar("motor_tau", motor_tau, unit="s", low=0.0)
    if max_tilt is not None:
        max_tilt = scalar("max_tilt", max_tilt, unit="rad", low=0.0, low_open=True)
    if lqr_gain is not None:
        n_err = 6 if planar else 12
        lqr_gain = as_matrix("lqr_gain", lqr_gain, (plant.nu, n_err), what=" (rotor thrusts x "
                             f"{'state' if planar else 'error state'})")
    for name, gains in (("position_gains", position_gains), ("attitude_gains", attitude_gains)):
        if gains is not None and not isinstance(gains, dict):
            raise HoverlabError(f"{name} must be a dict of keyword arguments, got {describe(gains)}", name)
        if gains is not None:
            import inspect

            cls = PositionController if name == "position_gains" else AttitudeController
            valid = [p for p in inspect.signature(cls.__init__).parameters if p not in ("self", "model", "rate_hz")]
            unknown = sorted(str(k) for k in gains if k not in valid)
            if unknown:
                raise HoverlabError(f"unknown {name} keys {unknown}; expected some of {', '.join(valid)}", name)
            for key, value in gains.items():
                if value is not None:
                    as_array(f"{name}[{key!r}]", value)
    if waypoints is not None:
        try:
            schedule = list(waypoints)
        except TypeError:
            raise HoverlabError(f"waypoints must be a list of (t_start [s], position [m]) pairs, got "
                                f"{describe(waypoints)}", "waypoints") from None
        if not schedule:
            raise HoverlabError("waypoints must hold at least one (t_start [s], position [m]) pair, got none",
                                "waypoints")
        checked = []
        for i, item in enumerate(schedule):
            if not isinstance(item, (tuple, list)) or len(item) != 2:
                raise HoverlabError(f"waypoints[{i}] must be a (t_start [s], position [m]) pair, got {describe(item)}",
                                    "waypoints")
            t_i = scalar(f"waypoints[{i}] time", item[0], unit="s", low=0.0)
            sizes = (2,) if planar else (3, 4)
            p_i = as_vector(f"waypoints[{i}] position", item[1],
                            what=" (m: planar [y, z], 3D [x, y, z] or [x, y, z, yaw])")
            if p_i.size not in sizes:
                raise HoverlabError(f"waypoints[{i}] position must have {' or '.join(map(str, sizes))} entries "
                                    f"({'planar [y, z]' if planar else '[x, y, z] or [x, y, z, yaw]'}, m), got "
                                    f"{p_i.size}", "waypoints")
            checked.append((t_i, p_i))
        if any(b[0] < a[0] for a, b in zip(checked, checked[1:])):
            raise HoverlabError("waypoints times must be increasing", "waypoints")
        waypoints = checked
    if estimator is not None and not isinstance(estimator, Block):
        raise HoverlabError(f"estimator must be an estimator block (hoverlab.sensing.PerfectEstimator, KalmanFilter, "
                            f"ComplementaryFilter) or None, got {describe(estimator)}", "estimator")
    for s_ in sensors:
        if not isinstance(s_, Block):
            raise HoverlabError(f"sensors must be hoverlab.sensing blocks (MotionCapture, Gyro, Accelerometer), got "
                                f"{describe(s_)}", "sensors")
    level = None if policy is None else choice("policy_level", policy_level or "attitude", PolicyLevel)
    if policy_level is not None and policy is None:
        raise HoverlabError("policy_level is given but policy is None; pass the callable to plug in")

    blocks = []
    if disturbances:
        parts = list(disturbances)
        for d in parts:
            if not isinstance(d, Disturbance):
                raise HoverlabError(f"disturbances must be hoverlab.world blocks, got {describe(d)}", "disturbances")
            if d.dim != force_dim:
                raise HoverlabError(f"disturbances must push with {force_dim}-D forces on the "
                                    f"{'planar' if planar else '3D'} stack ({'[Fy, Fz]' if planar else '[Fx, Fy, Fz]'}"
                                    f", N), got a {d.dim}-D {type(d).__name__}", "disturbances")
        blocks.append(SumOfDisturbances(parts, rate_hz=r["world"]))
    blocks.extend(sensors)
    blocks.append(estimator if estimator is not None else PerfectEstimator(nominal, rate_hz=r["estimator"]))

    def policy_block(lvl: PolicyLevel, size, names, units):
        return PolicyBlock(policy, lvl, size, r[REPLACED_BLOCK[lvl]], names, units)

    planner = Waypoints(waypoints or [(0.0, np.zeros(wp_dim))], rate_hz=r["planner"])
    blocks.append(policy_block(PolicyLevel.WAYPOINT, wp_dim, *planner.outputs["waypoint"])
                  if level is PolicyLevel.WAYPOINT else planner)
    if level is PolicyLevel.MOTORS:
        blocks.append(policy_block(PolicyLevel.MOTORS, plant.nu, plant.input.names, ("N",) * plant.nu))
    elif lqr_gain is not None:
        if level is PolicyLevel.ATTITUDE:
            raise HoverlabError("with lqr_gain there is no position loop to replace; use policy_level "
                                "'waypoint' or 'motors'")
        blocks.append(LQRHover(nominal, lqr_gain, rate_hz=r["attitude"]))
    else:
        position = PositionController(nominal, rate_hz=r["position"], **(position_gains or {}))
        blocks.append(policy_block(PolicyLevel.ATTITUDE, 2 if planar else 4, *position.outputs["attitude_sp"])
                      if level is PolicyLevel.ATTITUDE else position)
        blocks.append(AttitudeController(nominal, rate_hz=r["attitude"], **(attitude_gains or {})))
        blocks.append(Mixer(nominal, rate_hz=r["attitude"]))
    blocks.append(Actuator(plant, rate_hz=r["actuator"], motor_tau=motor_tau))
    return FlightLoop(plant, blocks, plant_rate_hz=r["plant"], method=method, max_tilt=max_tilt)
