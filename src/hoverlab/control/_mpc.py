"""Linear MPC with rotor-thrust box constraints, solved as a sparse QP by OSQP, warm-started.

The prediction model is the ZOH discretization of the hover linearization with the exact sampled-data
cost of :func:`~hoverlab.control.lqr` (Van Loan), and the terminal cost is the discrete LQR's ``P``.
So when no constraint is active along the horizon the QP's optimum is the LQR input, exactly: the
unconstrained finite-horizon problem with terminal cost ``P`` is the infinite-horizon one.

OSQP (Stellato et al., "OSQP: an operator splitting solver for quadratic programs", 2020) is chosen
because it factors the KKT matrix once and then only updates vectors: the initial state enters the
bounds of the first equality block, so each step is ``update(l=..., u=...)`` and a warm-started solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .._block import Block
from .._validate import HoverlabError, as_vector, integer, positive
from ..models import PlanarQuadrotor, Quadrotor
from ._lqr import _check_lqr_inputs, lqr, sampled_data_weights


#: longest prediction horizon LinearMPC accepts, steps (its QP has horizon * (n + m) variables)
MAX_HORIZON = 1000


@dataclass
class MPCStats:
    """Counts of one controller's solves. ``fallbacks`` = ``infeasible + not_converged``: the steps where
    saturated LQR flew instead of the QP's answer."""

    steps: int = 0  #: calls of :meth:`MPC.control`
    unconstrained: int = 0  #: the LQR rollout met every constraint, so it was the optimum (no QP needed)
    solved: int = 0  #: QPs solved to tolerance
    infeasible: int = 0  #: QPs OSQP proved infeasible (state bounds that cannot be met)
    not_converged: int = 0  #: QPs that hit the iteration limit or came back inaccurate
    iterations: int = 0  #: total ADMM iterations

    @property
    def fallbacks(self) -> int:
        return self.infeasible + self.not_converged

    def as_dict(self) -> dict:
        return {"steps": self.steps, "unconstrained": self.unconstrained, "solved": self.solved,
                "infeasible": self.infeasible, "not_converged": self.not_converged, "fallbacks": self.fallbacks,
                "iterations": self.iterations}


