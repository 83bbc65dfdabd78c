"""Gymnasium environments over the engine: planar hover, planar tracking, 3D hover.

Each step is one compiled call (engine inner loops + plant + cost + observation + crash) for the one
vehicle of the environment; the vector environment (``_vector``) makes the same call for N vehicles.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from .._validate import HoverlabError, as_array, positive
from ..engine import _layout as L
from ..stack import circle_reference
from ._task import OBS_BOUND, PlanarTask, QuadTask, episode_steps
from . import _task_kernels as K
from ..engine._levels import LEVEL_CODE

_RESET_OPTIONS = {"x0", "randomize"}
#: the keys of ``info`` on every step (reset gives the same keys)
INFO_KEYS = ("cost", "t")


class HoverEnv(gym.Env):
    """A hoverlab task as a single Gymnasium environment (see :class:`PlanarHoverEnv` for the contract).

    ``step`` after an episode has ended (``terminated`` or ``truncated``) raises
    ``gymnasium.error.ResetNeeded``: call ``reset()`` first (the Gymnasium wrappers' order enforcing, here
    also when the env is used unwrapped).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}
    task_class = PlanarTask
    default_seconds = 5.0

    def __init__(self, action_level="motors", episode_seconds: float | None = None, render_mode=None, **task_kwargs):
        episode_seconds = self.default_seconds if episode_seconds is None else episode_seconds
        self.task = self._make_task(action_level, **task_kwargs)
        self.level = self.task.level
        if render_mode not in (None, "rgb_array"):
            raise HoverlabError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.max_steps = episode_steps(self.level, positive("episode_seconds", episode_seconds, unit="s"),
                                       self.task.control_hz)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.task.action_dim,), np.float32)
        self.observation_space = gym.spaces.Box(-OBS_BOUND, OBS_BOUND, (self.task.obs_dim,), np.float32)
        b = self.task.batch
        self._act = slice(L.P_ACT if b.planar else L.Q_ACT, (L.P_ACT if b.planar else L.Q_ACT) + self.task.action_dim)
        self._args = (b.planar, b.B, b.G, b.T, self.task._obs, self.task._crashed, LEVEL_CODE[self.level], b.n_sub,
                      b.att_every, b.pos_every, b.method, b.dt, self.task._xinv, self.task.reference is not None,
                      self.task.position_limit)
        self._ashape = (self.task.action_dim,)
        # what step() reads, bound once
        self._action_view = b.B[self._act, 0]
        self._obs_view = self.task._obs[:, 0]
        self._kernel, self._kernel_args = K.single_kernel(*self._args)
        self._track = self.task.reference is not None
        self._dt = self.task.dt
        self._rate_penalty = float(self.task.action_rate_penalty)
        self._noise = float(self.task.obs_noise_std)
        self._ended = True
        self.steps = 0
        self.t = 0.0

    def _make_task(self, action_level, **kwargs):
        return self.task_class(1, action_level, **kwargs)

    @property
    def x(self) -> np.ndarray:
        """The vehicle's state, ``(1, nx)``."""
        return self.task.batch.x

    @property
    def u(self) -> np.ndarray:
        """True rotor thrusts of the last physics step, ``(1, nu)``, N."""
        return self.task.batch.u

    # -- gymnasium API ----------------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - _RESET_OPTIONS
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; valid: {sorted(_RESET_OPTIONS)}")
        task = self.task
        if task.randomization is not None and options.get("randomize", True):
            task.sample_vehicles(self.np_random)
        if "x0" in options:
            x = as_array("options['x0']", options["x0"], finite=False).reshape(1, -1)
            if x.shape[1] not in (task.nx, task.n_err) or not np.all(np.isfinite(x)):
                raise ValueError(f"options['x0'] must be {task.nx} (or {task.n_err}, the error state) finite numbers "
                                 f"({', '.join(task.state_names)}), got {options['x0']}")
            x = task.lift(x)
        else:
            x = task.lift(task.initial_states(self.np_random, 1))
        task.start(x)
        self.t, self.steps, self._ended = 0.0, 0, False
        self.prev_action = np.zeros(task.action_dim)
        task.refresh(0.0)
        return task.observation(self.np_random)[0], {"cost": 0.0, "t": 0.0}

    def step(self, action):
        # one compiled call does the work; the Python around it is kept to the few lines Gymnasium needs
        if self._ended:
            raise gym.error.ResetNeeded("the episode has ended (or never started): call reset() before step()")
        a = action if type(action) is np.ndarray and action.dtype.kind == "f" else as_array(
            "action", action, finite=False, what=f" (normalized, shape {self._ashape})")
        a = np.asarray(a, dtype=np.float64)
        if a.shape != self._ashape:
            raise ValueError(f"action must have shape {self._ashape} (normalized to [-1, 1]), got {a.shape}")
        task = self.task
        if self._track:
            task._fill_reference(self.t)
        self._action_view[:] = a
        cost, crashed = self._kernel(*self._kernel_args)
        if cost != cost and crashed and not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a}")
        self.steps += 1
        self.t = self.steps * self._dt
        reward = -cost
        if self._rate_penalty:
            a_c = np.clip(a, -1.0, 1.0)
            reward -= self._rate_penalty * float(np.sum((a_c - self.prev_action) ** 2))
            self.prev_action = a_c
        if crashed:
            reward -= task.crash_penalty
        truncated = self.steps >= self.max_steps
        self._ended = crashed or truncated
        obs = self._obs_view.astype(np.float32)
        if self._noise:
            obs = np.clip(obs + self._noise * self.np_random.standard_normal(obs.shape), -OBS_BOUND,
                          OBS_BOUND).astype(np.float32)
        return obs, float(reward), bool(crashed), truncated, {"cost": float(cost), "t": self.t}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from ._render import render_planar

        return render_planar(self.x[0], self.task)


