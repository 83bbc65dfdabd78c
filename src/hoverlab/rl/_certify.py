"""The LQR certificate: does a policy recover the known optimum of the linear-quadratic hover (planar or 3D)?"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .._validate import HoverlabError
from ._baselines import evaluate
from ._lq import PlanarHoverLQEnv, QuadHoverLQEnv, standard_initial_states

#: (observation dim, action dim) -> the linear-quadratic problem that judges motor-level policies of that shape
_LQ_FOR_SPACES = {(6, 2): PlanarHoverLQEnv, (12, 4): QuadHoverLQEnv}


@dataclass
class Certificate:
    """How a policy compares with the exact LQR optimum on ``hoverlab/PlanarHoverLQ-v0`` or ``QuadHoverLQ-v0``."""

    cost_ratio: float  #: policy cost / optimal cost, summed over the standard initial states
    worst_cost_ratio: float  #: the largest per-state ratio
    optimal_cost: float  #: sum of the optimal episode costs (equal to sum x0'Px0 up to the episode tail)
    value_function_cost: float  #: sum of x0' P x0
    policy_cost: float
    gain: list  #: the policy's local gain K_pi = -du/dx at the origin (N per unit state)
    gain_lqr: list
    gain_error: float  #: |K_pi - K|_F / |K|_F
    bias: list  #: the policy's action at the origin, N (should be 0)
    spectral_radius: float  #: of Ad - Bd K_pi: < 1 means the local closed loop is stable
    verdict: str
    explanation: str
    env_id: str = "hoverlab/PlanarHoverLQ-v0"  #: the linear-quadratic problem it was judged on
    gain_size: float = float("nan")  #: |K_pi|_F / |K|_F
    gain_alignment: float = float("nan")  #: <K_pi, K>_F / (|K_pi|_F |K|_F), 1 when K_pi points along K

    def as_dict(self):
        return asdict(self)


def _spaces_of(policy):
    """``(obs_dim, action_dim, action_level)`` a policy declares, or ``None`` entries where it declares none."""
    obs_dim = act_dim = None
    space = getattr(policy, "observation_space", None)
    if space is not None and getattr(space, "shape", None):
        obs_dim = int(np.prod(space.shape))
    space = getattr(policy, "action_space", None)
    if space is not None and getattr(space, "shape", None):
        act_dim = int(np.prod(space.shape))
    obs_dim = getattr(policy, "obs_dim", obs_dim)
    act_dim = getattr(policy, "action_dim", act_dim)
    return obs_dim, act_dim, getattr(policy, "action_level", None)


def lq_env_for(policy, env_id: str | None = None) -> PlanarHoverLQEnv:
    """The linear-quadratic env that judges ``policy``: named by ``env_id`` (an LQ id or its nonlinear twin,
    ``hoverlab/PlanarHover-v0`` / ``QuadHover-v0``), else chosen from the spaces the policy declares, else by
    probing it with a zero observation of each size. Refuses a policy that fits neither."""
    ids = {"hoverlab/PlanarHoverLQ-v0": PlanarHoverLQEnv, "hoverlab/PlanarHover-v0": PlanarHoverLQEnv,
           "hoverlab/QuadHoverLQ-v0": QuadHoverLQEnv, "hoverlab/QuadHover-v0": QuadHoverLQEnv}
    if env_id is not None:
        if env_id not in ids:
            raise HoverlabError(f"env must be one of {', '.join(ids)} (the certificate judges motor-level hover "
                                f"policies), got {env_id!r}")
        return ids[env_id]()
    obs_dim, act_dim, _ = _spaces_of(policy)
    if obs_dim is not None and act_dim is not None:
        if (obs_dim, act_dim) not in _LQ_FOR_SPACES:
            raise HoverlabError(f"the certificate judges motor-level hover policies, mapping 6 observations to 2 rotor "
                                f"thrusts (planar) or 12 to 4 (3D); this policy maps {obs_dim} to {act_dim}")
        return _LQ_FOR_SPACES[(obs_dim, act_dim)]()
    for (n, m), cls in _LQ_FOR_SPACES.items():
        try:
            out = np.asarray(policy(np.zeros(n, np.float32)), float)
        except Exception:  # a policy built for the other size rejects this one: try the next
            continue
        if out.shape == (m,):
            return cls()
    raise HoverlabError("cannot tell which hover this policy flies: it declares no observation/action spaces and "
                        "maps neither a 6-D observation to 2 actions (planar) nor a 12-D one to 4 (3D); pass env=")


def _check_policy(policy, env, action_level):
    n, m = env.observation_space.shape[0], env.action_space.shape[0]
    obs_dim, act_dim, declared = _spaces_of(policy)
    if action_level is not None:
        from ..engine import ActionLevel
        from .._validate import choice

        action_level = choice("action_level", action_level, ActionLevel)
    level = action_level or declared
    if level is not None and str(getattr(level, "value", level)) != "motors":
        raise HoverlabError(f"the certificate judges motor-level policies (rotor thrusts), as LQR acts there; this "
                            f"policy acts at action_level {str(getattr(level, 'value', level))!r}, whose baseline is "
                            f"the PID cascade: compare it with `hoverlab rl evaluate --policy FILE --action-level "
                            f"{str(getattr(level, 'value', level))}` and pid instead")
    if (obs_dim is not None and obs_dim != n) or (act_dim is not None and act_dim != m):
        raise HoverlabError(f"the policy maps {obs_dim} observations to {act_dim} actions, but "
                            f"{type(env).__name__} has {n} and {m}")
    try:
        out = np.asarray(policy(np.zeros(n, np.float32)), float)
    except Exception as exc:
        raise HoverlabError(f"the policy fails on a {n}-D observation of {type(env).__name__} "
                            f"({type(exc).__name__}: {exc})") from None
    if out.shape != (m,):
        raise HoverlabError(f"the policy returns actions of shape {out.shape} for a {n}-D observation; "
                            f"{type(env).__name__} needs ({m},)")
    if not np.all(np.isfinite(out)):
        raise HoverlabError(f"the policy returns non-finite actions at the origin: {out}")
    if np.max(np.abs(out)) > 1e6:
        raise HoverlabError(f"the policy returns actions of size {np.max(np.abs(out)):.3g} at the origin, but actions "
                            f"are normalized (1 = the rotor's half-range): a scaling error in the policy")


def local_gain(policy, env: PlanarHoverLQEnv, step: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """``K_pi = -d du / dx`` at the origin by central differences, and the action at the origin (N)."""
    n, m = env.observation_space.shape[0], env.action_space.shape[0]
    zero = np.zeros(n, np.float32)
    bias = np.asarray(policy(zero), float)
    J = np.zeros((m, n))
    for i in range(n):
        e = np.zeros(n, np.float32)
        e[i] = step
        J[:, i] = (np.asarray(policy(e), float) - np.asarray(policy(-e), float)) / (2 * step)
    # obs = x / x_max and du = action_scale * a
    return -env.action_scale * J / env.x_max, bias * env.action_scale


def _episode_costs(env, policy, starts) -> np.ndarray:
    """Episode cost of ``policy`` from each start on the LQ env: all starts stepped together when the policy
    takes a batch of observations (same numbers as :func:`evaluate` on ``env``), else one episode at a time."""
    from ._task import OBS_BOUND

    X = np.array(starts, float)
    obs = np.clip(X / env.x_max, -OBS_BOUND, OBS_BOUND).astype(np.float32)
    try:
        a = np.asarray(policy(obs), float)
    except Exception:  # a policy for single observations only
        a = None
    if a is None or a.shape != (len(X), env.action_space.shape[0]):
        return np.array(evaluate(env, policy, starts)["costs"])
    total = np.zeros(len(X))
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(env.max_steps):
            if k:
                a = np.asarray(policy(obs), float)
            z = np.concatenate([X, a * env.action_scale], axis=1)
            total += np.einsum("ni,ij,nj->n", z, env.W, z)
            X = X @ env.Ad.T + (a * env.action_scale) @ env.Bd.T
            obs = np.clip(np.nan_to_num(X / env.x_max), -OBS_BOUND, OBS_BOUND).astype(np.float32)
    return np.where(np.isfinite(total), total, np.inf)


def _radius(env, K):
    return float(np.max(np.abs(np.linalg.eigvals(env.Ad - env.Bd @ K))))


def _why_unstable(env, K_pi, K, rho):
    """Tell an under-trained policy from a sign or scaling error by its local gain."""
    size = np.linalg.norm(K_pi) / np.linalg.norm(K)
    align = float(np.sum(K_pi * K) / (np.linalg.norm(K_pi) * np.linalg.norm(K))) if size > 0 else 0.0
    head = f"the policy's local gain leaves the hover unstable (spectral radius {rho:.4f} >= 1): "
    if size < 0.3:
        return head + (f"its gain is only {100 * size:.0f} % of K's size (alignment {align:+.2f}) and the hover is "
                       "open-loop unstable: under-trained (a policy near zero), train longer")
    if align < 0:
        return head + (f"its gain points against K (alignment {align:+.2f}, size {100 * size:.0f} % of K's): a sign "
                       "error — check the sign of the actions, of the observation, or of the reward")
    # the stabilizing scale nearest to 1 (in ratio) names the error
    for c in sorted(np.geomspace(0.02, 50, 61), key=lambda c: abs(np.log(c))):
        if _radius(env, c * K_pi) < 1.0:
            return head + (f"it is stable once scaled by {c:.3g} (alignment {align:+.2f}): a scaling error — check the "
                           "action normalization (a = du / action_scale) and the observation scale (x / x_max)")
    return head + (f"its gain is {100 * size:.0f} % of K's size with alignment {align:+.2f} and no scaling of it "
                   "stabilizes: under-trained or a wrong observation/action order")


def certify(policy, env: PlanarHoverLQEnv | None = None, cost_tol: float = 0.05, gain_tol: float = 0.1,
            action_level=None) -> Certificate:
    """Run ``policy`` (``obs -> action``, motor level) and the exact optimum from the standard initial states of
    the linear-quadratic hover and compare cost and local gain. ``cost_tol``/``gain_tol`` set the verdict.

    ``env`` defaults to the problem the policy's spaces name (planar ``PlanarHoverLQEnv`` for 6 -> 2, 3D
    ``QuadHoverLQEnv`` for 12 -> 4; see :func:`lq_env_for`). A policy at another action level (given by
    ``action_level`` or the policy's own ``action_level`` attribute, as :func:`load_policy` sets it) or with the
    wrong spaces is refused with :class:`~hoverlab.HoverlabError`: LQR's gain means nothing there.
    """
    for name, tol in (("cost_tol", cost_tol), ("gain_tol", gain_tol)):
        if not np.isfinite(tol) or tol <= 0:
            raise HoverlabError(f"{name} must be a fraction > 0 (0.05 = 5 %), got {tol}")
    env = env or lq_env_for(policy)
    _check_policy(policy, env, action_level)
    starts = standard_initial_states(env.x_max)
    opt = env.optimum()
    mine = _episode_costs(env, policy, starts)
    best = _episode_costs(env, env.optimal_action, starts)
    with np.errstate(over="ignore", invalid="ignore"):
        per_state = mine / best
        ratio = float(np.sum(mine) / np.sum(best))
    K_pi, bias = local_gain(policy, env)
    gain_error = float(np.linalg.norm(K_pi - opt.K) / np.linalg.norm(opt.K))
    size = float(np.linalg.norm(K_pi) / np.linalg.norm(opt.K))
    align = float(np.sum(K_pi * opt.K) / (np.linalg.norm(K_pi) * np.linalg.norm(opt.K))) if size > 0 else 0.0
    rho = _radius(env, K_pi)
    if rho >= 1.0 or not np.isfinite(ratio):
        verdict, why = "unstable", _why_unstable(env, K_pi, opt.K, rho)
    elif ratio - 1 <= cost_tol and gain_error <= gain_tol:
        verdict, why = "recovers LQR", (f"cost within {100 * (ratio - 1):.2f} % of the optimum and local gain within "
                                        f"{100 * gain_error:.1f} % of K")
    elif ratio - 1 <= cost_tol:
        verdict, why = "near-optimal cost", (f"cost within {100 * (ratio - 1):.2f} % of the optimum, but the local gain "
                                             f"differs from K by {100 * gain_error:.0f} % (a flat optimum, or a "
                                             "nonlinear policy that is optimal only on these states)")
    else:
        verdict, why = "suboptimal", (f"stable, but its cost is {100 * (ratio - 1):.1f} % above the optimum and its gain "
                                      f"{100 * gain_error:.0f} % from K: on the standard LQR problem a correct RL "
                                      "algorithm should come close to K")
    env_id = "hoverlab/QuadHoverLQ-v0" if isinstance(env, QuadHoverLQEnv) else "hoverlab/PlanarHoverLQ-v0"
    return Certificate(ratio, float(np.max(per_state)), float(np.sum(best)),
                       float(sum(opt.cost_to_go(x) for x in starts)), float(np.sum(mine)), K_pi.tolist(),
                       opt.K.tolist(), gain_error, bias.tolist(), rho, verdict, why, env_id, size, align)
