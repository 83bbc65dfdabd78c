"""Bad inputs at the engine's and the RL environments' boundaries (from a fresh audit): each is refused with an
error that names the parameter."""

import gymnasium as gym
import numpy as np
import pytest

import hoverlab.rl as rl
from hoverlab.engine import VehicleBatch
from hoverlab.models import PlanarQuadrotorParams, QuadrotorParams

P = PlanarQuadrotorParams.crazyflie()


def _batch(n=3):
    return VehicleBatch("planar", n, P, "motors", physics_hz=200.0, control_hz=100.0)


def _env():
    return gym.make("hoverlab/PlanarHover-v0").unwrapped


def _vec(n=3):
    v = gym.make_vec("hoverlab/PlanarHover-v0", num_envs=n, vectorization_mode="vector_entry_point")
    v.reset(seed=0)
    return v


def _reset(env):
    env.reset(seed=0)
    return env


CASES = [
    ("num-huge", lambda: VehicleBatch("planar", 10**12, P), "num"),
    ("num-nan", lambda: VehicleBatch("planar", float("nan"), P), "num"),
    ("nominal-none", lambda: VehicleBatch("planar", 2, None), "nominal"),
    ("nominal-3d-on-planar", lambda: VehicleBatch("planar", 2, QuadrotorParams()), "nominal"),
    ("cost_r-matrix", lambda: VehicleBatch("planar", 2, P, cost_r=np.eye(5)), "cost_r"),
    ("reset-short-state", lambda: _batch().reset(np.zeros((3, 5))), "x"),
    ("reset-wrong-count", lambda: _batch().reset(np.zeros((2, 6))), "x"),
    ("reset-string", lambda: _batch().reset("abc"), "x"),
    ("reset-idx-out", lambda: _batch().reset(np.zeros((1, 6)), idx=[7]), "idx"),
    ("reset-nan", lambda: _batch().reset(np.full((3, 6), np.nan)), "x"),
    ("step-wide-action", lambda: _batch().step(np.zeros((3, 3))), "a"),
    ("step-wrong-count", lambda: _batch().step(np.zeros((2, 2))), "a"),
    ("step-string", lambda: _batch().step("x"), "a"),
    ("step-nan", lambda: _batch().step(np.full((3, 2), np.nan)), "a"),
    ("set_vehicles-mass-count", lambda: _batch().set_vehicles(P.replace(mass=np.array([0.03, 0.03]))), "params.mass"),
    ("set_vehicles-gain-count", lambda: _batch().set_vehicles(motor_gain=[1.0, 1.0]), "motor_gain"),
    ("set_vehicles-3d-params", lambda: _batch().set_vehicles(QuadrotorParams()), "params"),
    ("set_vehicles-idx-out", lambda: _batch().set_vehicles(idx=[5]), "idx"),
    ("num_envs-huge", lambda: gym.make_vec("hoverlab/PlanarHover-v0", num_envs=10**11,
                                           vectorization_mode="vector_entry_point"), "num"),
    ("randomization-scalar", lambda: rl.DomainRandomization(mass=0.9), "mass"),
    ("randomization-strings", lambda: rl.DomainRandomization(arm=("a", "b")), "arm"),
    ("env-x0-string", lambda: _env().reset(options={"x0": "abc"}), "options['x0']"),
    ("env-x0-ragged", lambda: _env().reset(options={"x0": [[0, 0], [0]]}), "options['x0']"),
    ("env-action-string", lambda: _reset(_env()).step("x"), "action"),
    ("vec-vehicles-count", lambda: _vec().reset(options={"vehicles": {"mass": [1, 1]}}), "options['vehicles']['mass']"),
    ("vec-vehicles-string", lambda: _vec().reset(options={"vehicles": {"mass": "a"}}), "options['vehicles']['mass']"),
    ("vec-wind-shape", lambda: _vec().reset(options={"wind": np.zeros((3, 3))}), "options['wind']"),
    ("vec-wind-string", lambda: _vec().reset(options={"wind": "a"}), "options['wind']"),
    ("vec-x0-string", lambda: _vec().reset(options={"x0": "abc"}), "options['x0']"),
    ("vec-x0-ragged", lambda: _vec().reset(options={"x0": [[0] * 6, [0] * 5, [0] * 6]}), "options['x0']"),
    ("vec-step-string", lambda: _vec().step("x"), "actions"),
    ("evaluate-episodes-zero", lambda: rl.evaluate(_env(), rl.lqr_policy(_env()), episodes=0), "episodes"),
    ("evaluate-episodes-negative", lambda: rl.evaluate(_env(), rl.lqr_policy(_env()), episodes=-1), "episodes"),
    ("evaluate-episodes-float", lambda: rl.evaluate(_env(), rl.lqr_policy(_env()), episodes=2.5), "episodes"),
    ("evaluate-seed-string", lambda: rl.evaluate(_env(), rl.lqr_policy(_env()), episodes=1, seed="a"), "seed"),
    ("evaluate-policy-int", lambda: rl.evaluate(_env(), 5, episodes=1), "policy"),
    ("evaluate-env-string", lambda: rl.evaluate("x", lambda o: o, episodes=1), "env"),
    ("evaluate-starts-shape", lambda: rl.evaluate(_env(), rl.lqr_policy(_env()), initial_states=np.zeros((2, 4))),
     "initial_states"),
    ("load_policy-int", lambda: rl.load_policy(5), "path"),
    ("certify-level-unknown", lambda: rl.certify(rl.lqr_policy(rl.PlanarHoverLQEnv()), action_level="x"),
     "action_level"),
]


@pytest.mark.parametrize("fn,needle", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_refused_and_named(fn, needle):
    with pytest.raises((ValueError, TypeError)) as info:
        fn()
    assert needle in str(info.value), str(info.value)


def test_garbage_npz_is_named_not_unpickled(tmp_path):
    path = tmp_path / "garbage.npz"
    path.write_bytes(b"not a zip file at all")
    with pytest.raises(ValueError, match="not a valid .npz policy file") as info:
        rl.load_policy(path)
    assert "allow_pickle" not in str(info.value)
