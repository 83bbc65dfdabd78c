import numpy as np
import pytest

from hoverlab import HoverlabError
from hoverlab.analysis import (StabilityClass, classify, controllability, jacobian, linearize, modes,
                               observability, step_metrics, step_response, trim, validity_map)
from hoverlab.control import lqr
from hoverlab.models import Pendulum, PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor


def test_planar_jacobians_match_lecture_2():
    p = PlanarQuadrotorParams.seed()
    A, B = linearize(PlanarQuadrotor(p))
    A_ref = np.zeros((6, 6))
    A_ref[0, 3] = A_ref[1, 4] = A_ref[2, 5] = 1.0
    A_ref[3, 2] = -p.gravity
    B_ref = np.zeros((6, 2))
    B_ref[4] = 1 / p.mass
    B_ref[5] = [-p.arm / p.inertia, p.arm / p.inertia]
    np.testing.assert_allclose(A, A_ref, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(B, B_ref, rtol=1e-15, atol=1e-15)


def test_jacobian_away_from_hover_is_exact():
    model = PlanarQuadrotor()
    x = np.array([0.1, 0.2, 0.4, 0.3, -0.1, 0.5])
    u = np.array([0.1, 0.2])
    A, B = linearize(model, x, u)
    F, m = u.sum(), model.params.mass
    assert A[3, 2] == pytest.approx(-F / m * np.cos(0.4), rel=1e-15)
    assert A[4, 2] == pytest.approx(-F / m * np.sin(0.4), rel=1e-15)
    assert B[3, 0] == pytest.approx(-np.sin(0.4) / m, rel=1e-15)


def test_jacobian_falls_back_to_differences_for_real_only_functions():
    J = jacobian(lambda z: np.abs(z) ** 2, np.array([1.0, -2.0]))
    np.testing.assert_allclose(J, np.diag([2.0, -4.0]), rtol=1e-8)


def test_quadrotor_error_state_linearization():
    quad = Quadrotor()
    A, B = linearize(quad, error_state=True)
    g = quad.params.gravity
    assert A.shape == (12, 12) and B.shape == (12, 4)
    # small pitch (about +y) tilts thrust towards +x, roll towards -y
    assert A[3, 7] == pytest.approx(g) and A[4, 6] == pytest.approx(-g)
    np.testing.assert_allclose(A[6:9, 9:12], np.eye(3))
    assert controllability(A, B).controllable
    A13, B13 = linearize(quad)
    ctrb13 = controllability(A13, B13)
    assert not ctrb13.controllable and len(ctrb13.uncontrollable_eigenvalues) == 1


def test_trim_finds_hover_and_refuses_impossible_states():
    model = PlanarQuadrotor()
    _, u = trim(model)
    np.testing.assert_allclose(u, [model.params.hover_rotor_thrust] * 2, rtol=1e-10)
    with pytest.raises(HoverlabError, match="equilibrium"):
        trim(model, [0, 0, 0.3, 0, 0, 0])  # tilted: thrust has a sideways part
    heavy = PlanarQuadrotor(PlanarQuadrotorParams(mass=0.1))
    with pytest.raises(HoverlabError, match="equilibrium"):
        trim(heavy)  # hover would need more than f_max per rotor


def test_trim_pendulum_at_an_angle():
    model = Pendulum(mass=0.5, length=0.4)
    _, u = trim(model, [0.5, 0.0], u_guess=[0.0])
    assert u[0] == pytest.approx(0.5 * 9.81 * 0.4 * np.sin(0.5), rel=1e-10)


@pytest.mark.parametrize("A,expected", [
    ([[0, 1], [-9, -6]], StabilityClass.ASYMPTOTICALLY_STABLE),
    ([[0, 1], [-9, 0]], StabilityClass.MARGINALLY_STABLE),
    ([[0, 1], [0, 0]], StabilityClass.UNSTABLE),  # double integrator: Jordan block at 0
    ([[0, 0], [0, 0]], StabilityClass.MARGINALLY_STABLE),
    ([[1, 0], [0, -1]], StabilityClass.UNSTABLE),
])
def test_classify(A, expected):
    assert classify(np.array(A, float)) is expected


def test_classify_discrete():
    assert classify(np.diag([0.5, -0.9]), discrete=True) is StabilityClass.ASYMPTOTICALLY_STABLE
    assert classify(np.diag([1.0, 0.2]), discrete=True) is StabilityClass.MARGINALLY_STABLE


def test_modes_of_pd_loop():
    kp, kd = 9.0, 1.5
    (m1, m2) = modes(np.array([[0, 1], [-kp, -kd]]))
    assert m1.natural_frequency == pytest.approx(3.0)
    assert m1.damping_ratio == pytest.approx(kd / (2 * np.sqrt(kp)))
    assert m1.time_constant == pytest.approx(1 / 0.75)


def test_controllability_is_robust_to_scaling():
    A, B = linearize(PlanarQuadrotor())
    assert controllability(A, B).controllable and controllability(A, B).rank == 6
    # scaling inputs by 1e6 must not change the answer
    assert controllability(A, B * 1e6).controllable
    # remove the moment channel: theta and omega cannot be moved independently any more
    B_thrust_only = B @ np.array([[1.0], [1.0]])
    assert not controllability(A, B_thrust_only).controllable
    C = np.zeros((1, 6))
    C[0, 0] = 1
    assert observability(A, C).controllable is False


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_overshoot_matches_closed_form(zeta):
    wn = 3.0
    A = np.array([[0, 1], [-wn**2, -2 * zeta * wn]])
    B = np.array([[0], [wn**2]])
    m = step_response(A, B).metrics
    assert m.overshoot == pytest.approx(100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)), rel=2e-3)
    assert m.peak_time == pytest.approx(np.pi / (wn * np.sqrt(1 - zeta**2)), rel=2e-3)
    assert m.steady_state_error == pytest.approx(0.0, abs=1e-9)


