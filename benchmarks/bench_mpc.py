"""MPC solve time per control step (planar and 3D, horizon 20, 500 Hz), median over repeats, against the
LQR step ``u = u* - K e`` measured in the same run. Run with ``OPENBLAS_NUM_THREADS=1``.

Goal: <= 1 ms planar, <= 3 ms 3D (so the MPC keeps up at 500 Hz). The states are drawn so that the thrust
limits are active (the rollout shortcut is off: every step is an OSQP solve, warm-started from the last)."""

from __future__ import annotations

import json
import os
import time

import numpy as np

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _time(fn, states, repeats=5):
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for x in states:
            fn(x)
        per.append((time.perf_counter() - t0) / len(states))
    return float(np.median(per))


def main(steps: int = 300, repeats: int = 5, quick: bool = False) -> dict:
    if quick:  # run_all.py --quick
        steps, repeats = 60, 3
    from hoverlab.analysis import linearize
    from hoverlab.control import LinearMPC, lqr
    from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor
    from hoverlab.studies._common import bryson_weights

    out = {}
    rng = np.random.default_rng(0)
    for name, model, scale in (("planar", PlanarQuadrotor(PlanarQuadrotorParams.crazyflie()),
                                np.array([2.0, 1.0, 0.8, 1.0, 1.0, 3.0])),
                               ("3d", Quadrotor(), np.array([1.0] * 3 + [1.0] * 3 + [0.6, 0.6, 0.3] + [3.0] * 3))):
        A, B = linearize(model, error_state=isinstance(model, Quadrotor))
        Q, R = bryson_weights(model)
        _, u_eq = model.equilibrium()
        mpc = LinearMPC(A, B, Q, R, dt=0.002, horizon=20, u_min=model.u_min - u_eq, u_max=model.u_max - u_eq,
                        skip_unconstrained=False)
        K = lqr(A, B, Q, R, dt=0.002).K
        # a slowly moving state, as in closed loop, so the warm start is realistic
        walk = np.cumsum(0.05 * rng.standard_normal((steps, A.shape[0])), axis=0)
        states = np.sin(walk) * scale
        t_mpc = _time(mpc.control, states, repeats)
        t_lqr = _time(lambda x: u_eq - K @ x, states, repeats)
        out[name] = {"mpc_ms": 1e3 * t_mpc, "lqr_ms": 1e3 * t_lqr, "ratio": t_mpc / t_lqr,
                     "goal_ms": 1.0 if name == "planar" else 3.0, "variables": mpc.num_variables,
                     "stats": mpc.stats.as_dict()}
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
