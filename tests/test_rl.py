import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hoverlab.rl as rl
from hoverlab import HoverlabError
from hoverlab.cli import main as cli
from hoverlab.rl import (ARSConfig, DomainRandomization, HoverVectorEnv, LinearPolicy, PlanarHoverEnv,
                         PlanarHoverLQEnv, QuadHoverEnv, ResidualWrapper, certify, evaluate, load_policy,
                         lqr_policy, pid_policy, standard_evaluation_states, train_ars)
from hoverlab.rl._task import PlanarTask
from hoverlab.rl._train import LSPIConfig, train_lspi


@pytest.mark.parametrize("env_id", list(rl.ENV_IDS))
def test_check_env_passes_for_every_registered_id(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == rl.ENV_IDS[env_id][2]


@pytest.mark.parametrize("level", ["attitude", "waypoint"])
def test_check_env_other_levels(level):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(PlanarHoverEnv(level), skip_render_check=True)


def test_fast_path_equals_batched_reference():
    env = PlanarHoverEnv("motors", randomization=DomainRandomization(wind=0.01))
    env.reset(seed=4)
    task = PlanarTask(1, "motors", randomization=DomainRandomization(wind=0.01))
    task.set_vehicles(**env.task.factors)
    x = env.x.copy()
    rng = np.random.default_rng(0)
    for _ in range(40):
        a = rng.uniform(-1, 1, 2)
        x_fast, u_fast, c_fast = env._fast_motor_step(a)
        x, u, c = task.advance(x, a[None], 0.0, None)
        np.testing.assert_allclose(np.array([x_fast]), x, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(np.array([u_fast]), u, rtol=1e-14)
        assert c_fast == pytest.approx(float(c[0]), rel=1e-12)


def test_single_and_vector_envs_agree():
    vec = HoverVectorEnv(3, "planar_hover")
    vec.reset(seed=0)
    starts = vec.x.copy()
    singles = [PlanarHoverEnv() for _ in range(3)]
    obs_s = [e.reset(options={"x0": starts[i]})[0] for i, e in enumerate(singles)]
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.uniform(-0.5, 0.5, (3, 2))
        obs_v, r_v, *_ = vec.step(a)
        for i, e in enumerate(singles):
            obs_s[i], r, *_ = e.step(a[i])
            np.testing.assert_allclose(obs_s[i], obs_v[i], rtol=1e-5, atol=1e-6)
            assert r == pytest.approx(r_v[i], rel=1e-9)


def test_make_vec_and_next_step_autoreset():
    envs = gym.make_vec("hoverlab/PlanarHover-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, HoverVectorEnv) and envs.observation_space.shape == (4, 6)
    envs.reset(seed=0)
    # full thrust on one rotor flips vehicle 0 within a few steps
    a = np.zeros((4, 2))
    a[0] = [1.0, -1.0]
    for _ in range(100):
        obs, r, term, trunc, _ = envs.step(a)
        if term[0]:
            break
    assert term[0] and r[0] < -envs.unwrapped.task.crash_penalty * 0.99
    obs, r, term, trunc, _ = envs.step(a)  # the next step starts its new episode
    assert r[0] == 0.0 and not term[0] and not trunc[0]
    assert np.all(np.abs(obs[0]) <= 0.5 + 1e-6)  # a fresh start within half the Bryson box


def test_truncation_at_the_time_limit():
    env = gym.make("hoverlab/PlanarHover-v0")
    obs, _ = env.reset(seed=0, options={"x0": np.zeros(6)})
    policy = lqr_policy(env.unwrapped)
    for _ in range(500):
        obs, r, term, trunc, _ = env.step(policy(obs))
        assert not term
    assert trunc


def test_bad_actions_and_options():
    env = PlanarHoverEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"wind": 1})
    with pytest.raises(HoverlabError, match="'motors', 'attitude', 'waypoint'"):
        PlanarHoverEnv("thrust")
    with pytest.raises(HoverlabError, match="mismatch"):
        PlanarHoverEnv(mismatch={"battery": 0.9})
    vec = HoverVectorEnv(2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        vec.step(np.zeros(2))


def test_out_of_range_actions_are_clipped():
    a, b = PlanarHoverEnv(), PlanarHoverEnv()
    a.reset(seed=3)
    b.reset(seed=3)
    oa = a.step(np.array([5.0, -7.0]))[0]
    ob = b.step(np.array([1.0, -1.0]))[0]
    np.testing.assert_array_equal(oa, ob)


def test_domain_randomization_is_seeded_and_trim_follows_it():
    dr = DomainRandomization(mass=(1.3, 1.3), inertia=(1, 1), arm=(1, 1), motor=(0.9, 0.9))
    env = PlanarHoverEnv(randomization=dr)
    env.reset(seed=0, options={"x0": np.zeros(6)})
    for _ in range(100):
        obs, *_ = env.step(np.zeros(2))
    assert abs(obs[1] * 0.5) < 1e-9  # action 0 hovers the heavier vehicle with the weaker motors
    nominal = PlanarHoverEnv(randomization=dr, trim="nominal")
    nominal.reset(seed=0, options={"x0": np.zeros(6)})
    for _ in range(100):
        obs, *_ = nominal.step(np.zeros(2))
    assert obs[1] * 0.5 < -0.5  # with the nominal trim it sinks
    random = DomainRandomization()
    e1, e2 = PlanarHoverEnv(randomization=random), PlanarHoverEnv(randomization=random)
    e1.reset(seed=11)
    e2.reset(seed=11)
    assert e1.task.factors["mass"] == pytest.approx(e2.task.factors["mass"])
    e2.reset(seed=12)
    assert e1.task.factors["mass"] != pytest.approx(e2.task.factors["mass"])
    vec = HoverVectorEnv(8, randomization=random)
    vec.reset(seed=0)
    assert np.unique(np.round(vec.task.true.mass, 12)).size == 8
    with pytest.raises(HoverlabError, match="mass"):
        DomainRandomization(mass=(1.2, 0.8))


def test_lq_env_optimum_is_x0_P_x0():
    env = PlanarHoverLQEnv()
    opt = env.optimum()
    for x0 in standard_evaluation_states(env)[:6]:
        obs, _ = env.reset(options={"x0": x0})
        total = 0.0
        for _ in range(env.max_steps):
            obs, r, term, trunc, _ = env.step(env.optimal_action(obs))
            total -= r
        assert total == pytest.approx(opt.cost_to_go(x0), rel=1e-6)


def test_certificate_verdicts():
    env = PlanarHoverLQEnv()
    assert certify(env.optimal_action).verdict == "recovers LQR"
    assert certify(LinearPolicy(np.zeros((2, 6)))).verdict == "unstable"
    # the LQR cost is flat near its optimum: half the gain costs little, which is why K is checked too
    half = certify(lambda obs: 0.5 * env.optimal_action(obs))
    assert half.verdict == "near-optimal cost" and half.gain_error == pytest.approx(0.5, rel=1e-3)
    weak = certify(lambda obs: 0.1 * env.optimal_action(obs))
    assert weak.verdict == "suboptimal" and weak.cost_ratio > 1.05
    # the hover env's LQR baseline transfers to the LQ env unchanged (same observation and action scaling)
    assert certify(lqr_policy(PlanarHoverEnv())).gain_error < 1e-6


def test_residual_with_zero_correction_is_the_baseline():
    base_env, res_env = PlanarHoverEnv(), ResidualWrapper(PlanarHoverEnv(), base="lqr")
    obs_b, _ = base_env.reset(seed=5)
    obs_r, _ = res_env.reset(seed=5)
    policy = lqr_policy(base_env)
    for _ in range(200):
        obs_b, r_b, *_ = base_env.step(policy(obs_b))
        obs_r, r_r, _, _, info = res_env.step(np.zeros(2))
        np.testing.assert_array_equal(obs_b, obs_r)
        assert r_b == r_r
    result = train_ars(config=ARSConfig(iterations=2, eval_every=1, residual=True, directions=4, top=2,
                                        target=None), progress=False)
    assert result.history[0][3] == pytest.approx(1.0, abs=1e-12)  # training starts exactly at LQR
    with pytest.raises(ValueError, match="base"):
        ResidualWrapper(PlanarHoverEnv(), base="mpc")


def test_lspi_recovers_lqr_in_seconds(tmp_path):
    result = train_lspi(config=LSPIConfig(), out_dir=tmp_path, progress=False)
    assert result.seconds_to_target is not None and result.history[-1][3] < 1.05
    cert = certify(load_policy(result.path, PlanarHoverLQEnv()))
    assert cert.verdict == "recovers LQR"


def test_baselines_for_every_level():
    for level in ("motors", "attitude", "waypoint"):
        env = PlanarHoverEnv(level)
        res = evaluate(env, pid_policy(env), standard_evaluation_states(env)[:2])
        assert res["crash_rate"] == 0 and res["mean_cost"] < 1.0
    quad = QuadHoverEnv()
    res = evaluate(quad, lqr_policy(quad), standard_evaluation_states(quad)[:2])
    assert res["crash_rate"] == 0 and res["mean_cost"] < 0.5
    with pytest.raises(HoverlabError, match="pid_policy"):
        lqr_policy(PlanarHoverEnv("attitude"))


def test_tracking_env_and_options():
    env = gym.make("hoverlab/PlanarTrack-v0")
    res = evaluate(env, lqr_policy(env.unwrapped), [np.zeros(6)])
    assert res["crash_rate"] == 0
    windy = PlanarHoverEnv(wind=[0.02, 0.0], obs_noise_std=0.01, mismatch={"mass": 1.1})
    res = evaluate(windy, pid_policy(windy), [np.zeros(6)])
    assert res["crash_rate"] == 0


def test_load_policy_errors(tmp_path):
    LinearPolicy(np.zeros((2, 6))).save(tmp_path / "p.npz")
    with pytest.raises(HoverlabError, match=r"observations \(12,\)"):
        load_policy(tmp_path / "p.npz", QuadHoverEnv())
    (tmp_path / "p.txt").write_text("x")
    with pytest.raises(HoverlabError, match="unknown policy file type"):
        load_policy(tmp_path / "p.txt", PlanarHoverEnv())
    with pytest.raises(HoverlabError, match="no policy file"):
        load_policy(tmp_path / "missing.npz", PlanarHoverEnv())


def test_rl_cli(capsys, tmp_path):
    assert cli(["rl", "envs", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)) == len(rl.ENV_IDS)
    assert cli(["rl", "certify", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["verdict"] == "recovers LQR"
    assert cli(["train", "--out", str(tmp_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["certificate"]["verdict"] == "recovers LQR" and doc["ratio_to_lqr"] < 1.05
    assert cli(["rl", "evaluate", "--policy", str(tmp_path / "policy.npz"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["crash_rate"] == 0
    assert cli(["rl", "certify", "--policy", "nonsense"]) == 2
    assert "--policy must be" in capsys.readouterr().err


def test_render_rgb_array():
    for env_id, cls in (("hoverlab/PlanarHover-v0", PlanarHoverEnv), ("hoverlab/QuadHover-v0", QuadHoverEnv)):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(gym.make(env_id, render_mode="rgb_array").unwrapped)
        env = cls(render_mode="rgb_array")
        env.reset(seed=0)
        img = env.render()
        assert img.shape == (240, 240, 3) and img.dtype == np.uint8 and (img < 255).any()
    with pytest.raises(HoverlabError, match="render_mode"):
        PlanarHoverEnv(render_mode="human")


def test_stable_baselines3_models_load_and_certify(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3", reason="Stable-Baselines3 is the optional 'rl' extra")
    model = sb3.PPO("MlpPolicy", gym.make("hoverlab/PlanarHover-v0"), n_steps=64, batch_size=32, seed=0,
                    device="cpu")
    model.learn(64)
    model.save(str(tmp_path / "ppo.zip"))
    cert = certify(load_policy(tmp_path / "ppo.zip", PlanarHoverLQEnv()))
    assert cert.verdict in {"recovers LQR", "near-optimal cost", "suboptimal", "unstable"}
    with pytest.raises(HoverlabError, match="trained with observations"):
        load_policy(tmp_path / "ppo.zip", QuadHoverEnv())


def test_quad_fast_path_equals_batched_reference():
    from hoverlab.rl._quad_task import QuadTask

    env = QuadHoverEnv()
    env.reset(seed=3)
    task = QuadTask(1, "motors")
    x = env.x.copy()
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(-0.2, 0.2, 4)
        obs, reward, *_ = env.step(a)
        x, _, cost = task.advance(x, a[None], 0.0, None)
        np.testing.assert_allclose(env.x, x, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(obs, task.observe(x, 0.0)[0], atol=1e-6)
        assert -reward == pytest.approx(float(cost[0]), rel=1e-10)
