"""MPC and gain scheduling: LQR equivalence, limits, recovery, infeasibility, the schedule's grid points."""

import gymnasium as gym
import numpy as np
import pytest
import scipy.optimize

from hoverlab import HoverlabError
from hoverlab.analysis import linearize
from hoverlab.control import MPC, GainScheduled, LinearMPC, LQRHover, error_state_rate, lqr, sampled_data_weights
from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor
from hoverlab.studies._common import bryson_weights, fly, recovered

PLANAR = PlanarQuadrotor(PlanarQuadrotorParams.crazyflie())
QUAD = Quadrotor()


@pytest.mark.parametrize("model", [PLANAR, QUAD], ids=["planar", "3d"])
@pytest.mark.parametrize("skip", [False, True], ids=["osqp", "rollout-check"])
def test_loose_constraints_equal_lqr(model, skip):
    Q, R = bryson_weights(model)
    mpc = MPC(model, Q, R, rate_hz=500.0, horizon=20, skip_unconstrained=skip, eps=1e-10, polish=True)
    x_eq, u_eq = model.equilibrium()
    rng = np.random.default_rng(1)
    n = 12 if model is QUAD else 6
    K = lqr(*linearize(model, error_state=model is QUAD), Q, R, dt=0.002).K
    for _ in range(3):
        e = 0.02 * rng.standard_normal(n)
        x = model.from_error_state(e) if model is QUAD else x_eq + e
        u = mpc(0.0, x)
        np.testing.assert_allclose(u, u_eq - K @ e, atol=1e-6, rtol=0)
    assert mpc.stats.fallbacks == 0
    assert (mpc.stats.solved if not skip else mpc.stats.unconstrained) == 3


def _condensed_reference(core, x0):
    """The same QP condensed onto the inputs and solved by SciPy's bounded least squares."""
    n, m, N = core.n, core.m, core.N
    Ad, Bd = core.Ad, core.Bd
    # x_k = Phi_k x0 + Gam_k U
    Phi = [np.linalg.matrix_power(Ad, k) for k in range(N + 1)]
    Gam = [np.zeros((n, N * m)) for _ in range(N + 1)]
    for k in range(1, N + 1):
        Gam[k] = Ad @ Gam[k - 1]
        Gam[k][:, (k - 1) * m:k * m] += Bd
    dt = core.dt
    A, B = core._cont
    _, _, Qd, Rd, Nd = sampled_data_weights(A, B, *core._weights, dt)
    W = np.block([[Qd, Nd], [Nd.T, Rd]])
    w, V = np.linalg.eigh(W)
    Wh = (V * np.sqrt(np.clip(w, 0, None))).T
    Ph = np.linalg.cholesky(core.P).T
    rows_A, rows_b = [], []
    for k in range(N):
        Sel = np.zeros((m, N * m))
        Sel[:, k * m:(k + 1) * m] = np.eye(m)
        rows_A.append(Wh @ np.vstack([Gam[k], Sel]))
        rows_b.append(-Wh @ np.concatenate([Phi[k] @ x0, np.zeros(m)]))
    rows_A.append(Ph @ Gam[N])
    rows_b.append(-Ph @ Phi[N] @ x0)
    sol = scipy.optimize.lsq_linear(np.vstack(rows_A), np.concatenate(rows_b),
                                    bounds=(np.tile(core.u_min, N), np.tile(core.u_max, N)), tol=1e-14)
    return sol.x[:m]


def test_constrained_solution_matches_scipy():
    A, B = linearize(PLANAR)
    Q, R = bryson_weights(PLANAR)
    _, u_eq = PLANAR.equilibrium()
    core = LinearMPC(A, B, Q, R, dt=0.01, horizon=15, u_min=PLANAR.u_min - u_eq, u_max=PLANAR.u_max - u_eq,
                     eps=1e-10, polish=True)
    core._cont, core._weights = (A, B), (Q, R)
    x0 = np.array([6.0, -1.0, 1.0, 0.0, 0.3, 0.0])
    u = core.control(x0)
    assert core.stats.solved == 1
    assert np.any(np.abs(core.saturated_lqr(x0) - (-core.K @ x0)) > 1e-3)  # the constraints are active
    np.testing.assert_allclose(u, _condensed_reference(core, x0), atol=1e-6)


def test_tight_limits_recover_where_saturated_lqr_crashes():
    Q, R = bryson_weights(PLANAR)
    rate = 100.0
    x0 = np.array([[6.0, 0.0, 0.0, 0.0, 0.0, 0.0]])  # 6 m to the side: LQR asks for a tilt that flips it
    K = lqr(*linearize(PLANAR), Q, R, dt=1 / rate).K
    log_lqr = fly(PLANAR, LQRHover(PLANAR, K, rate_hz=rate), x0, 3.0)
    mpc = MPC(PLANAR, Q, R, rate_hz=rate, horizon=20, tilt_max=0.6)
    log_mpc = fly(PLANAR, mpc, x0, 3.0)
    assert not recovered(PLANAR, log_lqr)[0]
    assert recovered(PLANAR, log_mpc)[0]
    _, cmd = log_mpc["rotor_cmd"]
    assert np.all(cmd >= -1e-6) and np.all(cmd <= PLANAR.params.rotor_thrust_max + 1e-6)
    _, cmd_lqr = log_lqr["rotor_cmd"]
    assert cmd_lqr.max() > 2 * PLANAR.params.rotor_thrust_max  # what the saturated LQR asked for
    _, fallbacks = log_mpc["mpc_fallbacks"]
    assert fallbacks[-1, 0] == mpc.stats.fallbacks


