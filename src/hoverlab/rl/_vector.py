"""A native vectorized environment: N vehicles, each with its own parameters, in one compiled call a step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._validate import HoverlabError, all_finite, ShapeError, as_array, describe
from ..engine._levels import LEVEL_CODE
from . import _task_kernels as K
from ..stack import circle_reference
from ._task import OBS_BOUND, PlanarTask, QuadTask, episode_steps

#: task name -> (task class, default episode length in s, takes a circle reference)
TASKS = {"planar_hover": (PlanarTask, 5.0, False), "planar_track": (PlanarTask, 8.0, True),
         "quad_hover": (QuadTask, 5.0, False)}


class HoverVectorEnv(VectorEnv):
    """``num_envs`` copies of a hoverlab task stepped together (``gymnasium.vector.VectorEnv``).

    ``task``: ``"planar_hover"``, ``"planar_track"`` or ``"quad_hover"``; other keywords as the single
    environments (``action_level``, ``randomization``, ``wind``, ``radius``/``speed`` for tracking…). Each
    sub-environment draws its own vehicle from the domain randomization at every reset. Autoreset follows
    Gymnasium's default ``NEXT_STEP`` mode: the step after an episode ends returns that sub-environment's first
    observation of the next episode, with reward 0 and both flags False, ignoring its action. ``infos`` holds
    ``cost`` (per sub-environment) on every step. ``reset(options=...)`` may declare the episode's vehicles
    instead of drawing them: ``{"vehicles": {"mass": (N,), ...scale factors}, "wind": (N, 2|3) N, "x0": (N, nx)}``;
    ``reset(options={"reset_mask": mask})`` restarts only the masked sub-environments (Gymnasium's partial reset).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 64, task: str = "planar_hover", episode_seconds: float | None = None,
                 max_episode_steps: int | None = None, render_mode=None, **kwargs):
        if isinstance(num_envs, bool) or int(num_envs) != num_envs or num_envs < 1:
            raise HoverlabError(f"num_envs must be a positive integer, got {num_envs!r}")
        if task not in TASKS:
            raise HoverlabError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
        if render_mode is not None:
            raise HoverlabError("HoverVectorEnv does not render; render a single environment instead")
        self.num_envs = int(num_envs)
        cls, seconds, track = TASKS[task]
        if track:
            kwargs["reference"] = circle_reference(kwargs.pop("radius", 0.5), kwargs.pop("speed", 0.5))
        self.task = cls(self.num_envs, **kwargs)
        self.max_steps = episode_steps(self.task.level, seconds if episode_seconds is None else episode_seconds,
                                       self.task.control_hz)
        # gymnasium.make_vec passes the registered limit; an explicit episode_seconds overrides it
        if max_episode_steps is not None and episode_seconds is None and int(max_episode_steps) != self.max_steps:
            raise HoverlabError(f"max_episode_steps = {max_episode_steps} disagrees with the task's episode length "
                                f"({self.max_steps} steps at the {self.task.level.value} level); pass episode_seconds "
                                f"instead")
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (self.task.action_dim,), np.float32)
        self.single_observation_space = gym.spaces.Box(-OBS_BOUND, OBS_BOUND, (self.task.obs_dim,), np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        b = self.task.batch
        self._args = (b.planar, b.B, b.G, b.T, self.task._obs, self.task._crashed, LEVEL_CODE[self.task.level],
                      b.n_sub, b.att_every, b.pos_every, b.method, b.dt, self.task._xinv,
                      self.task.reference is not None, self.task.position_limit)
        self.steps = None

    @property
    def x(self) -> np.ndarray:
        """States of the sub-environments, ``(num_envs, nx)``."""
        return self.task.batch.x

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(seed)
        options = dict(options or {})
        unknown = set(options) - {"x0", "vehicles", "wind", "reset_mask"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; valid: ['reset_mask', 'vehicles', 'wind', 'x0']")
        rng, task = self.np_random, self.task
        if "reset_mask" in options:
            return self._reset_some(options)
        if "vehicles" in options or "wind" in options:
            self._declare_vehicles(options.get("vehicles", {}), options.get("wind"))
        elif task.randomization is not None:
            task.sample_vehicles(rng)
        if "x0" in options:
            x0 = as_array("options['x0']", options["x0"], finite=False)
            if x0.ndim != 2 or x0.shape[0] != self.num_envs or x0.shape[1] not in (task.nx, task.n_err) \
                    or not np.all(np.isfinite(x0)):
                raise ValueError(f"options['x0'] must be finite, of shape ({self.num_envs}, {task.nx}) or "
                                 f"({self.num_envs}, {task.n_err}) (the error state), got shape {x0.shape}")
            task.start(task.lift(x0))
        else:
            task.start(task.lift(task.initial_states(rng, self.num_envs)))
        self.steps = np.zeros(self.num_envs, dtype=int)
        self.prev_action = np.zeros((self.num_envs, task.action_dim))
        self.needs_reset = np.zeros(self.num_envs, dtype=bool)
        task.refresh(0.0)
        return task.observation(rng), {}

    def _reset_some(self, options):
        """Gymnasium's partial reset: only the sub-environments in ``reset_mask`` start a new episode."""
        if self.steps is None:
            raise gym.error.ResetNeeded("reset() every sub-environment once before a partial reset")
        if set(options) != {"reset_mask"}:
            raise ValueError("reset_mask cannot be combined with other reset options")
        mask = np.asarray(options["reset_mask"])
        if mask.dtype != bool or mask.shape != (self.num_envs,):
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},), got "
                             f"{mask.dtype} {mask.shape}")
        idx = np.flatnonzero(mask)
        rng, task = self.np_random, self.task
        if idx.size:
            if task.randomization is not None:
                task.sample_vehicles(rng, idx)
            task.start(task.lift(task.initial_states(rng, idx.size)), idx)
            self.steps[idx] = 0
            self.prev_action[idx] = 0.0
            self.needs_reset[idx] = False
        task.refresh(0.0 if task.reference is None else self.steps * task.dt)
        return task.observation(rng), {}

    def _declare_vehicles(self, vehicles, wind):
        """Set the sub-environments' vehicles from declared scale factors (a sweep's scenarios)."""
        task, n = self.task, self.num_envs
        if not isinstance(vehicles, dict) or set(vehicles) - {"mass", "inertia", "arm", "motor"}:
            raise ValueError("options['vehicles'] must be a dict of scale factors with keys among mass, inertia, arm, "
                             f"motor, got {vehicles!r}")
        factors = {}
        for k in ("mass", "inertia", "arm", "motor"):
            name = f"options['vehicles'][{k!r}]"
            v = as_array(name, vehicles.get(k, 1.0))
            if v.ndim > 1 or (v.ndim == 1 and v.shape[0] not in (1, n)):
                raise ShapeError(f"{name} must be a scalar or {n} scale factors (one per sub-environment), got shape "
                                 f"{v.shape}", name)
            v = np.broadcast_to(v, (n,))
            if not np.all(v > 0):
                raise HoverlabError(f"{name} must be positive scale factors, got {describe(v)}", name)
            factors[k] = v
        if wind is None:
            w = np.zeros((n, task.wind_dim))
        else:
            w = as_array("options['wind']", wind)
            if w.shape not in ((task.wind_dim,), (n, task.wind_dim)):
                raise ShapeError(f"options['wind'] must have shape ({n}, {task.wind_dim}) or ({task.wind_dim},) (N), "
                                 f"got {w.shape}", "options['wind']")
            w = np.broadcast_to(w, (n, task.wind_dim))
        task.set_vehicles(wind=w, **factors)

    def step(self, actions):
        if self.steps is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        task = self.task
        a = actions if type(actions) is np.ndarray and actions.dtype.kind == "f" else as_array(
            "actions", actions, finite=False, what=f" (shape ({self.num_envs}, {task.action_dim}))")
        a = np.asarray(a, dtype=np.float64)
        if a.shape != (self.num_envs, task.action_dim):
            raise ValueError(f"actions must have shape ({self.num_envs}, {task.action_dim}), got {a.shape}")
        if not all_finite(a):
            bad = np.argwhere(~np.all(np.isfinite(a), axis=1)).ravel()[:5].tolist()
            raise ValueError(f"actions must be finite; sub-environments {bad} got NaN or inf")
        if task.reference is not None:
            task._fill_reference(self.steps * task.dt)
        task.batch.set_action(a)
        K.step_all(*self._args)
        reward = -task.batch.cost
        if task.action_rate_penalty:
            a = np.clip(a, -1.0, 1.0)
            reward = reward - task.action_rate_penalty * np.sum((a - self.prev_action) ** 2, axis=1)
            self.prev_action = a
        terminated = task._crashed.copy()
        reward = reward - task.crash_penalty * terminated
        self.steps = self.steps + 1
        truncated = self.steps >= self.max_steps
        # sub-environments that ended on the previous step start their next episode now
        idx = np.flatnonzero(self.needs_reset)
        if idx.size:
            rng = self.np_random
            if task.randomization is not None:
                task.sample_vehicles(rng, idx)
            task.start(task.lift(task.initial_states(rng, idx.size)), idx)
            self.steps[idx] = 0
            self.prev_action[idx] = 0.0
            reward[idx], terminated[idx], truncated[idx] = 0.0, False, False
            task.refresh(0.0 if task.reference is None else self.steps * task.dt)
        self.needs_reset = terminated | truncated
        return task.observation(self.np_random), reward, terminated, truncated, {"cost": task.batch.cost}
