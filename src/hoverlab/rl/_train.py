"""Training: Augmented Random Search on the batched task (fast, NumPy only), or SB3 PPO (optional).

ARS (Mania, Guy & Recht, 2018) searches linear policies ``a = W obs`` with antithetic random
perturbations, all rolled out in one batched call. On hover, where the optimum is nearly linear, it
reaches LQR's cost in seconds on two CPU cores.
"""

from __future__ import annotations

import pathlib
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .._validate import HoverlabError, positive
from ._baselines import evaluate, lqr_gain, standard_evaluation_states
from ._policies import LinearPolicy
from ..engine import ActionLevel
from ._task import PlanarTask, QuadTask


@dataclass
class ARSConfig:
    directions: int = 32  #: random directions per iteration (2x rollouts)
    top: int = 16  #: best directions used in the update
    step_size: float = 0.02
    noise: float = 0.03  #: perturbation scale, in action per unit observation
    horizon_s: float = 3.0  #: length of each training rollout, s
    iterations: int = 300
    eval_every: int = 10
    target: float | None = 0.05  #: stop once the evaluation cost is within this fraction of LQR's
    seed: int = 0
    residual: bool = False  #: learn a correction on top of LQR (starts exactly at LQR)

    def __post_init__(self):
        if self.top > self.directions or self.top < 1:
            raise HoverlabError(f"top must be in 1..directions ({self.directions}), got {self.top}")
        positive("step_size", self.step_size)
        positive("noise", self.noise)
        positive("horizon_s", self.horizon_s, unit="s")


@dataclass
class TrainResult:
    policy: LinearPolicy
    history: list = field(default_factory=list)  #: (iteration, seconds, eval cost, cost / LQR cost)
    lqr_cost: float = float("nan")
    seconds_to_target: float | None = None
    env_steps: int = 0
    interrupted: bool = False
    path: pathlib.Path | None = None

    def summary(self):
        last = self.history[-1] if self.history else None
        return {"iterations": last[0] if last else 0, "seconds": last[1] if last else 0.0,
                "eval_cost": last[2] if last else None, "lqr_cost": self.lqr_cost,
                "ratio_to_lqr": last[3] if last else None, "seconds_to_target": self.seconds_to_target,
                "env_steps": self.env_steps, "interrupted": self.interrupted,
                "policy_file": str(self.path) if self.path else None}


def _batched_lqr(task, K):
    n = K.shape[1]

    def base(obs):
        e = obs[:, :n] * task.x_max[:n]
        return np.clip(-(e @ K.T) / task.u_scale[:, None], -1.0, 1.0)

    return base


def rollout_returns(task, Ws, x0, steps, rng, base=None):
    """Total reward of each policy ``W_i`` (shape ``(N, act, obs)``) from ``x0[i]`` over ``steps`` steps,
    crashes ending an episode with the task's penalty."""
    x = task.lift(x0)
    task.start_stack(x, rng)
    alive = np.ones(len(x), bool)
    total = np.zeros(len(x))
    for k in range(steps):
        t = k * task.dt
        obs = task.observe(x, t)
        a = np.einsum("nij,nj->ni", Ws, obs)
        if base is not None:
            a = a + base(obs)
        x, _, cost = task.advance(x, np.clip(a, -1.0, 1.0), t, rng)
        total -= np.where(alive, cost, 0.0)
        crashed = alive & task.crashed(x, t + task.dt)
        total -= task.crash_penalty * crashed
        alive &= ~crashed
        if not alive.any():
            break
        x = np.where(alive[:, None], x, task.lift(np.zeros((len(x), task.x_max.size))))
    return total


def make_eval_env(kind: str, action_level: str):
    from ._envs import PlanarHoverEnv, QuadHoverEnv

    return (QuadHoverEnv if kind == "quad_hover" else PlanarHoverEnv)(action_level)


