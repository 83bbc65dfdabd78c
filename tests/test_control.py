import warnings

import control as ct
import numpy as np
import pytest
import scipy.linalg

from hoverlab import HoverlabError
from hoverlab.analysis import linearize
from hoverlab.control import (PID, sampled_data_weights, ActuatorLimitWarning, StateFeedback, actuator_demand, bryson, lqr,
                              quadratic_cost)
from hoverlab.models import DoubleIntegrator, LinearModel, PlanarQuadrotor, Quadrotor, QuadrotorParams
from hoverlab.sim import simulate, simulate_adaptive


@pytest.mark.parametrize("a,b,q,r", [(0.0, 1.0, 4.0, 1.0), (2.0, 0.5, 1.0, 3.0), (-1.0, 2.0, 0.5, 0.1)])
def test_scalar_lqr_closed_form(a, b, q, r):
    res = lqr([[a]], [[b]], [[q]], [[r]])
    P = r * (a + np.sqrt(a * a + b * b * q / r)) / b**2
    assert res.P[0, 0] == pytest.approx(P, rel=1e-12)
    assert res.K[0, 0] == pytest.approx(b * P / r, rel=1e-12)
    if a == 0 and b == 1:
        assert res.P[0, 0] == pytest.approx(np.sqrt(q * r))


def test_planar_lqr_matches_scipy_and_python_control():
    A, B = linearize(PlanarQuadrotor())
    Q, R = np.diag([10, 10, 1, 1, 1, 0.1]), np.diag([1.0, 2.0])
    res = lqr(A, B, Q, R)
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    np.testing.assert_allclose(res.P, P, rtol=1e-9)
    K_ct, _, _ = ct.lqr(A, B, Q, R)
    np.testing.assert_allclose(res.K, K_ct, rtol=1e-8, atol=1e-10)
    assert np.all(res.closed_loop_eigenvalues.real < 0)


def test_discrete_lqr_tends_to_continuous():
    A, B = linearize(PlanarQuadrotor())
    Q, R = np.diag([10, 10, 1, 1, 1, 0.1]), np.diag([1.0, 2.0])
    Kc = lqr(A, B, Q, R).K
    # first order once dt is well below the fastest closed-loop time constant (1/136 s here)
    gaps = [np.linalg.norm(lqr(A, B, Q, R, dt=dt).K - Kc) for dt in (1e-3, 1e-4, 1e-5)]
    assert gaps[0] > 5 * gaps[1] > 25 * gaps[2] and gaps[2] < 1e-2 * np.linalg.norm(Kc)
    res = lqr(A, B, Q, R, dt=0.01)
    assert np.all(np.abs(res.closed_loop_eigenvalues) < 1)
    # python-control's dlqr with the same sampled-data weights
    Ad, Bd, Qd, Rd, Nd = sampled_data_weights(A, B, Q, R, 0.01)
    K_ct, _, _ = ct.dlqr(Ad, Bd, Qd, Rd, Nd)
    np.testing.assert_allclose(res.K, K_ct, rtol=1e-7, atol=1e-9)
    # to first order in dt the exact weights are Q dt and R dt
    np.testing.assert_allclose(np.diag(Qd), np.diag(Q) * 0.01, rtol=0.05)
    # ... plus the state cost that a held input builds up within the step, B'QB dt^3/3
    np.testing.assert_allclose(Rd, R * 0.01 + B.T @ Q @ B * 0.01**3 / 3, rtol=0.05)


def test_discrete_lqr_solves_poles_near_the_unit_circle():
    """The 3D Crazyflie at 50 Hz with R x 1e8 (the largest R hoverlab export's motor fit tries): SciPy's balanced
    DARE solver fails to reorder; lqr still returns the DARE solution (residual and the stabilizing property)."""
    quad = Quadrotor(QuadrotorParams.crazyflie())
    A, B = linearize(quad, error_state=True)
    _, u_eq = quad.equilibrium()
    Q, R = bryson([0.3, 0.3, 0.3, 1, 1, 1, 0.3, 0.3, 0.5, 3, 3, 3], np.minimum(quad.u_max - u_eq, u_eq))
    R = R * 1e8
    res = lqr(A, B, Q, R, dt=0.02)
    Ad, Bd, Qd, Rd, Nd = sampled_data_weights(A, B, Q, R, 0.02)
    P = res.P
    K = np.linalg.solve(Rd + Bd.T @ P @ Bd, Bd.T @ P @ Ad + Nd.T)
    residual = Ad.T @ P @ Ad - P - (Ad.T @ P @ Bd + Nd) @ K + Qd
    assert np.max(np.abs(residual)) < 1e-8 * np.max(np.abs(P))
    np.testing.assert_allclose(res.K, K, rtol=1e-12, atol=1e-15)
    assert np.max(np.abs(res.closed_loop_eigenvalues)) < 1


def test_cost_to_go_equals_simulated_cost():
    A, B = linearize(PlanarQuadrotor())
    Q, R = np.diag([10, 10, 1, 1, 1, 0.1]), np.diag([1.0, 2.0])
    x0 = np.array([1.0, -0.5, 0.0, 0.0, 0.0, 0.0])
    plant = LinearModel(A, B)
    # continuous: the adaptive solver evaluates u = -Kx continuously
    res = lqr(A, B, Q, R)
    traj = simulate_adaptive(plant, x0, StateFeedback(res.K), T=30.0, t_eval=np.linspace(0, 30, 30001))
    assert quadratic_cost(traj, Q, R) == pytest.approx(res.cost_to_go(x0), rel=2e-3)
    # discrete: the held input of a 10 ms controller is what the DARE optimizes
    res_d = lqr(A, B, Q, R, dt=0.01)
    traj_d = simulate(plant, x0, StateFeedback(res_d.K), T=30.0, dt=0.001, control_dt=0.01)
    assert quadratic_cost(traj_d, Q, R) == pytest.approx(res_d.cost_to_go(x0), rel=1e-4)


