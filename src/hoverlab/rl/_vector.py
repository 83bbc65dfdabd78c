"""A native vectorized environment: N vehicles, each with its own parameters, in one batched call."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._validate import HoverlabError
from ._envs import PlanarTrackEnv
from ._quad_task import QuadTask
from ._task import OBS_BOUND, PlanarTask

_TASKS = ("planar_hover", "planar_track", "quad_hover")


class HoverVectorEnv(VectorEnv):
    """``num_envs`` copies of a hoverlab task stepped together (``gymnasium.vector.VectorEnv``).

    ``task``: ``"planar_hover"``, ``"planar_track"`` or ``"quad_hover"``; other keywords as the single
    environments (``action_level``, ``randomization``, ``wind``…). Each sub-environment draws its own
    vehicle from the domain randomization at every reset. Autoreset follows Gymnasium's default
    ``NEXT_STEP`` mode: the step after an episode ends returns that sub-environment's first observation
    of the next episode, with reward 0 and both flags False, ignoring its action.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 64, task: str = "planar_hover", episode_seconds: float | None = None,
                 max_episode_steps: int | None = None, render_mode=None, **kwargs):
        if int(num_envs) != num_envs or num_envs < 1:
            raise HoverlabError(f"num_envs must be a positive integer, got {num_envs}")
        if task not in _TASKS:
            raise HoverlabError(f"unknown task {task!r}; expected one of {', '.join(_TASKS)}")
        self.num_envs = int(num_envs)
        if task == "planar_track":
            proto = PlanarTrackEnv(**{k: v for k, v in kwargs.items() if k in ("action_level", "radius", "speed")})
            kwargs = {k: v for k, v in kwargs.items() if k not in ("radius", "speed")}
            kwargs["reference"] = proto.task.reference
            episode_seconds = episode_seconds or 8.0
        cls = QuadTask if task == "quad_hover" else PlanarTask
        self.task = cls(self.num_envs, **kwargs)
        self.max_steps = int(round((episode_seconds or 5.0) * self.task.control_hz))
        if max_episode_steps is not None and episode_seconds is None and "action_level" not in kwargs:
            self.max_steps = int(max_episode_steps)  # the registered limit, at the default action level
        if render_mode is not None:
            raise HoverlabError("HoverVectorEnv does not render; render a single environment instead")
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (self.task.action_dim,), np.float32)
        self.single_observation_space = gym.spaces.Box(-OBS_BOUND, OBS_BOUND, (self.task.obs_dim,), np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.x = None

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seed)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; HoverVectorEnv takes none")
        rng = self.np_random
        if self.task.randomization is not None:
            self.task.sample_vehicles(rng)
        self.x = self.task.lift(self.task.initial_states(rng, self.num_envs))
        self.steps = np.zeros(self.num_envs, dtype=int)
        self.prev_action = np.zeros((self.num_envs, self.task.action_dim))
        self.needs_reset = np.zeros(self.num_envs, dtype=bool)
        self.task.start_stack(self.x, rng)
        return self.task.observe(self.x, self.steps * self.task.dt, rng), {}

    def step(self, actions):
        if self.x is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, self.task.action_dim):
            raise ValueError(f"actions must have shape ({self.num_envs}, {self.task.action_dim}), got {a.shape}")
        if not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.all(np.isfinite(a), axis=1)).ravel()[:5].tolist()
            raise ValueError(f"actions must be finite; sub-environments {bad} got NaN or inf")
        a = np.clip(a, -1.0, 1.0)
        t = self.steps * self.task.dt
        x, _, cost = self.task.advance(self.x, a, t, self.np_random)
        self.steps = self.steps + 1
        da = a - self.prev_action
        reward = -cost - self.task.action_rate_penalty * np.sum(da * da, axis=1)
        self.prev_action = a
        terminated = self.task.crashed(x, self.steps * self.task.dt)
        reward = reward - self.task.crash_penalty * terminated
        truncated = self.steps >= self.max_steps
        # sub-environments that ended on the previous step start their next episode now
        idx = np.flatnonzero(self.needs_reset)
        if idx.size:
            if self.task.randomization is not None:
                self.task.sample_vehicles(self.np_random, idx)
            x[idx] = self.task.lift(self.task.initial_states(self.np_random, idx.size))
            self.steps[idx] = 0
            self.prev_action[idx] = 0.0
            reward[idx], terminated[idx], truncated[idx] = 0.0, False, False
            self.task.start_stack(x, self.np_random, idx)
            if self.task._stack is not None:
                self.task._stack.bus["x"] = x
        x = np.where(np.isfinite(x), x, 0.0)
        self.x = x
        self.needs_reset = terminated | truncated
        obs = self.task.observe(x, self.steps * self.task.dt, self.np_random)
        return obs, reward.astype(np.float64), terminated, truncated, {}
