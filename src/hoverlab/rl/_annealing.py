"""Model-free policy iteration from the zero policy, made to work on the 3D hover by discount annealing.

Plain least-squares policy iteration (LSPI with a quadratic Q, Bradtke, Ydstie & Barto, 1994) from the
zero policy fails on the hover: the zero policy is not stabilizing, the undiscounted Q-function of an
unstable policy does not exist, and the greedy policies of a badly fitted Q are unstable in turn. Discount
annealing (Perdomo, Umenberger & Simchowitz, 2021, "Stabilizing dynamical systems via policy gradient
methods", NeurIPS) fixes that: with discount ``gamma`` the problem is the undiscounted one for the damped
system ``sqrt(gamma) (A, B)``, which any policy — zero included — stabilizes when ``gamma`` is small enough.
Solve that problem (here: a few LSTD-Q policy-improvement steps), then raise ``gamma`` only as far as the
current policy still stabilizes the damped system, and repeat until ``gamma = 1``: every policy along the
way is stabilizing for the problem it is improved on, and the last one is the undiscounted optimum.

Perdomo et al. choose the next discount from the current policy's discounted cost; this implementation
measures the same margin model-free from a deterministic rollout of the current policy — its per-step
growth rate ``rho_hat`` (the slope of ``log |obs|``) — and sets ``gamma <- min(1, safety / rho_hat^2,
1 - (1 - gamma) * shrink)``. It never reads the model's ``A, B``: everything comes from
``HoverVectorEnv.reset/step`` transitions and rewards.
"""

from __future__ import annotations

import csv
import pathlib
import sys
import time
from dataclasses import dataclass

import numpy as np

from .._validate import HoverlabError, positive
from ._baselines import evaluate, lqr_policy, standard_evaluation_states
from ._policies import LinearPolicy
from ._train import TrainResult, make_eval_env

_KINDS = {"planar_hover": "hoverlab/PlanarHover-v0", "quad_hover": "hoverlab/QuadHover-v0"}


@dataclass(frozen=True)
class AnnealedLSPIConfig:
    """Settings of :func:`train_annealed_lspi` (defaults: 3D hover from zero in a few seconds on 2 cores)."""

    iterations: int = 30  #: policy-improvement steps at most
    envs: int = 256  #: vehicles per batch of exploratory rollouts
    horizon_s: float = 0.4  #: length of each exploratory rollout, s
    init_scale: float = 0.2  #: exploratory starts uniform in this fraction of x_max: near hover, where Q is quadratic
    exploration: float = 0.1  #: std of the Gaussian action noise (normalized action units)
    gamma0: float = 0.9  #: first discount: the zero policy stabilizes the damped hover for any gamma < 1
    shrink: float = 0.2  #: at most this fraction of the discount gap 1 - gamma is left after each raise
    safety: float = 0.98  #: the damped closed loop's measured growth rate sqrt(gamma) rho_hat stays below this
    probe_s: float = 1.0  #: length of the deterministic rollout that measures rho_hat, s
    tol: float = 0.02  #: at gamma = 1, converged when |W_new - W| / |W| is below this
    reuse: int = 3  #: exploratory batches kept for the off-policy LSTD-Q fit
    ridge: float = 1e-6  #: Tikhonov term of the LSTD-Q solve (relative to the feature scale)
    target: float | None = 0.05  #: the final check: cost within this fraction of LQR's
    seed: int = 0

    def __post_init__(self):
        if int(self.iterations) != self.iterations or self.iterations < 1:
            raise HoverlabError(f"iterations must be a positive integer, got {self.iterations}")
        if int(self.reuse) != self.reuse or self.reuse < 1:
            raise HoverlabError(f"reuse must be a positive integer (batches), got {self.reuse}")
        if int(self.envs) != self.envs or self.envs < 8:
            raise HoverlabError(f"envs must be an integer >= 8, got {self.envs}")
        positive("horizon_s", self.horizon_s, unit="s")
        positive("exploration", self.exploration)
        positive("init_scale", self.init_scale)
        positive("probe_s", self.probe_s, unit="s")
        for name in ("gamma0", "shrink", "safety"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 < v < 1):
                raise HoverlabError(f"{name} must be in (0, 1), got {v}")
        positive("tol", self.tol)
        if self.target is not None:
            positive("target", self.target)


def _features(z):
    """Upper-triangle quadratic features with ``z' H z = features(z) . w`` for the upper triangle ``w`` of H."""
    n = z.shape[1]
    iu = np.triu_indices(n)
    scale = np.where(iu[0] == iu[1], 1.0, 2.0)
    return (z[:, iu[0]] * z[:, iu[1]]) * scale, iu


