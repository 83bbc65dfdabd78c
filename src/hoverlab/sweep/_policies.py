"""The policies a sweep can evaluate: one registry, name -> factory ``(env, **params) -> policy``.

A factory gets the batched env (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``) and
the spec's parameters and returns ``obs (N, obs_dim) -> action (N, action_dim)``. Adding a controller is
one line here, e.g. the MPC of ``hoverlab.rl`` once it exists::

    "mpc": "hoverlab.rl:mpc_policy",

Factories are named as ``"module:attribute"`` so that nothing is imported until a sweep uses it.
"""

from __future__ import annotations

import importlib
import inspect

import numpy as np

from .._validate import HoverlabError

#: policy kind -> factory ``(env, **params) -> policy``, as "module:attribute"
POLICIES: dict[str, str] = {
    "lqr": "hoverlab.sweep._policies:lqr",
    "pid": "hoverlab.rl:pid_policy",
    "file": "hoverlab.sweep._policies:from_file",
    "train": "hoverlab.sweep._policies:from_file",  # trained once per grid point, then read from its file
}

#: the training parameters of kind "train" (what ``hoverlab train`` takes)
TRAIN_PARAMS = ("algo", "seed", "iterations", "path")


def factory(kind: str):
    module, attr = POLICIES[kind].split(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise HoverlabError(f"policy kind {kind!r} needs {module}.{attr}, which this installation does not have "
                            f"({exc})") from None


def check_params(where: str, spec) -> None:
    """Reject parameters the factory does not take, before any work starts."""
    if spec.kind == "train":
        bad = sorted(set(spec.params) - set(TRAIN_PARAMS))
        if bad:
            raise HoverlabError(f"{where}: policy 'train' takes {', '.join(TRAIN_PARAMS[:3])}, got {', '.join(bad)}")
        algo = spec.params.get("algo", "lspi")
        if algo not in ("lspi", "ars"):
            raise HoverlabError(f"{where}.algo must be 'lspi' or 'ars' (PPO takes minutes per seed: train it with "
                                f"'hoverlab train --algo ppo' and sweep kind 'file'), got {algo!r}")
        return
    if spec.kind == "file" and not isinstance(spec.params.get("path"), str):
        raise HoverlabError(f"{where}.path must name a policy file (.npz or .zip), got {spec.params.get('path')!r}")
    sig = inspect.signature(factory(spec.kind))
    takes = [p for p in list(sig.parameters.values())[1:]]
    if any(p.kind is p.VAR_KEYWORD for p in takes):
        return
    names = {p.name for p in takes}
    bad = sorted(set(spec.params) - names)
    if bad:
        raise HoverlabError(f"{where}: policy {spec.kind!r} takes {', '.join(sorted(names)) or 'no parameters'}, "
                            f"got {', '.join(bad)}")


def make_policy(spec, env):
    """The policy of ``spec`` for the batched ``env``."""
    return factory(spec.kind)(env, **spec.params)


def from_file(env, path: str, **_train):
    """A saved policy (``.npz`` from ``hoverlab train``, ``.zip`` from Stable-Baselines3)."""
    from types import SimpleNamespace

    from ..rl import load_policy

    # load_policy checks the file against one env's spaces; the batched env's are per sub-env
    single = SimpleNamespace(observation_space=env.single_observation_space, action_space=env.single_action_space,
                             unwrapped=env.unwrapped)
    return load_policy(path, single)


def lqr(env, q_scale: float = 1.0, r_scale: float = 1.0, Q=None, R=None):
    """LQR about hover. Without weights it is ``hoverlab.rl.lqr_policy(env)`` (the task's Bryson weights);
    ``q_scale``/``r_scale`` multiply those weights and ``Q``/``R`` (diagonals, 6 and 2 entries, or full
    matrices) replace them, for Q/R sweeps."""
    from ..rl import lqr_policy

    nominal = lqr_policy(env)  # also refuses the action levels where LQR does not apply
    if Q is None and R is None and q_scale == 1.0 and r_scale == 1.0:
        return nominal
    from ..analysis import linearize
    from ..control import lqr as design

    task = env.unwrapped.task  # the task's weights and scales: see the note in _evaluate.py
    Qm = task.Q * q_scale if Q is None else _weight("Q", Q, task.Q.shape[0])
    Rm = task.R * r_scale if R is None else _weight("R", R, task.R.shape[0])
    for name, s in (("q_scale", q_scale), ("r_scale", r_scale)):
        if not (np.isfinite(s) and s > 0):
            raise HoverlabError(f"policy.{name} must be > 0, got {s}")
    A, B = linearize(task.nominal_model)
    K = design(A, B, Qm, Rm, dt=task.dt).K
    n = K.shape[1]

    def policy(obs):
        e = np.asarray(obs, float)[:, :n] * task.x_max[:n]
        return np.clip(-(e @ K.T) / task.u_scale[:, None], -1.0, 1.0)

    return policy


def _weight(name, value, n):
    arr = np.asarray(value, float)
    if arr.ndim == 1:
        if arr.size != n:
            raise HoverlabError(f"policy.{name} needs {n} diagonal entries, got {arr.size}")
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise HoverlabError(f"policy.{name} must be {n}x{n} or a diagonal of {n}, got shape {arr.shape}")
    return arr
