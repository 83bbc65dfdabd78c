"""The engine's kernels against the reference ``f`` and the reference flight stack, compiled and not."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from hoverlab.engine import ActionLevel, VehicleBatch, _integrate, _kernels
from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor, QuadrotorParams
from hoverlab.sim import step

METHODS = ["euler", "semi_implicit", "rk4"]


def _planar_params(rng, n):
    p = PlanarQuadrotorParams.crazyflie()
    return p.replace(mass=p.mass * rng.uniform(0.8, 1.2, n), inertia=p.inertia * rng.uniform(0.8, 1.2, n),
                     arm=p.arm * rng.uniform(0.9, 1.1, n))


def _quad_params(rng, n):
    p = QuadrotorParams.crazyflie()
    s = rng.uniform(0.8, 1.2, n)
    return p.replace(mass=p.mass * rng.uniform(0.8, 1.2, n), ixx=p.ixx * s, iyy=p.iyy * s, izz=p.izz * 1.1 * s,
                     arm=p.arm * rng.uniform(0.9, 1.1, n))


@pytest.mark.parametrize("method", METHODS)
def test_planar_step_equals_the_reference_f(method):
    rng = np.random.default_rng(0)
    n = 64
    p = _planar_params(rng, n)
    model = PlanarQuadrotor(p)
    x = rng.normal(size=(n, 6)) * [0.5, 0.5, 0.8, 1, 1, 3]
    u = rng.uniform(0, 0.3, size=(n, 2))
    w = rng.normal(size=(n, 2)) * 0.02
    ref = step(method, lambda z: model.f(z, u, w), x, 2e-3, model.velocity_mask)
    code = _integrate.METHOD_CODE[method]
    out = np.array([_integrate.planar_step(code, *x[i], *u[i], *w[i], p.mass[i], p.inertia[i], p.arm[i], p.gravity,
                                           2e-3) for i in range(n)])
    np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_quadrotor_step_equals_the_reference_f(method):
    rng = np.random.default_rng(1)
    n = 32
    p = _quad_params(rng, n)
    model = Quadrotor(p)
    e = rng.normal(size=(n, 12)) * 0.3
    x = model.from_error_state(e)
    u = rng.uniform(0, 0.15, size=(n, 4))
    w = rng.normal(size=(n, 3)) * 0.02
    ref = model.project(step(method, lambda z: model.f(z, u, w), x, 2e-3, model.velocity_mask))
    code = _integrate.METHOD_CODE[method]
    out = np.array([_integrate.quadrotor_step(code, tuple(x[i]), *u[i], *w[i], p.mass[i], p.ixx[i], p.iyy[i], p.izz[i],
                                              p.arm[i], p.torque_per_thrust, p.gravity, 2e-3) for i in range(n)])
    np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12)


def test_feedback_rollout_equals_simulate():
    from hoverlab.control import StateFeedback
    from hoverlab.sim import simulate

    rng = np.random.default_rng(2)
    p = PlanarQuadrotorParams.crazyflie()
    model = PlanarQuadrotor(p)
    K = np.array([[-0.3, 0.5, 0.4, -0.1, 0.2, 0.01], [0.3, 0.5, -0.4, 0.1, 0.2, -0.01]])
    x0 = rng.normal(size=(8, 6)) * 0.05
    x_eq, u_eq = model.equilibrium()
    ref = simulate(model, x0, StateFeedback(K, x_eq, u_eq), T=0.2, dt=1e-3, check_stability=False).x[-1]
    X = x0.T.copy()
    P = np.array([[p.mass, p.inertia, p.arm, p.gravity, p.hover_rotor_thrust, p.rotor_thrust_max]] * 8).T.copy()
    _kernels.planar_feedback_rollout(X, P, K, 200, 2, 1e-3)
    np.testing.assert_allclose(X.T, ref, rtol=1e-12, atol=1e-13)


def _reference_loop(vehicle, level, params, gain, act, x0, commands, physics_hz=500.0, control_hz=50.0):
    """The same inner loops flown by the reference flight stack (FlightLoop + the control blocks), with the
    batch's actuation ``act`` mapping the actions."""
    from hoverlab._block import Block
    from hoverlab.control import Actuator, AttitudeController, Mixer, PositionController
    from hoverlab.sensing import PerfectEstimator
    from hoverlab.stack import FlightLoop

    nominal = (PlanarQuadrotor if vehicle == "planar" else Quadrotor)(params)
    true = (PlanarQuadrotor if vehicle == "planar" else Quadrotor)(params)

    class Command(Block):
        def __init__(self, name, signal):
            self.name, self.signal, self.rate_hz, self.value, self.outputs = name, signal, control_hz, None, {}

        def update(self, t, bus):
            return {self.signal: self.value}

    blocks = [PerfectEstimator(nominal, rate_hz=physics_hz)]
    if level is ActionLevel.WAYPOINT:
        cmd = Command("planner", "waypoint")
        blocks += [cmd, PositionController(nominal, rate_hz=100.0, thrust_per_accel=float(act.thrust_per_accel[0]))]
    else:
        cmd = Command("command", "attitude_sp")
        blocks.append(cmd)
    blocks += [AttitudeController(nominal, rate_hz=500.0), Mixer(nominal, rate_hz=500.0),
               Actuator(true, rate_hz=physics_hz, gain=gain)]
    loop = FlightLoop(true, blocks, plant_rate_hz=physics_hz, max_tilt=None)
    loop.start(x0, log=False)
    loop.bus["u"] = np.full(true.nu, gain * act.hover_rotor_cmd[0])
    states = []
    for a in commands:
        cmd.value = act.command(level, a[None])[0]
        loop.advance(int(physics_hz / control_hz))
        states.append(loop.bus["x"].copy())
    return np.array(states)