class PlanarHoverEnv(HoverEnv):
    """Hover the planar quadrotor at the origin (or track a reference, see :class:`PlanarTrackEnv`).

    **Actions** ``Box(-1, 1, (2,))``, by ``action_level`` (mapped by :class:`hoverlab.engine.Actuation`):
    ``"motors"``: rotor thrusts ``F_i = hover + a_i * min(hover, f_max - hover)`` (N), policy at 100 Hz, plant at
    200 Hz; ``"attitude"``: ``[F, theta_sp] = [F_hover + a_0 * spread, a_1 * 0.5 rad]`` tracked by the attitude
    loop at 500 Hz, policy at 50 Hz; ``"waypoint"``: position setpoint ``reference + a * 1 m`` flown by the
    position (100 Hz) and attitude (500 Hz) loops, policy at 10 Hz. Out-of-range actions are clipped; "hover"
    is the command that holds the (randomized) true vehicle still, so action 0 hovers it, unless
    ``trim="nominal"``.

    **Observation** ``Box(-50, 50, (6,))``: the error ``[y, z, theta, vy, vz, omega] - reference``
    divided by ``x_max`` (Bryson maxima, default 0.5 m, 0.5 m, 0.3 rad, 1 m/s, 1 m/s, 3 rad/s), world frame,
    theta wrapped to [-pi, pi), clipped to +-50.

    **Reward** ``-integral(e'Qe + du'R du) dt`` over the step (trapezoid on the physics steps) with Bryson's
    ``Q = diag(1/x_max^2)`` and ``R = diag(1/du_max^2)``, ``du`` the true rotor thrust about the true hover
    thrust; minus ``action_rate_penalty * |a - a_prev|^2``; minus ``crash_penalty`` when ``terminated`` (more
    than ``position_limit`` from the reference, tilt past 90 degrees, or a diverged state). ``truncated``
    after ``episode_seconds`` (default 5 s: 500, 250 and 50 steps at the three levels, the ``max_episode_steps``
    of the registered ids). ``info`` holds ``cost`` (the integral above) and ``t`` (s).
    """


class PlanarTrackEnv(HoverEnv):
    """Track a moving reference: a circle of radius ``radius`` (m) at ``speed`` (m/s) in the y-z plane.

    As :class:`PlanarHoverEnv`, with the observation extended by the reference velocity
    ``[vy_ref, vz_ref] / x_max[3:5]`` and 8 s episodes."""

    default_seconds = 8.0

    def __init__(self, action_level="motors", radius: float = 0.5, speed: float = 0.5,
                 episode_seconds: float | None = None, **kwargs):
        super().__init__(action_level, episode_seconds=episode_seconds, reference=circle_reference(radius, speed),
                         **kwargs)


class QuadHoverEnv(HoverEnv):
    """Hover the 3D quadrotor (13 states, Crazyflie parameters) at the origin.

    **Actions** ``Box(-1, 1)``: ``"motors"`` four rotor thrusts (as the planar env, 100 Hz);
    ``"attitude"`` ``[F, roll, pitch, yaw]`` setpoints (``F_hover + a0 * spread``, ``+-0.5 rad``,
    ``+-0.5 rad``, ``+-pi``) for the 500 Hz attitude loop, policy at 50 Hz; ``"waypoint"`` ``[x, y, z]``
    (``+-1 m``) for the cascade, policy at 10 Hz.
    **Observation** the 12-D error state ``[p, v, r, w] / x_max`` (r: rotation vector, rad; world-frame p, v;
    body rates w). Reward, termination, truncation and ``info`` as in :class:`PlanarHoverEnv`.
    """

    task_class = QuadTask

