"""The LQR certificate: does a policy recover the known optimum of the linear-quadratic hover?"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ._baselines import evaluate
from ._lq import PlanarHoverLQEnv, standard_initial_states


@dataclass
class Certificate:
    """How a policy compares with the exact LQR optimum on ``hoverlab/PlanarHoverLQ-v0``."""

    cost_ratio: float  #: policy cost / optimal cost, summed over the standard initial states
    worst_cost_ratio: float  #: the largest per-state ratio
    optimal_cost: float  #: sum of the optimal episode costs (equal to sum x0'Px0 up to the episode tail)
    value_function_cost: float  #: sum of x0' P x0
    policy_cost: float
    gain: list  #: the policy's local gain K_pi = -du/dx at the origin (N per unit state)
    gain_lqr: list
    gain_error: float  #: |K_pi - K|_F / |K|_F
    bias: list  #: the policy's action at the origin (should be 0)
    spectral_radius: float  #: of Ad - Bd K_pi: < 1 means the local closed loop is stable
    verdict: str
    explanation: str

    def as_dict(self):
        return asdict(self)


def local_gain(policy, env: PlanarHoverLQEnv, step: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """``K_pi = -d du / dx`` at the origin by central differences, and the action at the origin."""
    zero = np.zeros(6, np.float32)
    bias = np.asarray(policy(zero), float)
    J = np.zeros((2, 6))
    for i in range(6):
        e = np.zeros(6, np.float32)
        e[i] = step
        J[:, i] = (np.asarray(policy(e), float) - np.asarray(policy(-e), float)) / (2 * step)
    # obs = x / x_max and du = action_scale * a
    return -env.action_scale * J / env.x_max, bias * env.action_scale


def certify(policy, env: PlanarHoverLQEnv | None = None, cost_tol: float = 0.05, gain_tol: float = 0.1) -> Certificate:
    """Run ``policy`` (``obs -> action``) and the exact optimum from the standard initial states of the
    linear-quadratic hover and compare cost and local gain. ``cost_tol``/``gain_tol`` set the verdict."""
    env = env or PlanarHoverLQEnv()
    starts = standard_initial_states(env.x_max)
    opt = env.optimum()
    mine = evaluate(env, policy, starts)
    best = evaluate(env, env.optimal_action, starts)
    per_state = np.array(mine["costs"]) / np.array(best["costs"])
    ratio = float(np.sum(mine["costs"]) / np.sum(best["costs"]))
    K_pi, bias = local_gain(policy, env)
    gain_error = float(np.linalg.norm(K_pi - opt.K) / np.linalg.norm(opt.K))
    rho = float(np.max(np.abs(np.linalg.eigvals(env.Ad - env.Bd @ K_pi))))
    if rho >= 1.0:
        verdict, why = "unstable", (f"the policy's local gain leaves the hover unstable (spectral radius {rho:.4f} >= 1): "
                                    "suspect the implementation (signs, action scaling, observation order) first")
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
    return Certificate(ratio, float(per_state.max()), float(np.sum(best["costs"])),
                       float(sum(opt.cost_to_go(x) for x in starts)), float(np.sum(mine["costs"])), K_pi.tolist(),
                       opt.K.tolist(), gain_error, bias.tolist(), rho, verdict, why)
