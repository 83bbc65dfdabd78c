"""The bridge to RL: Gymnasium environments on the flight stack, LQR baselines, the LQR certificate,
residual RL, domain randomization, and fast training.

Registered ids (``import hoverlab.rl`` registers them; ``gymnasium.make`` finds them by the
``hoverlab/`` namespace too):

* ``hoverlab/PlanarHover-v0`` — planar hover, the policy commands the motors; ``PlanarHoverAttitude-v0``
  (it commands thrust and tilt to the attitude loop) and ``PlanarHoverWaypoint-v0`` (a position setpoint)
* ``hoverlab/PlanarTrack-v0`` — planar circle tracking, with the same ``Attitude`` / ``Waypoint`` ids
* ``hoverlab/QuadHover-v0`` — 3D hover, with the same ``Attitude`` / ``Waypoint`` ids
* ``hoverlab/PlanarHoverLQ-v0`` — the linear-quadratic hover whose optimum is known exactly
* ``hoverlab/QuadHoverLQ-v0`` — its 3D twin (12-D error state, four rotors)

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` gives the native
:class:`HoverVectorEnv` for the nine flight-stack ids.
"""

from ._baselines import evaluate as evaluate, evaluate_batch as evaluate_batch, lqr_gain as lqr_gain
from ._baselines import lqr_policy as lqr_policy
from ._baselines import pid_policy as pid_policy, standard_evaluation_states as standard_evaluation_states
from ._certify import Certificate as Certificate, certify as certify, local_gain as local_gain
from ._envs import HoverEnv as HoverEnv, PlanarHoverEnv as PlanarHoverEnv, PlanarTrackEnv as PlanarTrackEnv
from ._envs import QuadHoverEnv as QuadHoverEnv
from ._lq import PlanarHoverLQEnv as PlanarHoverLQEnv, standard_initial_states as standard_initial_states
from ._lq import QuadHoverLQEnv as QuadHoverLQEnv
from ._certify import lq_env_for as lq_env_for
from ._policies import LinearPolicy as LinearPolicy, load_policy as load_policy
from ._randomization import DomainRandomization as DomainRandomization
from ._residual import ResidualWrapper as ResidualWrapper
from ..engine import ActionLevel as ActionLevel
from ._task import PlanarTask as PlanarTask, QuadTask as QuadTask, episode_steps as episode_steps
from ._residual import ResidualConfig as ResidualConfig, ResidualScenario as ResidualScenario
from ._residual import compare_with_lqr as compare_with_lqr, train_residual as train_residual
from ._annealing import AnnealedLSPIConfig as AnnealedLSPIConfig, train_annealed_lspi as train_annealed_lspi
from ._sb3 import SameStepAutoreset as SameStepAutoreset, sb3_vec_env as sb3_vec_env, train_sb3 as train_sb3
from ._train import ARSConfig as ARSConfig, TrainResult as TrainResult, train_ars as train_ars
from ._train import train_ppo as train_ppo
from ._vector import HoverVectorEnv as HoverVectorEnv

from .._registry import _LQ, SPECS as _SPECS, max_episode_steps as max_episode_steps, register_all as _register_all

#: the registered ids (one per task and action level, and the linear-quadratic twins)
ENV_IDS = tuple(_SPECS) + tuple(_LQ)

_register_all()
from ._mpc_policies import mpc_policy as mpc_policy, scheduled_policy as scheduled_policy  # noqa: E402