def test_bryson():
    Q, R = bryson([0.1, np.inf], [2.0])
    np.testing.assert_allclose(np.diag(Q), [100.0, 0.0])
    np.testing.assert_allclose(R, [[0.25]])
    with pytest.raises(HoverlabError, match="u_max"):
        bryson([1.0], [0.0])


def test_lqr_bad_input():
    A, B = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    with pytest.raises(HoverlabError, match=r"Q must be 2x2 \(state dimension\), got 3x3"):
        lqr(A, B, np.eye(3), np.eye(1))
    with pytest.raises(HoverlabError, match="symmetric"):
        lqr(A, B, [[1.0, 1.0], [0.0, 1.0]], np.eye(1))
    with pytest.raises(HoverlabError, match="semidefinite"):
        lqr(A, B, np.diag([1.0, -1.0]), np.eye(1))
    with pytest.raises(HoverlabError, match="positive definite"):
        lqr(A, B, np.eye(2), [[0.0]])
    with pytest.raises(HoverlabError, match="B must have 2 rows"):
        lqr(A, np.ones((3, 1)), np.eye(2), np.eye(1))
    with pytest.raises(HoverlabError, match="not stabilizable"):
        lqr(np.diag([1.0, -1.0]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1))
    with pytest.raises(HoverlabError, match="detectable"):
        lqr(A, B, np.diag([0.0, 1.0]), np.eye(1))
    with pytest.raises(HoverlabError, match="dt"):
        lqr(A, B, np.eye(2), np.eye(1), dt=-0.1)
    with pytest.raises(HoverlabError, match="vector"):
        lqr(A, B, [1.0, 1.0], np.eye(1))


def test_pid_p_only_matches_seed_offset():
    # P on the double integrator with a constant push settles nowhere: it oscillates about r + w/kp
    model = DoubleIntegrator()
    pid = PID(kp=4.0, kd=1.0, dt=0.01)
    traj = simulate(model, [0, 0], pid.as_controller(1.0, measured=0, rate=1), T=20.0, dt=0.01,
                    method="semi_implicit", f_ext=np.array([0.3]))
    assert traj.final[0] == pytest.approx(1.0 + 0.3 / 4.0, abs=1e-3)


def test_pid_integral_removes_offset():
    model = DoubleIntegrator()
    pid = PID(kp=4.0, ki=2.0, kd=3.0, dt=0.01)
    traj = simulate(model, [0, 0], pid.as_controller(1.0, measured=0, rate=1), T=30.0, dt=0.01,
                    f_ext=np.array([0.3]))
    assert traj.final[0] == pytest.approx(1.0, abs=1e-3)


def _windup_run(anti_windup):
    model = DoubleIntegrator(u_limit=0.5)
    pid = PID(kp=2.0, ki=0.5, kd=2.5, dt=0.01, u_min=-0.5, u_max=0.5, anti_windup=anti_windup)
    traj = simulate(model, [0, 0], pid.as_controller(2.0, measured=0, rate=1), T=40.0, dt=0.01)
    return traj.state("p")


def test_anti_windup_reduces_overshoot():
    none, clamp, back = (_windup_run(a) for a in ("none", "clamp", "back_calculation"))
    assert none.max() > clamp.max() + 0.2 and none.max() > back.max() + 0.2
    for p in (none, clamp, back):
        assert p[-1] == pytest.approx(2.0, abs=0.05)


def test_pid_filter_and_reset():
    pid = PID(kp=1.0, kd=1.0, dt=0.1, derivative_on="error", derivative_tau=0.1)
    pid.update(0.0, 0.0)
    u = pid.update(1.0, 0.0)  # setpoint step: derivative kick, halved by the filter
    assert u == pytest.approx(1.0 + 0.5 * 1.0 / 0.1)
    pid.reset()
    assert pid.update(1.0, 0.0) == pytest.approx(1.0)
    with pytest.raises(HoverlabError, match="anti_windup"):
        PID(1.0, anti_windup="magic")
    with pytest.raises(HoverlabError, match="dt"):
        PID(1.0, dt=0)
    with pytest.raises(HoverlabError, match="setpoint must contain only finite"):
        PID(1.0).update(np.nan, 0.0)


def test_actuator_demand_flags_the_seed_gain():
    model = PlanarQuadrotor()
    A, B = linearize(model)
    K = lqr(A, B, np.diag([10, 10, 1, 1, 1, 0.1]), np.diag([1.0, 1.0])).K
    x_eq, u_eq = model.equilibrium()
    with pytest.warns(ActuatorLimitWarning, match="F[12]"):
        rep = actuator_demand(K, [1, 1, 0.5, 1, 1, 5], u_eq, model.u_min, model.u_max, model.input.names)
    assert not rep.feasible
    np.testing.assert_allclose(rep.demand, np.abs(K) @ [1, 1, 0.5, 1, 1, 5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        small = actuator_demand(K, [0.01] * 6, u_eq, model.u_min, model.u_max)
    assert small.feasible