def test_infeasible_is_reported_and_falls_back():
    Q, R = bryson_weights(PLANAR)
    mpc = MPC(PLANAR, Q, R, rate_hz=100.0, horizon=10, tilt_max=0.05)
    x = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # already far past the tilt bound
    u = mpc(0.0, x)
    assert mpc.stats.infeasible == 1 and mpc.stats.fallbacks == 1
    np.testing.assert_allclose(u, mpc.u_eq + mpc.core.saturated_lqr(x))


def test_bad_input():
    A, B = linearize(PLANAR)
    Q, R = bryson_weights(PLANAR)
    with pytest.raises(HoverlabError, match="horizon"):
        LinearMPC(A, B, Q, R, dt=0.01, horizon=0)
    with pytest.raises(HoverlabError, match="u = 0"):
        LinearMPC(A, B, Q, R, dt=0.01, u_min=[0.1, 0.1], u_max=[1, 1])
    with pytest.raises(HoverlabError, match="dt"):
        LinearMPC(A, B, Q, R, dt=-1.0)
    core = LinearMPC(A, B, Q, R, dt=0.01)
    with pytest.raises(HoverlabError, match="finite"):
        core.control(np.full(6, np.nan))


def test_scheduled_gains_equal_point_lqr_at_grid_points_planar():
    Q, R = bryson_weights(PLANAR)
    tilts = np.linspace(-1.2, 1.2, 7)
    sched = GainScheduled.tilt(PLANAR, Q, R, tilts, rate_hz=200.0)
    x_eq, u_eq = PLANAR.equilibrium()
    for th in tilts[[0, 2, 3, 6]]:
        x = x_eq.copy()
        x[2] = th
        K = lqr(*linearize(PLANAR, x, u_eq), Q, R, dt=0.005).K
        np.testing.assert_allclose(sched.gain([th]), K, atol=1e-12 * np.abs(K).max())
    # between grid points: the linear interpolation of its neighbours
    mid = 0.5 * (tilts[3] + tilts[4])
    np.testing.assert_allclose(sched.gain([mid]), 0.5 * (sched.gains[3] + sched.gains[4]), atol=1e-12)


def test_scheduled_3d_at_hover_equals_lqr_and_rates_are_right():
    Q, R = bryson_weights(QUAD)
    sched = GainScheduled.tilt(QUAD, Q, R, [-0.6, 0.0, 0.6], rate_hz=500.0)
    K = lqr(*linearize(QUAD, error_state=True), Q, R, dt=0.002).K
    np.testing.assert_allclose(sched.gain([0.0, 0.0]), K, atol=1e-6 * np.abs(K).max())
    # the error-state kinematics against differencing a real trajectory, at a large attitude
    e = np.array([0.1, 0.2, 0.3, 0.4, -0.2, 0.1, 0.6, -0.8, 0.3, 1.0, -2.0, 0.5])
    x, u = QUAD.from_error_state(e), np.full(4, 0.08)
    h = 1e-6
    xd = QUAD.f(x, u)
    num = (QUAD.to_error_state(QUAD.project(x + h * xd)) - QUAD.to_error_state(QUAD.project(x - h * xd))) / (2 * h)
    np.testing.assert_allclose(error_state_rate(QUAD, e, u), num, atol=1e-7)
    with pytest.raises(HoverlabError, match="grid"):
        GainScheduled(QUAD, (np.array([0.0, 1.0]),), np.zeros((2, 4, 12)))


@pytest.mark.parametrize("env_id", ["hoverlab/PlanarHover-v0", "hoverlab/QuadHover-v0"])
def test_policies_equal_lqr_policy_near_hover(env_id):
    import hoverlab.rl as rl

    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    small = 0.01 * obs
    lq, mp, sc = rl.lqr_policy(env), rl.mpc_policy(env), rl.scheduled_policy(env, tilts=[-0.5, 0.0, 0.5])
    np.testing.assert_allclose(mp(small), lq(small), atol=1e-9)
    np.testing.assert_allclose(sc(np.zeros_like(obs)), lq(np.zeros_like(obs)), atol=1e-12)
    np.testing.assert_allclose(sc(small), lq(small), atol=1e-4)
    batch = np.stack([small, -small])
    assert mp(batch).shape == (2, env.action_space.shape[0])
    with pytest.raises(HoverlabError, match="rotor thrusts"):
        rl.mpc_policy(gym.make(env_id.replace("-v0", "Attitude-v0")))