def _vector_env(kind, n, seconds, init_scale):
    from ._vector import HoverVectorEnv

    return HoverVectorEnv(n, kind, action_level="motors", episode_seconds=seconds, init_scale=init_scale)


def _collect(env, W, b, sigma, rng, seed):
    """Exploratory transitions ``(obs, a, cost, obs_next)`` of ``a = W obs + b + noise`` from one batch of
    episodes, without crashes, resets or clipped actions (they break the quadratic model of Q)."""
    obs, _ = env.reset(seed=seed)
    obs = obs.astype(float)
    alive = np.ones(env.num_envs, bool)
    out = ([], [], [], [])
    na = W.shape[0]
    for _ in range(env.max_steps):
        a = obs @ W.T + b + sigma * rng.standard_normal((env.num_envs, na))
        nxt, reward, terminated, truncated, _ = env.step(a)
        nxt = nxt.astype(float)
        ok = alive & ~terminated & ~truncated & np.all(np.abs(a) < 1.0, axis=1)
        for store, v in zip(out, (obs, a, -reward, nxt)):
            store.append(v[ok])
        alive &= ~(terminated | truncated)
        if not alive.any():
            break
        obs = nxt
    return [np.concatenate(v) for v in out]


def _growth_rate(env, W, b, seed):
    """Per-step growth rate of ``|obs|`` under the deterministic policy: the slope of ``log |obs|`` over the
    second half of the probe, or up to the first crash (``inf`` if one comes within 10 steps)."""
    obs, _ = env.reset(seed=seed)
    logs = []
    for _ in range(env.max_steps - 1):
        obs, _, terminated, truncated, _ = env.step(obs.astype(float) @ W.T + b)
        if terminated.any():
            if len(logs) < 20:
                return float("inf")
            logs = np.asarray(logs)
            return float(max(np.exp(np.polyfit(np.arange(logs.size), logs, 1)[0]), 1.0 + 1e-6))
        logs.append(np.log(np.mean(np.sum(obs.astype(float) ** 2, axis=1)) + 1e-300) / 2)
    logs = np.asarray(logs)
    half = logs[len(logs) // 2:]
    slope = np.polyfit(np.arange(half.size), half, 1)[0]
    return float(np.exp(slope))


def _lstdq_greedy(data, W, b, gamma, ridge):
    """LSTD-Q for the linear policy ``(W, b)`` at discount ``gamma``, and the greedy policy of the fitted Q."""
    obs, a, cost, nxt = data
    ns, na = obs.shape[1], a.shape[1]
    one = np.ones((len(obs), 1))
    z = np.concatenate([obs, a, one], axis=1)
    z_next = np.concatenate([nxt, nxt @ W.T + b, one], axis=1)
    phi, iu = _features(z)
    phi_next, _ = _features(z_next)
    M = phi.T @ (phi - gamma * phi_next)
    M += ridge * np.trace(M) / M.shape[0] * np.eye(M.shape[0])
    w = np.linalg.solve(M, phi.T @ cost)
    H = np.zeros((ns + na + 1, ns + na + 1))
    H[iu] = w
    H = H + H.T - np.diag(np.diag(H))  # w holds the upper triangle
    Haa, Has, ha = H[ns:ns + na, ns:ns + na], H[ns:ns + na, :ns], H[ns:ns + na, -1]
    if not np.all(np.linalg.eigvalsh(Haa) > 0):
        return None
    return -np.linalg.solve(Haa, Has), -np.linalg.solve(Haa, ha)


def train_annealed_lspi(kind: str = "quad_hover", config: AnnealedLSPIConfig | None = None, out_dir=None,
                        progress: bool = True, stream=None, callback=None) -> TrainResult:
    """Model-free LSPI with discount annealing from the zero policy on the motor-level hover (planar or 3D).

    Returns a :class:`TrainResult` whose ``policy`` is linear (``a = W obs + b``); ``history`` rows are
    ``(iteration, seconds, eval cost or nan, cost / LQR or nan, gamma)`` — the (slow) evaluation on the
    standard states runs once at the start (LQR's cost) and when the iteration converges at ``gamma = 1``.
    ``callback(row)`` is called after every iteration; with ``out_dir`` each iteration checkpoints
    ``policy.npz`` and appends to ``progress.csv`` (discount, measured growth rate, accepted or not); Ctrl-C
    keeps (and saves) the last policy.
    """
    cfg = config or AnnealedLSPIConfig()
    stream = stream or sys.stderr
    if kind not in _KINDS:
        raise HoverlabError(f"kind must be one of {', '.join(_KINDS)}, got {kind!r}")
    rng = np.random.default_rng(cfg.seed)
    collect_env = _vector_env(kind, cfg.envs, cfg.horizon_s, cfg.init_scale)
    probe_env = _vector_env(kind, 16, cfg.probe_s, 0.5)
    na = collect_env.single_action_space.shape[0]
    ns = collect_env.single_observation_space.shape[0]
    W, b = np.zeros((na, ns)), np.zeros(na)
    start = time.perf_counter()
    eval_env = make_eval_env(kind, "motors")
    starts = standard_evaluation_states(eval_env)
    lqr_cost = evaluate(eval_env, lqr_policy(eval_env), starts)["mean_cost"]
    result = TrainResult(LinearPolicy(W.copy(), b.copy(), action_level="motors"), lqr_cost=lqr_cost)
    out = pathlib.Path(out_dir) if out_dir else None
    if out:
        out.mkdir(parents=True, exist_ok=True)

    def save():
        if out:
            result.path = out / "policy.npz"
            result.policy.save(result.path, residual=False, kind=kind, algo="lspi-annealed")

    log = None
    if out:
        log = open(out / "progress.csv", "w", newline="")
        writer = csv.writer(log)
        writer.writerow(["iteration", "wall_s", "gamma", "growth_rate", "change", "accepted", "eval_cost",
                         "ratio_to_lqr"])

    gamma = gamma_safe = cfg.gamma0
    batches = []
    seed_base = int(rng.integers(2**31))
    try:
        for it in range(1, cfg.iterations + 1):
            # LSTD-Q is off-policy: the last few batches are reused (the next action is the current policy's)
            batches = (batches + [_collect(collect_env, W, b, cfg.exploration, rng, seed_base + it)])[-cfg.reuse:]
            result.env_steps += cfg.envs * collect_env.max_steps
            data = [np.concatenate(v) for v in zip(*batches)]
            gamma_used = gamma
            greedy = _lstdq_greedy(data, W, b, gamma, cfg.ridge)
            change, rho = float("inf"), float("inf")
            if greedy is not None:
                rho = _growth_rate(probe_env, *greedy, seed_base - it)
                result.env_steps += probe_env.num_envs * probe_env.max_steps
            # the improved policy must stabilize the damped problem it was improved on (sqrt(gamma) rho < 1):
            # if not, the discount was raised too far for the fit — keep the policy, halve the last raise
            accepted = greedy is not None and np.sqrt(gamma) * rho < 1.0
            if accepted:
                change = np.linalg.norm(greedy[0] - W) / max(np.linalg.norm(greedy[0]), 1e-12)
                W, b = greedy
                result.policy.W, result.policy.b = W.copy(), b.copy()
                rho_accepted = rho
            elif gamma > gamma_safe:
                gamma = gamma_safe + 0.5 * (gamma - gamma_safe)
            cost = ratio = float("nan")
            converged = accepted and gamma >= 1.0 and change < cfg.tol and rho < 1.0
            if converged or it == cfg.iterations:
                cost = evaluate(eval_env, result.policy, starts)["mean_cost"]
                ratio = cost / lqr_cost
            row = (it, time.perf_counter() - start, cost, ratio, gamma_used)
            result.history.append(row)
            save()
            if log:
                writer.writerow([it, row[1], gamma_used, rho, change, accepted, cost, ratio])
                log.flush()
            if callback:
                callback(row)
            if progress:
                print(f"\rLSPI-DA it {it:3d}  gamma {gamma_used:.4f}  growth {rho:.4f}/step  change {change:.3g}  "
                      f"{row[1]:5.2f} s", end="", file=stream, flush=True)
            if converged:
                if cfg.target is None or ratio <= 1 + cfg.target:
                    result.seconds_to_target = row[1]
                break
            if accepted and gamma < 1.0:
                # raise the discount only as far as the current policy keeps the damped loop stable
                gamma_safe = gamma
                gap = 1.0 - gamma
                gamma = min(1.0, max(gamma, min(cfg.safety / rho_accepted**2, 1.0 - gap * cfg.shrink)))
                if gamma > 1.0 - 1e-4:
                    gamma = 1.0
    except KeyboardInterrupt:
        result.interrupted = True
        save()
    finally:
        if log:
            log.close()
    if progress:
        print(file=stream)
    return result