def train_ars(kind: str = "planar_hover", action_level: str = "motors", config: ARSConfig | None = None,
              out_dir=None, progress: bool = True, stream=None) -> TrainResult:
    """Train a linear hover policy with ARS; evaluates against LQR every ``eval_every`` iterations on the
    standard evaluation states, saves ``policy.npz`` checkpoints in ``out_dir``, and stops at the target
    or on Ctrl-C (saving what it has)."""
    cfg = config or ARSConfig()
    stream = stream or sys.stderr
    if kind not in ("planar_hover", "quad_hover"):
        raise HoverlabError(f"train supports kind 'planar_hover' or 'quad_hover', got {kind!r}")
    if ActionLevel(action_level) is not ActionLevel.MOTORS and cfg.residual:
        raise HoverlabError("residual training sits on LQR, which acts on rotor thrusts: use action_level 'motors'")
    rng = np.random.default_rng(cfg.seed)
    n = 2 * cfg.directions
    task = (QuadTask if kind == "quad_hover" else PlanarTask)(n, action_level)
    K = lqr_gain(task) if ActionLevel(action_level) is ActionLevel.MOTORS else None
    base = _batched_lqr(task, K) if cfg.residual else None
    steps = int(round(cfg.horizon_s * task.control_hz))
    W = np.zeros((task.action_dim, task.obs_dim))
    env = make_eval_env(kind, action_level)
    starts = standard_evaluation_states(env)
    from ._baselines import lqr_policy, pid_policy

    reference = lqr_policy(env) if K is not None else pid_policy(env)
    lqr_cost = evaluate(env, reference, starts)["mean_cost"]
    single_base = lqr_policy(env) if cfg.residual else None
    result = TrainResult(LinearPolicy(W.copy(), base=single_base), lqr_cost=lqr_cost)
    out = pathlib.Path(out_dir) if out_dir else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    def checkpoint():
        if out:
            result.path = out / "policy.npz"
            result.policy.save(result.path, residual=cfg.residual, kind=kind, action_level=action_level)

    def report(it):
        cost = evaluate(env, result.policy, starts)["mean_cost"]
        elapsed = time.perf_counter() - start
        ratio = cost / lqr_cost
        result.history.append((it, elapsed, cost, ratio))
        if progress:
            filled = int(30 * it / cfg.iterations)
            print(f"\r[{'#' * filled}{'.' * (30 - filled)}] it {it:4d}/{cfg.iterations}  eval cost {cost:.4f}  "
                  f"LQR {lqr_cost:.4f}  ({100 * (ratio - 1):+.1f} %)  {elapsed:5.1f} s", end="", file=stream, flush=True)
        checkpoint()
        return ratio

    try:
        report(0)
        for it in range(1, cfg.iterations + 1):
            delta = rng.standard_normal((cfg.directions,) + W.shape)
            Ws = np.concatenate([W + cfg.noise * delta, W - cfg.noise * delta])
            x0 = task.initial_states(rng, cfg.directions)
            if task.randomization is not None:
                task.sample_vehicles(rng)
            returns = rollout_returns(task, Ws, np.concatenate([x0, x0]), steps, rng, base)
            result.env_steps += n * steps
            r_plus, r_minus = returns[: cfg.directions], returns[cfg.directions:]
            best = np.argsort(-np.maximum(r_plus, r_minus))[: cfg.top]
            sigma = np.std(np.concatenate([r_plus[best], r_minus[best]])) + 1e-12
            W = W + cfg.step_size / (cfg.top * sigma) * np.einsum("k,kij->ij", r_plus[best] - r_minus[best], delta[best])
            result.policy.W = W.copy()
            if it % cfg.eval_every == 0 or it == cfg.iterations:
                ratio = report(it)
                if result.seconds_to_target is None and cfg.target is not None and ratio <= 1 + cfg.target:
                    result.seconds_to_target = result.history[-1][1]
                    break
    except KeyboardInterrupt:
        result.interrupted = True
        checkpoint()
    if progress:
        print(file=stream)
    return result


def train_ppo(kind: str = "planar_hover", timesteps: int = 300_000, out_dir=None, seed: int = 0,
              eval_every: int = 20_000, progress: bool = True, stream=None):
    """Stable-Baselines3 PPO (optional extra) on the native batched env with the recommended settings: a thin
    wrapper over :func:`hoverlab.rl.train_sb3` kept for its return value ``(model, path to ppo.zip, history of
    (env steps, seconds, eval cost, cost / LQR))``."""
    from ._sb3 import train_sb3

    env_id = {"planar_hover": "hoverlab/PlanarHover-v0", "quad_hover": "hoverlab/QuadHover-v0"}.get(kind)
    if env_id is None:
        raise HoverlabError(f"kind must be 'planar_hover' or 'quad_hover', got {kind!r}")
    model, history, info = train_sb3("ppo", env_id, timesteps=timesteps, seed=seed, out_dir=out_dir,
                                     eval_every=eval_every, progress=progress, stream=stream)
    path = None
    if out_dir:
        path = pathlib.Path(out_dir) / "ppo.zip"
        model.save(str(path))
    return model, path, [(h[0], h[1], h[3], h[4]) for h in history]


@dataclass
class LSPIConfig:
    """Least-squares policy iteration with a quadratic Q-function (Bradtke, Ydstie & Barto, 1994).

    Each iteration collects short exploratory rollouts of the current linear policy in the batched
    env, fits ``Q(s, a) = [s; a; 1]' H [s; a; 1]`` to the Bellman equation by LSTD-Q, and takes the
    greedy policy ``a = -H_aa^-1 H_as s``. The discount starts low (the first policy, zero, does not
    stabilize the hover) and is annealed to ``gamma_final``.
    """

    iterations: int = 12
    envs: int = 256  #: rollouts per iteration
    horizon_s: float = 0.5  #: length of each exploratory rollout, s
    exploration: float = 0.1  #: std of the action noise
    gammas: tuple = (0.9, 0.95, 0.98, 0.99, 0.995, 0.998, 0.999, 1.0)
    gamma_final: float = 1.0
    target: float | None = 0.05
    seed: int = 0

    def gamma(self, it):
        return self.gammas[it] if it < len(self.gammas) else self.gamma_final


