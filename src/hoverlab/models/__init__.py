"""Plants: ``x_dot = f(x, u)`` with named states and inputs, SI units, and actuator limits."""

from enum import Enum

from .._validate import choice
from ._base import Model as Model, Signal as Signal
from ._linear import LinearModel as LinearModel
from ._linearize import jacobian as jacobian, linearize as linearize, trim as trim
from ._planar_quadrotor import PlanarQuadrotor as PlanarQuadrotor, PlanarQuadrotorParams as PlanarQuadrotorParams
from ._quadrotor import (Quadrotor as Quadrotor, QuadrotorParams as QuadrotorParams, quat_from_euler as quat_from_euler,
                         quat_multiply as quat_multiply, quat_to_euler as quat_to_euler,
                         quat_to_matrix as quat_to_matrix, quat_to_rotvec as quat_to_rotvec,
                         rotvec_to_quat as rotvec_to_quat)
from ._simple import (DoubleIntegrator as DoubleIntegrator, DoubleIntegratorParams as DoubleIntegratorParams,
                      Pendulum as Pendulum, PendulumParams as PendulumParams)


class ModelName(str, Enum):
    DOUBLE_INTEGRATOR = "double_integrator"
    PENDULUM = "pendulum"
    PLANAR_QUADROTOR = "planar_quadrotor"
    QUADROTOR = "quadrotor"


_MODELS = {ModelName.DOUBLE_INTEGRATOR: (DoubleIntegrator, DoubleIntegratorParams),
           ModelName.PENDULUM: (Pendulum, PendulumParams),
           ModelName.PLANAR_QUADROTOR: (PlanarQuadrotor, PlanarQuadrotorParams),
           ModelName.QUADROTOR: (Quadrotor, QuadrotorParams)}


def make_model(name: str | ModelName, preset: str | None = None, **params) -> Model:
    """Build a model by name (``double_integrator``, ``pendulum``, ``planar_quadrotor``, ``quadrotor``).

    Keyword arguments are fields of its parameter dataclass; ``preset="crazyflie"`` starts from that
    preset (quadrotors only) and ``preset="seed"`` from the course's planar numbers.
    """
    model_cls, params_cls = _MODELS[choice("model", name, ModelName)]
    if preset is None:
        return model_cls(params_cls(**params))
    if not hasattr(params_cls, preset) or preset not in ("crazyflie", "seed"):
        raise ValueError(f"unknown preset {preset!r} for model {model_cls.name!r}; "
                         f"expected one of {[p for p in ('crazyflie', 'seed') if hasattr(params_cls, p)]}")
    return model_cls(getattr(params_cls, preset)().replace(**params))