class LinearMPC:
    """``min sum_k (x_k'Qd x_k + 2 x_k'Nd u_k + u_k'Rd u_k) + x_N' P x_N`` over ``u_0..u_{N-1}`` subject to
    ``x_{k+1} = Ad x_k + Bd u_k``, ``u_min <= u_k <= u_max`` and, optionally, ``x_min <= x_k <= x_max``
    for ``k = 1..N`` (use ``+-inf`` for free entries), all in deviation coordinates.

    ``A, B, Q, R`` are continuous time (1/s, weights per second); ``dt`` (s) is the step of the prediction
    and of the controller. :meth:`control` returns ``u_0``; if the QP is infeasible or does not converge
    it returns the saturated LQR input ``clip(-K x, u_min, u_max)`` and counts it in :attr:`stats`.

    ``skip_unconstrained`` first rolls the LQR out over the horizon: if it meets every constraint it is
    the QP's optimum (a convex QP whose unconstrained minimizer is feasible), and OSQP is not called.
    """

    def __init__(self, A, B, Q, R, dt: float, horizon: int = 20, u_min=None, u_max=None, x_min=None, x_max=None,
                 eps: float = 1e-5, max_iter: int = 4000, polish: bool = False, skip_unconstrained: bool = True):
        import osqp

        A, B, Q, R = _check_lqr_inputs(A, B, Q, R)
        self.dt = positive("dt", dt, unit="s")
        self.N = N = integer("horizon", horizon, low=1, high=MAX_HORIZON,
                             what=" (prediction steps; the QP grows with the horizon)")
        n, m = B.shape
        self.n, self.m = n, m
        self.u_min = np.full(m, -np.inf) if u_min is None else as_vector("u_min", u_min, m).copy()
        self.u_max = np.full(m, np.inf) if u_max is None else as_vector("u_max", u_max, m).copy()
        self.x_min = np.full(n, -np.inf) if x_min is None else np.asarray(x_min, float).reshape(n).copy()
        self.x_max = np.full(n, np.inf) if x_max is None else np.asarray(x_max, float).reshape(n).copy()
        for name, lo, hi in (("u", self.u_min, self.u_max), ("x", self.x_min, self.x_max)):
            if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
                raise HoverlabError(f"{name}_min must be <= {name}_max entrywise (no NaN), got {lo} and {hi}")
        if np.any(self.u_min > 0) or np.any(self.u_max < 0):
            raise HoverlabError(f"u = 0 (the operating point) must lie within [u_min, u_max], got {self.u_min} and "
                                f"{self.u_max}; the deviation coordinates are about a trim the motors can hold")
        self.skip_unconstrained = skip_unconstrained
        Ad, Bd, Qd, Rd, Nd = sampled_data_weights(A, B, Q, R, dt)
        self.lqr = lqr(A, B, Q, R, dt=dt)
        self.K, self.P = self.lqr.K, self.lqr.P
        self.Ad, self.Bd = Ad, Bd
        self.Acl = Ad - Bd @ self.K
        self.stats = MPCStats()

        # z = [x_0, ..., x_N, u_0, ..., u_{N-1}]; OSQP minimizes 1/2 z'Hz + q'z
        nx_all = (N + 1) * n
        H = sp.lil_matrix((nx_all + N * m, nx_all + N * m))
        for k in range(N):
            xi, ui = slice(k * n, (k + 1) * n), slice(nx_all + k * m, nx_all + (k + 1) * m)
            H[xi, xi] = Qd
            H[xi, ui] = Nd
            H[ui, xi] = Nd.T
            H[ui, ui] = Rd
        H[N * n:nx_all, N * n:nx_all] = self.P
        H = 2.0 * sp.csc_matrix(H)
        # equality: x_0 = x_init, x_{k+1} - Ad x_k - Bd u_k = 0
        Ax = sp.kron(sp.eye(N + 1), -sp.eye(n)) + sp.kron(sp.eye(N + 1, k=-1), sp.csc_matrix(Ad))
        Bu = sp.kron(sp.vstack([sp.csc_matrix((1, N)), sp.eye(N)]), sp.csc_matrix(Bd))
        Aeq = sp.hstack([Ax, Bu])
        rows = [Aeq, sp.hstack([sp.csc_matrix((N * m, nx_all)), sp.eye(N * m)])]
        lo = [np.zeros(nx_all), np.tile(self.u_min, N)]
        hi = [np.zeros(nx_all), np.tile(self.u_max, N)]
        bounded = np.isfinite(self.x_min) | np.isfinite(self.x_max)
        self.state_bounded = bool(np.any(bounded))
        if self.state_bounded:
            sel = sp.csc_matrix(np.eye(n)[bounded])
            S = sp.kron(sp.hstack([sp.csc_matrix((N, 1)), sp.eye(N)]), sel)
            rows.append(sp.hstack([S, sp.csc_matrix((S.shape[0], N * m))]))
            lo.append(np.tile(np.where(np.isfinite(self.x_min), self.x_min, -np.inf)[bounded], N))
            hi.append(np.tile(np.where(np.isfinite(self.x_max), self.x_max, np.inf)[bounded], N))
        self._l = np.concatenate(lo)
        self._u = np.concatenate(hi)
        self._u_start = nx_all  # index of u_0 in z
        self.solver = osqp.OSQP()
        self.solver.setup(P=sp.triu(H, format="csc"), q=np.zeros(H.shape[0]), A=sp.csc_matrix(sp.vstack(rows)),
                          l=self._l, u=self._u, eps_abs=eps, eps_rel=eps, max_iter=max_iter, polishing=polish,
                          warm_starting=True, verbose=False)
        self._solved_code = osqp.SolverStatus.OSQP_SOLVED
        self._infeasible_codes = {osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE,
                                  osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE}
        self._warm = {}

    @property
    def num_variables(self) -> int:
        return (self.N + 1) * self.n + self.N * self.m

    def saturated_lqr(self, x) -> np.ndarray:
        """``clip(-K x, u_min, u_max)``, the fallback."""
        return np.clip(-np.asarray(x, float) @ self.K.T, self.u_min, self.u_max)

    def _lqr_rollout_feasible(self, x) -> bool:
        tol = 1e-12
        for k in range(self.N):
            u = -self.K @ x
            if np.any(u < self.u_min - tol) or np.any(u > self.u_max + tol):
                return False
            x = self.Acl @ x
            if self.state_bounded and (np.any(x < self.x_min - tol) or np.any(x > self.x_max + tol)):
                return False
        return True

    def control(self, x, key=0) -> np.ndarray:
        """The first input of the optimal plan from deviation state ``x`` (``(n,)``); ``key`` names the vehicle
        whose previous solution warm-starts this one (batches keep one per vehicle)."""
        x = np.asarray(x, float)
        self.stats.steps += 1
        if not np.all(np.isfinite(x)):
            raise HoverlabError(f"MPC state must be finite, got {x}")
        if self.skip_unconstrained and self._lqr_rollout_feasible(x.copy()):
            self.stats.unconstrained += 1
            return -self.K @ x
        n = self.n
        self._l[:n] = -x
        self._u[:n] = -x
        self.solver.update(l=self._l, u=self._u)
        warm = self._warm.get(key)
        if warm is not None:
            self.solver.warm_start(x=warm[0], y=warm[1])
        res = self.solver.solve(raise_error=False)
        self.stats.iterations += int(res.info.iter)
        if res.info.status_val == self._solved_code:
            self.stats.solved += 1
            self._warm[key] = (res.x, res.y)
            return res.x[self._u_start:self._u_start + self.m].copy()
        if res.info.status_val in self._infeasible_codes:
            self.stats.infeasible += 1
        else:
            self.stats.not_converged += 1
        self._warm.pop(key, None)
        return self.saturated_lqr(x)

    def reset(self):
        """Forget the warm starts and zero the counters."""
        self._warm.clear()
        self.stats = MPCStats()


