"""The planar (side-view) quadrotor of Lecture 2: the most useful 6-state model of the module."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._validate import positive
from . import _crazyflie as cf
from ..engine._physics import planar_rhs
from ._base import Model, Signal, _check_hover, _params_or_default


@dataclass(frozen=True)
class PlanarQuadrotorParams:
    """Planar quadrotor seen from the side; each of the two "rotors" stands for one pair of motors.

    Fields may also be arrays of shape ``(N,)`` to hold one parameter set per vehicle of a batch.
    """

    mass: float = 0.03  #: kg
    inertia: float = 1.4e-5  #: moment of inertia about the roll axis, kg*m^2
    arm: float = 0.046  #: lever arm d of each rotor about the centre of mass, m
    gravity: float = cf.GRAVITY  #: m/s^2
    rotor_thrust_max: float = 2 * cf.ROTOR_THRUST_MAX  #: upper limit of F1 and of F2, N (lower is 0)

    def __post_init__(self):
        positive("mass", self.mass, unit="kg")
        positive("inertia", self.inertia, unit="kg*m^2")
        positive("arm", self.arm, unit="m")
        positive("gravity", self.gravity, unit="m/s^2", allow_zero=True)
        positive("rotor_thrust_max", self.rotor_thrust_max, unit="N")

    @classmethod
    def seed(cls) -> "PlanarQuadrotorParams":
        """The numbers of the course's demos (m = 0.03 kg, I = 1.4e-5 kg m^2, d = 0.046 m)."""
        return cls()

    @classmethod
    def crazyflie(cls) -> "PlanarQuadrotorParams":
        """Crazyflie 2.x about its roll axis (see ``hoverlab.models._crazyflie`` for sources).

        In the X configuration each rotor sits ``ARM/sqrt(2)`` from the roll axis, and each planar
        rotor is a pair of motors, so its limit is twice one motor's.
        """
        return cls(mass=cf.MASS, inertia=cf.IXX, arm=cf.ARM / np.sqrt(2), gravity=cf.GRAVITY,
                   rotor_thrust_max=2 * cf.ROTOR_THRUST_MAX)

    def replace(self, **changes) -> "PlanarQuadrotorParams":
        return replace(self, **changes)

    @property
    def hover_thrust(self):
        """Total thrust that balances gravity, m*g, N."""
        return self.mass * self.gravity

    @property
    def hover_rotor_thrust(self):
        """Thrust of each rotor at hover, m*g/2, N."""
        return 0.5 * self.hover_thrust

    @property
    def max_moment(self):
        """Largest pitching moment the rotors can make, d*f_max (one rotor full, the other off), N*m."""
        return self.arm * self.rotor_thrust_max

    @property
    def thrust_to_weight(self):
        """Ratio of the largest total thrust to the weight."""
        return 2 * self.rotor_thrust_max / self.hover_thrust


class PlanarQuadrotor(Model):
    """State ``[y, z, theta, vy, vz, omega]`` (m, m, rad, m/s, m/s, rad/s); input ``[F1, F2]`` (N).

    ``y_ddot = -(F/m) sin(theta)``, ``z_ddot = (F/m) cos(theta) - g``, ``theta_ddot = M/I`` with
    ``F = F1 + F2`` and ``M = (F2 - F1) d`` (the sign convention of the course). ``f_ext`` is an external
    force ``[Fy, Fz]`` in the world frame, N (wind).
    """

    name = "planar_quadrotor"
    state = Signal(("y", "z", "theta", "vy", "vz", "omega"), ("m", "m", "rad", "m/s", "m/s", "rad/s"))
    input = Signal(("F1", "F2"), ("N", "N"))
    velocity_mask = np.array([False, False, False, True, True, True])

    def __init__(self, params: PlanarQuadrotorParams | None = None, **kwargs):
        self.params = _params_or_default(self.name, params, PlanarQuadrotorParams, kwargs)

    @property
    def u_min(self):
        return np.zeros(2)

    @property
    def u_max(self):
        # shape (2,), or (N, 2) when the parameters are batched
        return np.asarray(self.params.rotor_thrust_max, float)[..., None] * np.ones(2)

    def _derivatives(self, x, u, f_ext):
        p = self.params
        fy, fz = (0.0, 0.0) if f_ext is None else (f_ext[..., 0], f_ext[..., 1])
        return planar_rhs(x[..., 2], x[..., 3], x[..., 4], x[..., 5], u[..., 0], u[..., 1], fy, fz, p.mass,
                          p.inertia, p.arm, p.gravity)

    def equilibrium(self):
        _check_hover(self.params, "rotor")
        h = np.asarray(self.params.hover_rotor_thrust, float)
        return np.zeros(h.shape + (6,)), h[..., None] * np.ones(2)

    # -- mixer: rotor thrusts <-> (total thrust, moment) -------------------------------------
    def mix(self, thrust, moment):
        """Rotor thrusts ``[F1, F2]`` (N) that give total thrust ``thrust`` (N) and moment ``moment`` (N*m)."""
        thrust, moment = np.asarray(thrust, float), np.asarray(moment, float)
        half_diff = moment / (2 * self.params.arm)
        return np.stack([0.5 * thrust - half_diff, 0.5 * thrust + half_diff], axis=-1)

    def unmix(self, u):
        """``[F, M]`` (N, N*m) from rotor thrusts ``u = [F1, F2]`` (N)."""
        u = np.asarray(u, float)
        return np.stack([u[..., 0] + u[..., 1], (u[..., 1] - u[..., 0]) * self.params.arm], axis=-1)

    def wrench_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Range of ``[dF, M]`` about hover (N, N*m) that both rotors can give within ``[0, f_max]``:
        ``dF`` in ``[-mg, 2 f_max - mg]`` and ``|M| <= 2 d min(h, f_max - h)`` with ``h = mg/2``."""
        p = self.params
        h = p.hover_rotor_thrust
        m_lim = 2 * p.arm * np.minimum(h, p.rotor_thrust_max - h)
        return np.array([-p.hover_thrust, -m_lim]), np.array([2 * p.rotor_thrust_max - p.hover_thrust, m_lim])

    @property
    def mixer_matrix(self) -> np.ndarray:
        """``[F, M] = mixer_matrix @ [F1, F2]``."""
        d = float(np.mean(self.params.arm))
        return np.array([[1.0, 1.0], [-d, d]])
