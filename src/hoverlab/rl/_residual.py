"""Residual RL: the action is a baseline's plus a learned correction, ``u = -K x + pi(x)``."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from .._validate import HoverlabError, positive
from ._baselines import lqr_policy, pid_policy
from ._randomization import DomainRandomization


class ResidualWrapper(gym.Wrapper):
    """Adds a baseline controller under the agent: ``a_env = clip(base(obs) + scale * a_agent, -1, 1)``.

    ``base`` is ``"lqr"`` (default), ``"pid"`` or a callable ``obs -> action``. A zero agent action
    reproduces the baseline exactly, so a residual policy initialized at zero starts training at the
    baseline. ``info["base_action"]`` holds the baseline's part of each action. ``scale`` defaults to 0.1:
    with a full-range residual (``scale=1``) an off-policy learner's exploration alone swamps LQR (SAC with
    SB3 defaults measured 3.9x LQR's cost after 13 k steps); for a learner that stays at or below LQR, see
    :func:`train_residual` (acceptance on held-out seeded scenarios).
    """

    def __init__(self, env, base="lqr", scale: float = 0.1):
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


# -- residual RL on the batched env: starts at LQR, never accepts an update that is worse on held-out scenarios --

@dataclass(frozen=True)
class ResidualScenario:
    """The conditions residual RL is trained and judged under: domain randomization, a constant wind (N,
    world frame) and a model mismatch that LQR, designed on the nominal vehicle, does not know about.

    ``trim="nominal"``: action 0 is the nominal vehicle's hover thrust, as on a real vehicle whose mass is not
    measured; the heavier vehicle then sags under LQR (no integral action) — a residual can learn the missing
    thrust, while the randomized part (mass, inertia, arm, motor ranges, gusts) is what it must be robust to."""

    randomization: DomainRandomization = DomainRandomization(wind=0.005)
    wind: tuple = (0.01, 0.0, 0.0)
    mismatch: tuple = (("mass", 1.1),)
    trim: str = "nominal"

    def env_kwargs(self):
        return {"randomization": self.randomization, "wind": list(self.wind), "mismatch": dict(self.mismatch),
                "trim": self.trim}


@dataclass(frozen=True)
class ResidualConfig:
    """ARS on a linear residual ``a = lqr(obs) + scale * (W obs + b)`` from ``W = b = 0`` (exactly LQR), with an
    acceptance test: an update is kept only if it lowers the mean episode cost on ``validation`` held-out seeded
    scenarios (the same vehicles, winds and starts for the candidate and the incumbent), so the accepted policy
    is never worse than LQR on them. Defaults: a small residual range and perturbations (``scale = 0.1``,
    ``noise = 0.02``), as a full-range residual with full-range exploration swamps LQR."""

    iterations: int = 30
    directions: int = 16
    top: int = 8
    step_size: float = 0.05
    noise: float = 0.02
    scale: float = 0.1  #: residual range as a fraction of the normalized action range
    horizon_s: float = 2.0  #: training rollouts, s
    validation: int = 64  #: held-out scenarios of the acceptance test
    validation_s: float = 5.0  #: length of each validation episode, s (the env's episode)
    seed: int = 0

    def __post_init__(self):
        for name in ("iterations", "directions", "top", "validation"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise HoverlabError(f"{name} must be a positive integer, got {v}")
        if self.top > self.directions:
            raise HoverlabError(f"top must be in 1..directions ({self.directions}), got {self.top}")
        for name in ("step_size", "noise", "scale", "horizon_s", "validation_s"):
            positive(name, getattr(self, name))


def _episode_costs(venv, W, b, scale, seed, steps=None):
    """Cost of each sub-environment's first episode (crash penalty included) under ``base + scale (W obs + b)``;
    ``W`` is ``(na, ns)`` for all or ``(N, na, ns)`` per sub-environment."""
    base = lqr_policy(venv)  # per vehicle: the action scale follows each vehicle's trim
    obs, _ = venv.reset(seed=seed)
    total = np.zeros(venv.num_envs)
    alive = np.ones(venv.num_envs, bool)
    for _ in range(steps or venv.max_steps):
        o = obs.astype(float)
        res = np.einsum("nij,nj->ni", W, o) if W.ndim == 3 else o @ W.T
        obs, r, term, trunc, _ = venv.step(base(o) + scale * (res + b))
        total -= np.where(alive, r, 0.0)
        alive &= ~(term | trunc)
        if not alive.any():
            break
    return total


def train_residual(kind: str = "quad_hover", scenario: ResidualScenario | None = None,
                   config: ResidualConfig | None = None, progress: bool = False, stream=None) -> dict:
    """Residual RL on top of LQR under ``scenario``; returns the policy ``(W, b, scale)``, the acceptance
    history and the validation costs. Judge it with :func:`compare_with_lqr` on other seeds."""
    from ._vector import HoverVectorEnv

    cfg, sc = config or ResidualConfig(), scenario or ResidualScenario()
    stream = stream or sys.stderr
    if kind not in ("planar_hover", "quad_hover"):
        raise HoverlabError(f"kind must be 'planar_hover' or 'quad_hover', got {kind!r}")
    kw = sc.env_kwargs()
    if kind == "planar_hover":
        kw["wind"] = kw["wind"][:2]
    train = HoverVectorEnv(2 * cfg.directions, kind, episode_seconds=cfg.horizon_s, **kw)
    valid = HoverVectorEnv(cfg.validation, kind, episode_seconds=cfg.validation_s, **kw)
    na, ns = train.single_action_space.shape[0], train.single_observation_space.shape[0]
    rng = np.random.default_rng(cfg.seed)
    val_seed = int(rng.integers(2**31))
    W, b = np.zeros((na, ns)), np.zeros(na)
    lqr_cost = best = float(np.mean(_episode_costs(valid, W, b, cfg.scale, val_seed)))
    history = [(0, lqr_cost, True)]
    t0 = time.perf_counter()
    for it in range(1, cfg.iterations + 1):
        dW = rng.standard_normal((cfg.directions, na, ns))
        db = rng.standard_normal((cfg.directions, na))
        Ws = np.concatenate([W + cfg.noise * dW, W - cfg.noise * dW])
        bs = np.concatenate([b + cfg.noise * db, b - cfg.noise * db])
        cost = _episode_costs(train, Ws, bs, cfg.scale, int(rng.integers(2**31)))
        c_plus, c_minus = cost[:cfg.directions], cost[cfg.directions:]
        top = np.argsort(np.minimum(c_plus, c_minus))[:cfg.top]
        sigma = np.std(np.concatenate([c_plus[top], c_minus[top]])) + 1e-12
        step = cfg.step_size / (cfg.top * sigma)
        W_new = W - step * np.einsum("k,kij->ij", c_plus[top] - c_minus[top], dW[top])
        b_new = b - step * (c_plus[top] - c_minus[top]) @ db[top]
        val = float(np.mean(_episode_costs(valid, W_new, b_new, cfg.scale, val_seed)))
        accepted = val < best
        if accepted:
            W, b, best = W_new, b_new, val
        history.append((it, val, accepted))
        if progress:
            print(f"\rresidual it {it:3d}  validation cost / LQR {best / lqr_cost:.4f}  "
                  f"{time.perf_counter() - t0:5.1f} s", end="", file=stream, flush=True)
    if progress:
        print(file=stream)
    return {"W": W, "b": b, "scale": cfg.scale, "kind": kind, "scenario": sc, "history": history,
            "validation_lqr_cost": lqr_cost, "validation_cost": best, "seconds": time.perf_counter() - t0}


def compare_with_lqr(result: dict, scenarios: int = 128, seed: int = 12345) -> dict:
    """Residual vs LQR on the same ``scenarios`` seeded scenarios (not the validation ones): mean costs, their
    ratio and the paired difference's standard error."""
    from ._vector import HoverVectorEnv

    kw = result["scenario"].env_kwargs()
    if result["kind"] == "planar_hover":
        kw["wind"] = kw["wind"][:2]
    venv = HoverVectorEnv(scenarios, result["kind"], **kw)
    W = result["W"]
    res = _episode_costs(venv, W, result["b"], result["scale"], seed)
    lqr = _episode_costs(venv, np.zeros_like(W), np.zeros_like(result["b"]), result["scale"], seed)
    d = res - lqr
    return {"residual_cost": float(res.mean()), "lqr_cost": float(lqr.mean()), "ratio": float(res.mean() / lqr.mean()),
            "paired_difference": float(d.mean()), "paired_se": float(d.std(ddof=1) / np.sqrt(d.size)),
            "scenarios": scenarios, "better_fraction": float(np.mean(d < 0))}
