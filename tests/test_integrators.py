import warnings

import numpy as np
import pytest
import scipy.linalg

from hoverlab import DivergenceError, HoverlabError
from hoverlab.control import StateFeedback
from hoverlab.models import DoubleIntegrator, LinearModel, PlanarQuadrotor
from hoverlab.sim import (ORDER, Method, StepStabilityWarning, c2d, check_step_stability, simulate,
                          simulate_adaptive, step, step_matrix, time_grid)

# a lightly damped oscillator in [position, velocity] form
A = np.array([[0.0, 1.0], [-4.0, -0.4]])
X0 = np.array([1.0, 0.0])
MASK = np.array([False, True])


@pytest.mark.parametrize("method", list(Method))
def test_measured_order_matches_declared(method):
    T = 2.0
    exact = scipy.linalg.expm(A * T) @ X0
    dts = 2.0 ** -np.arange(4, 11)
    errors = []
    for dt in dts:
        x = X0.copy()
        for _ in range(round(T / dt)):
            x = step(method, lambda z: z @ A.T, x, dt, MASK)
        errors.append(np.linalg.norm(x - exact))
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert slope == pytest.approx(ORDER[method], abs=0.15)


@pytest.mark.parametrize("method", list(Method))
def test_step_matrix_is_the_step(method):
    dt = 0.05
    x = np.array([0.3, -0.7])
    np.testing.assert_allclose(step_matrix(method, A, dt, MASK) @ x, step(method, lambda z: A @ z, x, dt, MASK),
                               rtol=1e-14)


def test_c2d_is_exact():
    B = np.array([[0.0], [1.0]])
    Ad, Bd = c2d(A, B, 0.1)
    np.testing.assert_allclose(Ad, scipy.linalg.expm(A * 0.1), rtol=1e-13)
    # Bd = integral_0^dt expm(A s) ds B, here through A^-1 (A is invertible)
    np.testing.assert_allclose(Bd, np.linalg.solve(A, Ad - np.eye(2)) @ B, rtol=1e-10)


def test_simulate_rk4_matches_expm_and_solve_ivp():
    model = LinearModel(A, np.zeros((2, 1)))
    traj = simulate(model, X0, np.zeros(1), T=2.0, dt=1e-3)
    np.testing.assert_allclose(traj.final, scipy.linalg.expm(2 * A) @ X0, atol=1e-10)
    ref = simulate_adaptive(model, X0, np.zeros(1), T=2.0, method="Radau")
    np.testing.assert_allclose(ref.final, traj.final, atol=1e-7)


def test_time_grid_has_no_drift():
    t = time_grid(6.0, 0.01)
    assert len(t) == 601 and t[-1] == pytest.approx(6.0, abs=1e-12)
    assert t[337] == 0.01 * 337


def test_euler_instability_is_reported_with_numbers():
    Acl = np.array([[-1000.0]])
    with pytest.warns(StepStabilityWarning, match=r"largest stable dt is 0.002"):
        result = check_step_stability(Acl, 0.01, "euler")
    assert not result.stable and result.max_stable_dt == pytest.approx(2e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_step_stability(Acl, 0.001, "euler").stable
    # RK4's real-axis limit is |z| = 2.785
    assert check_step_stability(Acl, 0.01, "rk4", warn=False).max_stable_dt == pytest.approx(2.785e-3, rel=1e-3)


def test_semi_implicit_stability_uses_the_step_map():
    Acl = np.array([[0.0, 1.0], [-100.0, -1.0]])
    res = check_step_stability(Acl, 0.5, "semi_implicit", velocity_mask=MASK, warn=False)
    assert not res.stable and 0 < res.max_stable_dt < 0.5
    assert np.max(np.abs(np.linalg.eigvals(step_matrix("semi_implicit", Acl, res.max_stable_dt * 0.99, MASK)))) <= 1


def test_simulate_warns_before_an_unstable_euler_feedback_loop():
    model = DoubleIntegrator()
    fb = StateFeedback([[2500.0, 100.0]])  # poles at -50, -50
    with pytest.warns(StepStabilityWarning):
        with pytest.raises(DivergenceError):
            simulate(model, [1.0, 0.0], fb, T=5.0, dt=0.05, method="euler")


def test_divergence_stops_with_time_and_state():
    model = DoubleIntegrator()
    with pytest.raises(DivergenceError) as info:
        simulate(model, [0.0, 0.0], lambda t, x: np.array([1e9]), T=1.0, dt=0.01)
    assert 0 < info.value.t <= 1.0 and info.value.x.shape == (2,)


def test_nan_state_and_bad_dt_refused():
    model = PlanarQuadrotor()
    with pytest.raises(HoverlabError, match="finite"):
        simulate(model, [np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(HoverlabError, match="dt"):
        simulate(model, np.zeros(6), dt=0.0)
    with pytest.raises(HoverlabError, match="method"):
        simulate(model, np.zeros(6), method="leapfrog")
    with pytest.raises(HoverlabError, match="control_dt"):
        simulate(model, np.zeros(6), dt=0.001, control_dt=0.0015)


def test_control_dt_holds_the_input():
    model = DoubleIntegrator()
    calls = []
    simulate(model, [0, 0], lambda t, x: calls.append(t) or np.array([1.0]), T=0.1, dt=0.001, control_dt=0.01)
    np.testing.assert_allclose(calls, 0.01 * np.arange(10), atol=1e-12)


def test_batched_simulation_equals_single():
    model = PlanarQuadrotor()
    x_eq, u_eq = model.equilibrium()
    x0 = np.zeros((3, 6))
    x0[:, 2] = [0.0, 0.05, -0.1]
    batch = simulate(model, x0, u_eq * np.array([[1.0, 1.0]]), T=0.2, dt=1e-3)
    for i in range(3):
        single = simulate(model, x0[i], u_eq, T=0.2, dt=1e-3)
        np.testing.assert_allclose(batch.x[:, i], single.x, rtol=1e-13, atol=1e-15)