def test_first_order_metrics():
    tau = 0.5
    m = step_response(np.array([[-1 / tau]]), np.array([[1 / tau]])).metrics
    assert m.overshoot == 0.0
    assert m.rise_time == pytest.approx(tau * np.log(9), rel=1e-3)
    assert m.settling_time == pytest.approx(tau * np.log(50), rel=1e-3)


def test_slow_pole_nearly_cancelled_by_a_zero():
    # G(s) = (s + 0.1) / ((s + 0.095)(s + 10)) * 0.95*10/... : a slow creep of 5 % of the final value
    a, z, fast = 0.095, 0.1, 10.0
    A = np.array([[-a, 0], [0, -fast]])
    # partial fractions of k (s+z)/((s+a)(s+fast)) with DC gain 1
    k = a * fast / z
    r1, r2 = k * (z - a) / (fast - a), k * (fast - z) / (fast - a)
    B = np.array([[1.0], [1.0]])
    C = np.array([[r1, r2]])
    resp = step_response(A, B, C)
    m = resp.metrics
    assert m.final == pytest.approx(1.0)
    # the creep takes ln(slow residue / band) / a seconds; a fixed 5-time-constant grid of the
    # fast pole would report ~0.4 s
    slow_part = r1 / a  # the slow mode's share of the final value
    expected = np.log(slow_part / 0.02) / a
    assert m.settling_time == pytest.approx(expected, rel=0.02)
    assert resp.t[-1] >= 2 * m.settling_time


def test_step_metrics_interpolate():
    t = np.linspace(0, 1, 11)
    y = t.copy()
    m = step_metrics(t, y, final=1.0)
    assert m.rise_time == pytest.approx(0.8)
    with pytest.raises(HoverlabError, match="same length"):
        step_metrics(t, y[:-1])


def test_validity_map_grows_with_tilt():
    model = PlanarQuadrotor()
    A, B = linearize(model)
    K = lqr(A, B, np.diag([1, 1, 1, 0.1, 0.1, 0.1]), np.diag([100.0, 100.0])).K
    vm = validity_map(model, K, tilts=[0.05, 0.3, 0.8], offsets=[0.0], T=1.0, dt=2e-3)
    err = vm.error[:, 0]
    assert err[0] < 0.05 and err[0] < err[1] < err[2]
