"""The two textbook plants of Lecture 2: the double integrator and the pendulum."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import positive
from ..engine._physics import double_integrator_rhs, pendulum_rhs
from ._base import Model, Signal, _params_or_default


@dataclass(frozen=True)
class DoubleIntegratorParams:
    """A point mass pushed along one axis."""

    mass: float = 1.0  #: kg
    u_limit: float = np.inf  #: |force| bound, N

    def __post_init__(self):
        positive("mass", self.mass, unit="kg")
        positive("u_limit", self.u_limit, unit="N", allow_inf=True)


class DoubleIntegrator(Model):
    """``p_dot = v``, ``v_dot = (u + f_ext)/m``. State ``[p, v]`` (m, m/s), input ``[F]`` (N)."""

    name = "double_integrator"
    state = Signal(("p", "v"), ("m", "m/s"))
    input = Signal(("F",), ("N",))
    velocity_mask = np.array([False, True])

    def __init__(self, params: DoubleIntegratorParams | None = None, **kwargs):
        self.params = _params_or_default(self.name, params, DoubleIntegratorParams, kwargs)

    @property
    def u_min(self):
        return np.array([-self.params.u_limit])

    @property
    def u_max(self):
        return np.array([self.params.u_limit])

    def _derivatives(self, x, u, f_ext):
        return double_integrator_rhs(x[..., 0], x[..., 1], u[..., 0], 0.0 if f_ext is None else f_ext[..., 0],
                                     np.asarray(self.params.mass))

    def equilibrium(self):
        return np.zeros(2), np.zeros(1)


@dataclass(frozen=True)
class PendulumParams:
    """A point mass on a massless rod, torque at the pivot; theta = 0 hangs down."""

    mass: float = 1.0  #: kg
    length: float = 1.0  #: m
    gravity: float = 9.81  #: m/s^2
    damping: float = 0.0  #: viscous friction at the pivot, N*m*s/rad
    u_limit: float = np.inf  #: |torque| bound, N*m

    def __post_init__(self):
        positive("mass", self.mass, unit="kg")
        positive("length", self.length, unit="m")
        positive("gravity", self.gravity, unit="m/s^2", allow_zero=True)
        positive("damping", self.damping, unit="N*m*s/rad", allow_zero=True)
        positive("u_limit", self.u_limit, unit="N*m", allow_inf=True)

    @property
    def natural_frequency(self) -> float:
        """Small-swing frequency sqrt(g/l) about the hanging equilibrium, rad/s."""
        return float(np.sqrt(self.gravity / self.length))


class Pendulum(Model):
    """``theta_ddot = -g/l sin(theta) - b/(m l^2) omega + u/(m l^2)``.

    State ``[theta, omega]`` (rad, rad/s), input ``[tau]`` (N*m).
    """

    name = "pendulum"
    state = Signal(("theta", "omega"), ("rad", "rad/s"))
    input = Signal(("tau",), ("N*m",))
    velocity_mask = np.array([False, True])

    def __init__(self, params: PendulumParams | None = None, **kwargs):
        self.params = _params_or_default(self.name, params, PendulumParams, kwargs)

    @property
    def u_min(self):
        return np.array([-self.params.u_limit])

    @property
    def u_max(self):
        return np.array([self.params.u_limit])

    def _derivatives(self, x, u, f_ext):
        p = self.params
        return pendulum_rhs(x[..., 0], x[..., 1], u[..., 0], 0.0 if f_ext is None else f_ext[..., 0], p.mass,
                            p.length, p.gravity, p.damping)

    def equilibrium(self):
        return np.zeros(2), np.zeros(1)
