"""The linear-quadratic hovers (planar and 3D): linearized dynamics, quadratic cost, no limits — optimum known."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from .._validate import HoverlabError, positive
from ..analysis import linearize
from ..control import LQRResult, lqr, sampled_data_weights
from ..models import PlanarQuadrotorParams, QuadrotorParams

from ._task import OBS_BOUND, PLANAR, QUADROTOR, X_MAX


def standard_initial_states(x_max=X_MAX, seed: int = 2024) -> np.ndarray:
    """The fixed evaluation starts of the certificate: ``+-0.5 x_max`` along each axis, then four seeded
    points in the half box (``2 n + 4`` rows for an ``n``-state problem; the planar and 3D hover
    envs' :func:`~hoverlab.rl.standard_evaluation_states` are the same points)."""
    x_max = np.asarray(x_max, float)
    n = x_max.size
    axes = np.concatenate([np.eye(n), -np.eye(n)]) * 0.5
    rng = np.random.default_rng(seed)
    return np.concatenate([axes, rng.uniform(-0.5, 0.5, size=(4, n))]) * x_max


class PlanarHoverLQEnv(gym.Env):
    """Planar hover linearized at hover, with the exact sampled-data quadratic cost and no limits.

    ``x[k+1] = Ad x[k] + Bd du[k]`` (ZOH at ``control_hz``), ``du = a * action_scale`` rotor-thrust
    deviations (N), reward ``-[x; du]' W [x; du]``: exactly ``-integral(x'Qx + du'R du) dt`` over the step
    with Bryson's Q, R. Hence the optimal return from ``x0`` is ``-x0' P x0`` with ``P`` from
    :meth:`optimum` (``hoverlab.control.lqr(..., dt)``), up to the tail beyond the episode.
    Observation ``x / x_max`` clipped to ``±OBS_BOUND`` (the observation space's bounds; the state itself
    is not clipped); never terminates, truncates at ``episode_seconds``. The action scale is
    the planar hover env's (``min(hover, f_max - hover)`` per rotor), so a policy trained there can be
    certified here unchanged; ``Box(-1, 1)`` is that nominal range, but as the problem has no limits,
    any finite action is applied linearly (nothing is clipped).
    """

    spec = PLANAR  #: the vehicle (the 3D twin sets QUADROTOR)
    metadata = {"render_modes": []}
    #: the nonlinear env whose motor-level policies this problem certifies
    twin_id = "hoverlab/PlanarHover-v0"

    def __init__(self, params: PlanarQuadrotorParams | None = None, control_hz: float = 100.0,
                 episode_seconds: float = 10.0, x_max=None, init_scale: float = 0.5, action_scale: float | None = None):
        self.params = params or self.spec.default_params()
        model = self.spec.model(self.params)
        self.dt = 1.0 / positive("control_hz", control_hz, unit="Hz")
        self.x_max = self.spec.x_max.copy() if x_max is None else np.asarray(x_max, float)
        n = self.spec.x_max.size
        if self.x_max.shape != (n,) or not np.all(np.isfinite(self.x_max)) or np.any(self.x_max <= 0):
            raise HoverlabError(f"x_max must be {n} positive numbers (the Bryson maxima of the error state), "
                                f"got {x_max}")
        self.init_scale = positive("init_scale", init_scale, allow_zero=True)
        A, B = linearize(model, error_state=self.spec.error_state)
        h = self.params.hover_rotor_thrust
        u_max = min(h, self.params.rotor_thrust_max - h)
        self.action_scale = positive("action_scale", u_max if action_scale is None else action_scale, unit="N")
        m = B.shape[1]
        self.Q = np.diag(1.0 / self.x_max**2)
        self.R = np.diag([1.0 / u_max**2] * m)
        self.A, self.B = A, B
        self.Ad, self.Bd, Qd, Rd, Nd = sampled_data_weights(A, B, self.Q, self.R, self.dt)
        self.W = np.block([[Qd, Nd], [Nd.T, Rd]])
        self.max_steps = int(round(positive("episode_seconds", episode_seconds, unit="s") / self.dt))
        if self.max_steps < 1:
            raise HoverlabError(f"episode_seconds must cover at least one step of {self.dt:g} s")
        self.action_space = gym.spaces.Box(-1.0, 1.0, (m,), np.float32)
        self.observation_space = gym.spaces.Box(-OBS_BOUND, OBS_BOUND, (n,), np.float32)
        self.x = None
        self._optimum = None
        self._gain_normalized = None

    @property
    def state_dim(self) -> int:
        return self.A.shape[0]

    # -- the exact optimum ---------------------------------------------------------------------
    def optimum(self) -> LQRResult:
        """The exact optimal gain and value matrix for this environment's dynamics and cost."""
        if self._optimum is None:
            self._optimum = lqr(self.A, self.B, self.Q, self.R, dt=self.dt)
        return self._optimum

    def optimal_action(self, obs) -> np.ndarray:
        """The optimal normalized action for an observation: ``-K x / action_scale``."""
        if self._gain_normalized is None:
            self._gain_normalized = self.optimum().K * self.x_max / self.action_scale
        return -(np.asarray(obs, float) @ self._gain_normalized.T)

    # -- gymnasium API ------------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"x0"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; valid: ['x0']")
        n = self.state_dim
        if "x0" in options:
            x = np.asarray(options["x0"], float)
            if x.shape != (n,) or not np.all(np.isfinite(x)):
                raise ValueError(f"options['x0'] must be {n} finite numbers, got {options['x0']}")
        else:
            x = self.np_random.uniform(-1, 1, size=n) * self.x_max * self.init_scale
        self.x = x.copy()
        self.steps = 0
        return np.clip(self.x / self.x_max, -OBS_BOUND, OBS_BOUND).astype(np.float32), {}

    def step(self, action):
        if self.x is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = np.asarray(action, float)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ValueError(f"action must have shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a}")
        du = a * self.action_scale
        z = np.concatenate([self.x, du])
        cost = float(z @ self.W @ z)
        self.x = self.Ad @ self.x + self.Bd @ du
        self.steps += 1
        obs = np.clip(self.x / self.x_max, -OBS_BOUND, OBS_BOUND).astype(np.float32)
        return obs, -cost, False, self.steps >= self.max_steps, {"cost": cost}


class QuadHoverLQEnv(PlanarHoverLQEnv):
    """The 3D hover linearized at hover in the 12-D error state ``[p, v, r, w]`` (m, m/s, rad as a rotation
    vector, rad/s), four rotor-thrust deviations (N), the exact sampled-data quadratic cost and no limits —
    the 3D twin of :class:`PlanarHoverLQEnv`, whose optimal return from ``x0`` is ``-x0' P x0``.

    Observation ``x / x_max`` (clipped to ``±OBS_BOUND`` like the planar one) with the 3D hover env's
    Bryson maxima (``0.5 m, 1 m/s, 0.3/0.3/0.5 rad, 3 rad/s``) and action scale, so a motor-level policy
    trained on ``hoverlab/QuadHover-v0`` is certified here unchanged. (It subclasses the planar class so the
    shared baselines treat both alike.)
    """

    twin_id = "hoverlab/QuadHover-v0"

    def __init__(self, params: QuadrotorParams | None = None, control_hz: float = 100.0, episode_seconds: float = 10.0,
                 x_max=None, init_scale: float = 0.5, action_scale: float | None = None):
        super().__init__(params, control_hz, episode_seconds, x_max, init_scale, action_scale)

    spec = QUADROTOR