@pytest.mark.parametrize("vehicle", ["planar", "quadrotor"])
@pytest.mark.parametrize("level", [ActionLevel.ATTITUDE, ActionLevel.WAYPOINT])
def test_engine_inner_loops_equal_the_reference_stack(vehicle, level):
    rng = np.random.default_rng(3)
    params = PlanarQuadrotorParams.crazyflie() if vehicle == "planar" else QuadrotorParams.crazyflie()
    gain = 0.9
    batch = VehicleBatch(vehicle, 1, params, level, physics_hz=500.0, control_hz=50.0)
    batch.set_vehicles(params, motor_gain=gain)
    nx = 6 if vehicle == "planar" else 13
    x0 = np.zeros(nx)
    if vehicle == "quadrotor":
        x0 = Quadrotor(params).from_error_state(rng.normal(size=12) * 0.1)
    else:
        x0 = rng.normal(size=6) * 0.1
    batch.reset(x0[None])
    commands = rng.uniform(-0.4, 0.4, size=(15, batch.action_dim))
    ours = []
    for a in commands:
        batch.step(a[None])
        ours.append(batch.x[0])
    ref = _reference_loop(vehicle, level, params, gain, batch.actuation, x0, commands)
    np.testing.assert_allclose(np.array(ours), ref, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("vehicle", ["planar", "quadrotor"])
@pytest.mark.parametrize("level", list(ActionLevel))
@pytest.mark.parametrize("motor", [0.85, 1.0, 1.15])
def test_action_zero_hovers_at_every_level(vehicle, level, motor):
    params = PlanarQuadrotorParams.crazyflie() if vehicle == "planar" else QuadrotorParams.crazyflie()
    batch = VehicleBatch(vehicle, 2, params, level, physics_hz=500.0, control_hz=50.0)
    batch.set_vehicles(params.replace(mass=params.mass * np.array([1.0, 1.2])), motor_gain=motor)
    x_eq = np.zeros((2, 6 if vehicle == "planar" else 13))
    if vehicle == "quadrotor":
        x_eq[:, 6] = 1.0
    batch.reset(x_eq)
    for _ in range(50):  # 1 s
        batch.step(np.zeros((2, batch.action_dim)))
    z = batch.x[:, 1 if vehicle == "planar" else 2]
    assert np.all(np.abs(z) < 0.01)


_FALLBACK_SCRIPT = """
import json, numpy as np
from hoverlab.engine import VehicleBatch, JIT_ENABLED
from hoverlab.models import PlanarQuadrotorParams, QuadrotorParams
out = {"jit": JIT_ENABLED}
rng = np.random.default_rng(5)
for vehicle, params in (("planar", PlanarQuadrotorParams.crazyflie()), ("quadrotor", QuadrotorParams.crazyflie())):
    for level in ("motors", "attitude", "waypoint"):
        b = VehicleBatch(vehicle, 4, params, level, physics_hz=500.0, control_hz=50.0, cost_q=None)
        b.set_vehicles(params.replace(mass=params.mass * np.array([0.9, 1.0, 1.1, 1.2])), motor_gain=0.95)
        x = np.zeros((4, b.nx))
        if vehicle == "quadrotor": x[:, 6] = 1.0
        x[:, 0] = [0.1, -0.2, 0.3, 0.0]
        b.reset(x)
        for k in range(10):
            b.step(rng.uniform(-0.5, 0.5, (4, b.action_dim)))
        out[vehicle + "/" + level] = b.B.tolist()
print(json.dumps(out))
"""


def test_numpy_fallback_gives_the_compiled_numbers():
    runs = {}
    for flag in ("1", "0"):
        env = {**os.environ, "HOVERLAB_JIT": flag}
        res = subprocess.run([sys.executable, "-c", _FALLBACK_SCRIPT], capture_output=True, text=True, env=env,
                             timeout=300)
        assert res.returncode == 0, res.stderr
        runs[flag] = json.loads(res.stdout)
    assert runs["0"]["jit"] is False
    for key in runs["1"]:
        if key != "jit":
            np.testing.assert_allclose(np.array(runs["0"][key]), np.array(runs["1"][key]), rtol=1e-12, atol=1e-12,
                                       err_msg=key)


def test_divergence_is_detected_per_vehicle():
    params = PlanarQuadrotorParams.crazyflie()
    b = VehicleBatch("planar", 2, params, "motors", physics_hz=200.0, control_hz=100.0, divergence_bound=10.0)
    b.reset(np.array([[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 50.0, 0]], float))
    b.step(np.zeros((2, 2)))
    assert b.diverged.tolist() == [False, True]


def test_batch_refuses_rates_that_do_not_divide():
    from hoverlab import HoverlabError

    with pytest.raises(HoverlabError, match="control_hz"):
        VehicleBatch("planar", 1, PlanarQuadrotorParams(), "motors", physics_hz=200.0, control_hz=70.0)
    with pytest.raises(HoverlabError, match="vehicle"):
        VehicleBatch("hexa", 1, PlanarQuadrotorParams())


@pytest.mark.parametrize("method", METHODS)
def test_plant_step_of_the_generic_simulators_equals_the_reference(method):
    from hoverlab.engine._plant import plant_step

    rng = np.random.default_rng(7)
    for model, x, nu, nw in ((PlanarQuadrotor(_planar_params(rng, 5)), rng.normal(size=(5, 6)) * 0.3, 2, 2),
                             (Quadrotor(_quad_params(rng, 5)), Quadrotor().from_error_state(rng.normal(size=(5, 12)) * 0.3),
                              4, 3)):
        u, w = rng.uniform(0, 0.15, size=(5, nu)), rng.normal(size=(5, nw)) * 0.01
        ref = model.project(step(method, lambda z: model.f(z, u, w), x, 1e-3, model.velocity_mask))
        np.testing.assert_allclose(plant_step(model, x, u, w, 1e-3, method), ref, rtol=1e-12, atol=1e-13)


def test_vectorizable_sine_and_cosine_equal_numpys_to_rounding():
    from hoverlab.engine._kernels import COMPILED

    x = np.random.default_rng(8).uniform(-1e5, 1e5, 4000)
    x[:1000] = np.linspace(-7.0, 7.0, 1000)
    sc = np.array([COMPILED["fast_sin_cos"](v) for v in x])
    assert np.max(np.abs(sc[:, 0] - np.sin(x))) <= 4e-16
    assert np.max(np.abs(sc[:, 1] - np.cos(x))) <= 4e-16
