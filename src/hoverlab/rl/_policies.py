"""Policies from files: hoverlab's own linear policies (.npz) and saved Stable-Baselines3 models (.zip)."""

from __future__ import annotations

import pathlib

import numpy as np

from .._validate import HoverlabError


class LinearPolicy:
    """``a = clip(W obs + b, -1, 1)``, optionally on top of a baseline (residual RL: ``a = base + W obs``).

    ``W`` has shape ``(action_dim, obs_dim)``. Saved by ``hoverlab train`` as ``.npz``.
    """

    def __init__(self, W, b=None, base=None):
        self.W = np.asarray(W, float)
        self.b = np.zeros(self.W.shape[0]) if b is None else np.asarray(b, float)
        self.base = base

    def __call__(self, obs):
        o = np.asarray(obs, float)
        a = o @ self.W.T + self.b
        if self.base is not None:
            a = a + self.base(obs)
        return np.clip(a, -1.0, 1.0)

    def save(self, path, **meta):
        np.savez(path, W=self.W, b=self.b, **{k: np.asarray(v) for k, v in meta.items()})

    @property
    def obs_dim(self):
        return self.W.shape[1]

    @property
    def action_dim(self):
        return self.W.shape[0]


def load_policy(path, env):
    """A policy ``obs -> action`` from ``.npz`` (hoverlab) or ``.zip`` (Stable-Baselines3), checked against
    ``env``'s observation and action spaces."""
    path = pathlib.Path(path)
    if not path.exists():
        raise HoverlabError(f"no policy file at {path}")
    obs_shape = env.observation_space.shape
    act_shape = env.action_space.shape
    if path.suffix == ".npz":
        data = np.load(path)
        if "W" not in data:
            raise HoverlabError(f"{path} is not a hoverlab linear policy (no array 'W')")
        policy = LinearPolicy(data["W"], data["b"] if "b" in data else None)
        if (policy.action_dim,) != act_shape or (policy.obs_dim,) != obs_shape:
            raise HoverlabError(f"policy {path.name} maps observations of shape ({policy.obs_dim},) to actions of "
                                f"shape ({policy.action_dim},), but the env has observations {obs_shape} and "
                                f"actions {act_shape}")
        if "residual" in data and bool(data["residual"]):
            from ._baselines import lqr_policy

            policy.base = lqr_policy(env)
        return policy
    if path.suffix == ".zip":
        try:
            import stable_baselines3 as sb3
        except ImportError:
            raise HoverlabError("loading a .zip model needs Stable-Baselines3: pip install 'hoverlab[rl]' "
                                "torch==2.13.0") from None
        model, errors = None, []
        for name in ("PPO", "SAC", "TD3", "A2C", "DDPG"):
            try:
                model = getattr(sb3, name).load(str(path), device="cpu")
                break
            except Exception as exc:  # the wrong algorithm class fails to load its policy
                errors.append(f"{name}: {type(exc).__name__}")
        if model is None:
            raise HoverlabError(f"{path} is not a Stable-Baselines3 model this version can load ({'; '.join(errors)})")
        if model.observation_space.shape != obs_shape or model.action_space.shape != act_shape:
            raise HoverlabError(f"the model in {path.name} was trained with observations {model.observation_space.shape} "
                                f"and actions {model.action_space.shape}; the env has {obs_shape} and {act_shape}")
        return lambda obs: model.predict(np.asarray(obs, np.float32), deterministic=True)[0]
    raise HoverlabError(f"unknown policy file type {path.suffix!r}; expected .npz (hoverlab) or .zip "
                        f"(Stable-Baselines3)")
