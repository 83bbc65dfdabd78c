import numpy as np
import pytest

from hoverlab import HoverlabError
from hoverlab.models import (DoubleIntegrator, Pendulum, PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor,
                             QuadrotorParams, make_model, quat_from_euler, quat_to_euler, quat_to_rotvec,
                             rotvec_to_quat)


def seed_planar_f(x, u, m=0.03, I=1.4e-5, g=9.81, d=0.046):
    """The dynamics exactly as the course's Lecture 2 demo writes them."""
    y, z, th, vy, vz, om = x
    F, M = u[0] + u[1], (u[1] - u[0]) * d
    return np.array([vy, vz, om, -F / m * np.sin(th), F / m * np.cos(th) - g, M / I])


def test_planar_matches_the_course_equations():
    rng = np.random.default_rng(0)
    model = PlanarQuadrotor()
    for _ in range(20):
        x, u = rng.normal(size=6), rng.uniform(0, 0.3, size=2)
        np.testing.assert_allclose(model.f(x, u), seed_planar_f(x, u), rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("model", [DoubleIntegrator(), Pendulum(damping=0.1), PlanarQuadrotor(), Quadrotor()])
def test_batched_equals_single(model):
    rng = np.random.default_rng(1)
    x = rng.normal(size=(4, 3, model.nx)) * 0.3
    if isinstance(model, Quadrotor):
        x[..., 6:10] /= np.linalg.norm(x[..., 6:10], axis=-1, keepdims=True)
    u = rng.uniform(0, 0.1, size=(4, 3, model.nu))
    batched = model.f(x, u)
    assert batched.shape == x.shape
    for i in range(4):
        for j in range(3):
            np.testing.assert_array_equal(batched[i, j], model.f(x[i, j], u[i, j]))


def test_per_vehicle_parameters_broadcast():
    masses = np.array([0.03, 0.04, 0.05])
    model = PlanarQuadrotor(PlanarQuadrotorParams(mass=masses))
    x = np.zeros((3, 6))
    u = np.full((3, 2), 0.1)
    az = model.f(x, u)[:, 4]
    np.testing.assert_allclose(az, 0.2 / masses - 9.81)
    np.testing.assert_allclose(model.equilibrium()[1], np.stack([masses * 9.81 / 2] * 2, -1))


def test_hover_is_an_equilibrium():
    for model in (PlanarQuadrotor(), Quadrotor()):
        x, u = model.equilibrium()
        np.testing.assert_allclose(model.f(x, u), 0.0, atol=1e-12)


def test_derived_quantities_are_products():
    p = PlanarQuadrotorParams(mass=0.03, arm=0.046, rotor_thrust_max=0.3)
    assert p.hover_thrust == pytest.approx(0.03 * 9.81)
    assert p.max_moment == pytest.approx(0.046 * 0.3)
    assert p.thrust_to_weight == pytest.approx(0.6 / (0.03 * 9.81))
    q = QuadrotorParams.crazyflie()
    assert q.hover_rotor_thrust == pytest.approx(0.027 * 9.81 / 4)
    assert 1.5 < q.thrust_to_weight < 3.0


def test_mixer_round_trip():
    model = PlanarQuadrotor()
    u = np.array([0.12, 0.17])
    F, M = model.unmix(u)
    np.testing.assert_allclose(model.mix(F, M), u)
    np.testing.assert_allclose(model.mixer_matrix @ u, [F, M])
    quad = Quadrotor()
    f = np.array([0.05, 0.06, 0.07, 0.08])
    np.testing.assert_allclose(quad.mixer_matrix @ f, quad.wrench(f), atol=1e-15)


def test_quadrotor_physics_signs():
    quad = Quadrotor()
    x, u = quad.equilibrium()
    # more thrust on the left rotors (3, 4) rolls right-side down: positive roll about +x (FLU)
    du = np.array([0, 0, 1e-3, 1e-3])
    assert quad.f(x, u + du)[10] > 0
    # tilting the thrust by +pitch (nose down in FLU) accelerates along +x
    x_t = x.copy()
    x_t[6:10] = quat_from_euler(0.0, 0.1, 0.0)
    assert quad.f(x_t, u)[3] > 0


def test_rotations_round_trip():
    rng = np.random.default_rng(2)
    r = rng.normal(size=(10, 3)) * 0.8
    np.testing.assert_allclose(quat_to_rotvec(rotvec_to_quat(r)), r, atol=1e-12)
    roll, pitch, yaw = 0.3, -0.2, 1.1
    np.testing.assert_allclose(quat_to_euler(quat_from_euler(roll, pitch, yaw)), [roll, pitch, yaw], atol=1e-12)


def test_names_and_units_are_available():
    model = make_model("planar_quadrotor")
    assert model.state.names == ("y", "z", "theta", "vy", "vz", "omega")
    assert model.state.units[2] == "rad" and model.input.units == ("N", "N")
    assert Quadrotor().state.index("qw") == 6


@pytest.mark.parametrize("field,value", [("mass", -1.0), ("mass", 0.0), ("inertia", 0.0), ("arm", np.nan)])
def test_bad_parameters_are_refused(field, value):
    with pytest.raises(HoverlabError, match=field):
        PlanarQuadrotorParams(**{field: value})


def test_bad_quadrotor_inertia():
    with pytest.raises(HoverlabError, match="ixx"):
        QuadrotorParams(ixx=-1e-5)


def test_unknown_model_lists_valid_names():
    with pytest.raises(HoverlabError, match="planar_quadrotor"):
        make_model("hexacopter")
    with pytest.raises(ValueError, match="preset"):
        make_model("pendulum", preset="crazyflie")


def test_state_shape_checked():
    with pytest.raises(HoverlabError, match="6 entries"):
        PlanarQuadrotor().check_state(np.zeros(5))