def _quadratic_features(z):
    n = z.shape[1]
    iu = np.triu_indices(n)
    outer = z[:, :, None] * z[:, None, :]
    scale = np.where(iu[0] == iu[1], 1.0, 2.0)  # off-diagonal terms appear twice in z'Hz
    return outer[:, iu[0], iu[1]] * scale, iu


def train_lspi(kind: str = "planar_hover", config: LSPIConfig | None = None, out_dir=None, progress: bool = True,
               stream=None) -> TrainResult:
    """Model-free policy iteration on the motor-level hover; returns a :class:`TrainResult` whose policy
    is linear (``a = W obs``) and is evaluated against LQR on the standard states after every iteration."""
    cfg = config or LSPIConfig()
    stream = stream or sys.stderr
    if kind != "planar_hover":
        raise HoverlabError("LSPI training is implemented for kind 'planar_hover' only: on the 3D hover the first "
                            "greedy policies from the zero policy are not stabilizing and the Q-fit stalls (use ARS)")
    rng = np.random.default_rng(cfg.seed)
    task = (QuadTask if kind == "quad_hover" else PlanarTask)(cfg.envs, "motors")
    env = make_eval_env(kind, "motors")
    starts = standard_evaluation_states(env)
    from ._baselines import lqr_policy

    lqr_cost = evaluate(env, lqr_policy(env), starts)["mean_cost"]
    W = np.zeros((task.action_dim, task.obs_dim))
    result = TrainResult(LinearPolicy(W.copy()), lqr_cost=lqr_cost)
    steps = int(round(cfg.horizon_s * task.control_hz))
    out = pathlib.Path(out_dir) if out_dir else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    ns, na = task.obs_dim, task.action_dim

    def report(it):
        cost = evaluate(env, result.policy, starts)["mean_cost"]
        elapsed = time.perf_counter() - start
        result.history.append((it, elapsed, cost, cost / lqr_cost))
        if progress:
            print(f"\rLSPI it {it:3d}/{cfg.iterations}  eval cost {cost:.4f}  LQR {lqr_cost:.4f}  "
                  f"({100 * (cost / lqr_cost - 1):+.2f} %)  {elapsed:5.2f} s", end="", file=stream, flush=True)
        if out:
            result.path = out / "policy.npz"
            result.policy.save(result.path, residual=False, kind=kind, action_level="motors")
        return cost / lqr_cost

    try:
        report(0)
        for it in range(cfg.iterations):
            gamma = cfg.gamma(it)
            x = task.lift(task.initial_states(rng, cfg.envs))
            feats, next_feats, costs = [], [], []
            alive = np.ones(cfg.envs, bool)
            obs = task.observe(x, 0.0).astype(float)
            for k in range(steps):
                a = np.clip(obs @ W.T + cfg.exploration * rng.standard_normal((cfg.envs, na)), -1.0, 1.0)
                x, _, cost = task.advance(x, a, k * task.dt, rng)
                result.env_steps += cfg.envs
                nxt = task.observe(x, (k + 1) * task.dt).astype(float)
                # clipped actions break the quadratic model of Q: keep only transitions inside the limits
                alive = alive & ~task.crashed(x, (k + 1) * task.dt)
                ok = alive & np.all(np.abs(a) < 1.0, axis=1)
                z = np.concatenate([obs, a, np.ones((cfg.envs, 1))], axis=1)[ok]
                z_next = np.concatenate([nxt, np.clip(nxt @ W.T, -1, 1), np.ones((cfg.envs, 1))], axis=1)[ok]
                feats.append(z)
                next_feats.append(z_next)
                costs.append(cost[ok])
                obs = np.where(alive[:, None], nxt, 0.0)
                x = np.where(alive[:, None], x, task.lift(np.zeros((cfg.envs, task.x_max.size))))
            phi, iu = _quadratic_features(np.concatenate(feats))
            phi_next, _ = _quadratic_features(np.concatenate(next_feats))
            c = np.concatenate(costs)
            # LSTD-Q: phi' (phi - gamma phi_next) w = phi' c, lightly regularized
            M = phi.T @ (phi - gamma * phi_next) + 1e-8 * np.eye(phi.shape[1])
            w = np.linalg.solve(M, phi.T @ c)
            H = np.zeros((ns + na + 1, ns + na + 1))
            H[iu] = w
            H = H + H.T - np.diag(np.diag(H))  # w holds the upper triangle
            Haa, Has = H[ns:ns + na, ns:ns + na], H[ns:ns + na, :ns]
            if np.all(np.linalg.eigvalsh(Haa) > 0):
                W = -np.linalg.solve(Haa, Has)
            result.policy.W = W.copy()
            ratio = report(it + 1)
            if (result.seconds_to_target is None and cfg.target is not None and ratio <= 1 + cfg.target
                    and gamma >= cfg.gamma_final):
                result.seconds_to_target = result.history[-1][1]
                break
    except KeyboardInterrupt:
        result.interrupted = True
    if progress:
        print(file=stream)
    return result
