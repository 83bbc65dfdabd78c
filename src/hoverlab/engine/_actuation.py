"""The one owner of actuation: trim, action scale and its inverse, motor gain.

A policy's normalized action ``a`` in ``[-1, 1]`` maps to physical commands here and only here; tasks,
baselines and the engine all read it. "Hover" is the command that holds the vehicle still: with
``trim="true"`` that of the actual (randomized) vehicle, ``true hover thrust / motor gain``, so action 0
hovers it; with ``trim="nominal"`` that of the nominal vehicle, and the policy must find the difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import HoverlabError
from ._levels import ActionLevel

TRIMS = ("true", "nominal")


@dataclass(frozen=True)
class ActionRanges:
    """Ranges of the non-motor levels: tilt and yaw setpoints (rad), waypoint offset (m)."""

    tilt: float = 0.5  #: rad, attitude level: roll/pitch setpoint = a * tilt
    yaw: float = np.pi  #: rad, attitude level (3D): yaw setpoint = a * yaw
    waypoint: float = 1.0  #: m, waypoint level: setpoint = reference + a * waypoint


class Actuation:
    """Commands of ``N`` vehicles with ``n_rotors`` rotors each.

    ``hover_rotor_true`` (N) is each vehicle's true hover thrust per rotor (N), ``motor_gain`` (N) its true
    thrust per commanded thrust, ``rotor_max`` the per-rotor command limit the controllers know (N) and
    ``gravity`` the nominal g (m/s^2).
    """

    def __init__(self, n_rotors: int, hover_rotor_true, motor_gain, rotor_max: float, gravity: float,
                 hover_rotor_nominal: float, trim: str = "true", ranges: ActionRanges = ActionRanges()):
        if trim not in TRIMS:
            raise HoverlabError(f"trim must be 'true' (action 0 hovers the actual vehicle) or 'nominal', got {trim!r}")
        self.n_rotors, self.trim, self.ranges = int(n_rotors), trim, ranges
        self.rotor_max, self.gravity = float(rotor_max), float(gravity)
        hover_true = np.atleast_1d(np.asarray(hover_rotor_true, float))
        gain = np.broadcast_to(np.asarray(motor_gain, float), hover_true.shape)
        self.motor_gain = gain.copy()
        self.hover_rotor_true = hover_true.copy()
        #: per-rotor command (N, before the motor gain) that hovers each vehicle
        self.hover_rotor_cmd = hover_true / gain if trim == "true" else np.full(hover_true.shape, hover_rotor_nominal)
        if np.any(self.hover_rotor_cmd >= self.rotor_max):
            worst = float(np.max(self.hover_rotor_cmd))
            raise HoverlabError(f"a vehicle needs {worst:.4g} N per rotor to hover but the rotors give at most "
                                f"{self.rotor_max:.4g} N: reduce the mass or raise the motor gain")
        #: motor level: half-range of the action about hover, per rotor (N)
        self.rotor_scale = np.minimum(self.hover_rotor_cmd, self.rotor_max - self.hover_rotor_cmd)
        #: attitude level: collective thrust command at hover and its half-range (N)
        self.thrust_hover = self.n_rotors * self.hover_rotor_cmd
        self.thrust_spread = np.minimum(self.thrust_hover, self.n_rotors * self.rotor_max - self.thrust_hover)
        #: position loop: thrust command per unit acceleration, kg (the trimmed mass)
        self.thrust_per_accel = self.thrust_hover / self.gravity

    # -- normalized action <-> physical command -----------------------------------------------------------
    def command(self, level: ActionLevel, a, reference=None) -> np.ndarray:
        """Physical command of normalized actions ``a`` (N, m): rotor thrusts (N), ``[F, theta]`` /
        ``[F, roll, pitch, yaw]`` (N, rad), or a position setpoint (m, about ``reference``)."""
        a = np.clip(np.asarray(a, float), -1.0, 1.0)
        if level is ActionLevel.MOTORS:
            return np.clip(self.hover_rotor_cmd[:, None] + a * self.rotor_scale[:, None], 0.0, self.rotor_max)
        if level is ActionLevel.ATTITUDE:
            angles = a[:, 1:] * self.ranges.tilt
            if a.shape[1] == 4:
                angles[:, 2] = a[:, 3] * self.ranges.yaw
            return np.concatenate([(self.thrust_hover + a[:, 0] * self.thrust_spread)[:, None], angles], axis=1)
        ref = 0.0 if reference is None else reference
        return ref + a * self.ranges.waypoint

    def action(self, level: ActionLevel, command, reference=None) -> np.ndarray:
        """The inverse of :meth:`command` (unclipped: values beyond +-1 mean the command is out of range)."""
        c = np.asarray(command, float)
        if level is ActionLevel.MOTORS:
            return (c - self.hover_rotor_cmd[:, None]) / self.rotor_scale[:, None]
        if level is ActionLevel.ATTITUDE:
            angles = c[:, 1:] / self.ranges.tilt
            if c.shape[1] == 4:
                angles[:, 2] = c[:, 3] / self.ranges.yaw
            return np.concatenate([((c[:, 0] - self.thrust_hover) / self.thrust_spread)[:, None], angles], axis=1)
        ref = 0.0 if reference is None else reference
        return (c - ref) / self.ranges.waypoint
