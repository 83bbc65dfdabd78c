"""Residual RL: the action is a baseline's plus a learned correction, ``u = -K x + pi(x)``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from ._baselines import lqr_policy, pid_policy


class ResidualWrapper(gym.Wrapper):
    """Adds a baseline controller under the agent: ``a_env = clip(base(obs) + scale * a_agent, -1, 1)``.

    ``base`` is ``"lqr"`` (default), ``"pid"`` or a callable ``obs -> action``. A zero agent action
    reproduces the baseline exactly, so a residual policy initialized at zero starts training at the
    baseline. ``info["base_action"]`` holds the baseline's part of each action.
    """

    def __init__(self, env, base="lqr", scale: float = 1.0):
        super().__init__(env)
        if callable(base):
            self.base = base
        elif base == "lqr":
            self.base = lqr_policy(env)
        elif base == "pid":
            self.base = pid_policy(env)
        else:
            raise ValueError(f"base must be 'lqr', 'pid' or a callable obs -> action, got {base!r}")
        if not np.isfinite(scale) or scale <= 0:
            raise ValueError(f"scale must be > 0, got {scale}")
        self.scale = float(scale)
        self._obs = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action):
        a = np.asarray(action, float)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a}")
        base = np.asarray(self.base(self._obs), float)
        obs, reward, terminated, truncated, info = self.env.step(np.clip(base + self.scale * a, -1.0, 1.0))
        self._obs = obs
        info = dict(info, base_action=base)
        return obs, reward, terminated, truncated, info
