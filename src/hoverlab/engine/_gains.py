"""Default gains of the inner loops, in acceleration units (so they do not change with the vehicle's mass).

One source for the flight stack's blocks (``hoverlab.control``) and the engine's compiled loops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import HoverlabError, positive


@dataclass(frozen=True)
class AttitudeGains:
    """Attitude error -> rate setpoint (``kp_att``, 1/s) -> rate P(I) (``kp_rate`` 1/s, ``ki_rate`` 1/s^2).

    Equivalent to a PD on attitude with ``wn^2 = kp_rate kp_att`` and ``2 zeta wn = kp_rate``: the defaults
    give wn = 25 rad/s, zeta = 0.7. In 3D the yaw axis uses ``kp_att * s`` and ``kp_rate * sqrt(s)`` with
    ``s = yaw_gain_scale`` (yaw authority is small)."""

    kp_att: float = 17.9
    kp_rate: float = 35.0
    ki_rate: float = 0.0
    yaw_gain_scale: float = 0.3

    def __post_init__(self):
        positive("kp_att", self.kp_att, unit="1/s")
        positive("kp_rate", self.kp_rate, unit="1/s")
        positive("ki_rate", self.ki_rate, unit="1/s^2", allow_zero=True)
        positive("yaw_gain_scale", self.yaw_gain_scale)

    def per_axis(self, dim: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(kp_att, kp_rate, ki_rate)`` per axis: 1 axis planar, 3 axes (roll, pitch, yaw) in 3D."""
        scale = np.ones(dim) if dim == 1 else np.array([1.0, 1.0, self.yaw_gain_scale])
        return self.kp_att * scale, self.kp_rate * np.sqrt(scale), np.full(dim, float(self.ki_rate))


@dataclass(frozen=True)
class PositionGains:
    """Position PID (``kp`` 1/s^2, ``ki`` 1/s^3, ``kd`` 1/s; derivative on the measured velocity) and the tilt
    limit of the attitude setpoint, rad. The defaults place the poles of ``s^3 + kd s^2 + kp s + ki`` at -1
    and ``wn = 2.5 rad/s, zeta = 0.8``: ``kd = 2 zeta wn + 1``, ``kp = wn^2 + 2 zeta wn``, ``ki = wn^2``."""

    kp: float = 10.25
    ki: float = 6.25
    kd: float = 5.0
    tilt_max: float = 0.5

    def __post_init__(self):
        for name, unit in (("kp", "1/s^2"), ("ki", "1/s^3"), ("kd", "1/s")):
            positive(name, getattr(self, name), unit=unit, allow_zero=name == "ki")
        positive("tilt_max", self.tilt_max, unit="rad")
        if self.tilt_max >= np.pi / 2:
            raise HoverlabError(f"tilt_max must be below pi/2 rad (level flight needs thrust upward), got {self.tilt_max}")