def _quad_kind(model):
    if isinstance(model, Quadrotor):
        return True
    if isinstance(model, PlanarQuadrotor):
        return False
    raise HoverlabError(f"needs a planar or 3D quadrotor model, got {getattr(model, 'name', type(model).__name__)}")


class _InnerLoop(Block):
    """Shared shape of the hover controllers below: read ``x_hat`` and ``waypoint``, write ``rotor_cmd``.

    Also callable as ``policy(t, x_hat, waypoint)`` for ``flight_stack(..., policy_level="motors")``.
    """

    name = "attitude"

    def _setup(self, model, rate_hz):
        self.model = model
        self.three_d = _quad_kind(model)
        self.rate_hz = positive("rate_hz", rate_hz, unit="Hz")
        self.x_eq, self.u_eq = model.equilibrium()
        self.outputs = {"rotor_cmd": (model.input.names, ("N",) * model.nu)}

    def error(self, x, waypoint=None) -> np.ndarray:
        """Deviation from hover at the waypoint: planar ``x - ref``, 3D the 12-D error state."""
        x = np.asarray(x, float)
        ref = np.broadcast_to(self.x_eq, x.shape).copy()
        if waypoint is not None:
            k = 3 if self.three_d else 2
            ref[..., 0:k] = np.asarray(waypoint, float)[..., 0:k]
        return self.model.to_error_state(x, ref) if self.three_d else x - ref

    def reset(self, bus, rng):
        return {"rotor_cmd": np.broadcast_to(self.u_eq, bus["u"].shape).copy()}

    def update(self, t, bus):
        return {"rotor_cmd": self(t, bus["x_hat"], bus.get("waypoint"))}


class MPC(_InnerLoop):
    """Linear MPC about hover as the inner loop of the flight stack: ``rotor_cmd = u* + u_0(x_hat - x_ref)``.

    Rotor thrusts are held in ``[u_min, u_max]`` of the nominal ``model`` (N) over the whole horizon;
    ``tilt_max`` (rad, optional) bounds the predicted tilt (planar ``|theta|``, 3D ``|rx|, |ry|``) for
    ``k >= 1``. ``Q, R`` weigh the error state and the rotor thrusts (per second, SI units); ``rate_hz``
    is the controller rate and the prediction step is ``1/rate_hz``, so the horizon spans
    ``horizon / rate_hz`` s. Each update also writes ``mpc_fallbacks`` (the running count of steps that
    fell back to saturated LQR) to the bus and the log; :attr:`stats` has the details.
    """

    def __init__(self, model, Q, R, rate_hz: float = 500.0, horizon: int = 20, tilt_max: float | None = None,
                 **solver_options):
        import inspect

        from ..analysis import linearize

        valid = [p for p in inspect.signature(LinearMPC.__init__).parameters
                 if p not in ("self", "A", "B", "Q", "R", "dt", "horizon", "u_min", "u_max", "x_min", "x_max")]
        for key in solver_options:
            if key not in valid:
                raise HoverlabError(f"unknown MPC/OSQP option {key!r}; valid: {', '.join(valid)}", key)
        integer("horizon", horizon, low=1, high=MAX_HORIZON, what=" (prediction steps; the QP grows with the horizon)")
        self._setup(model, rate_hz)
        A, B = linearize(model, error_state=self.three_d)
        n = A.shape[0]
        x_min = x_max = None
        if tilt_max is not None:
            positive("tilt_max", tilt_max, unit="rad")
            x_max = np.full(n, np.inf)
            x_max[[6, 7] if self.three_d else [2]] = tilt_max
            x_min = -x_max
        self.core = LinearMPC(A, B, Q, R, dt=1.0 / self.rate_hz, horizon=horizon, u_min=model.u_min - self.u_eq,
                              u_max=model.u_max - self.u_eq, x_min=x_min, x_max=x_max, **solver_options)
        self.K = self.core.K
        self.outputs = {**self.outputs, "mpc_fallbacks": (("fallbacks",), ("1",))}

    @property
    def stats(self) -> MPCStats:
        return self.core.stats

    def __call__(self, t, x_hat, waypoint=None):
        e = self.error(x_hat, waypoint)
        flat = e.reshape(-1, e.shape[-1])
        du = np.array([self.core.control(row, key=i) for i, row in enumerate(flat)])
        return self.u_eq + du.reshape(e.shape[:-1] + (self.model.nu,))

    def reset(self, bus, rng):
        self.core.reset()
        out = super().reset(bus, rng)
        out["mpc_fallbacks"] = np.zeros(1)
        return out

    def update(self, t, bus):
        out = super().update(t, bus)
        out["mpc_fallbacks"] = np.array([float(self.core.stats.fallbacks)])
        return out
