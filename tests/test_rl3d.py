"""3D RL: the QuadHoverLQ-v0 certificate, LSPI with discount annealing, and the SB3 adapter."""

import json

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

import hoverlab.rl as rl
from hoverlab import HoverlabError
from hoverlab.cli import main as cli
from hoverlab.rl import (HoverVectorEnv, LinearPolicy, QuadHoverEnv, QuadHoverLQEnv, certify, lqr_policy,
                         standard_evaluation_states, standard_initial_states)
from hoverlab.rl._annealing import AnnealedLSPIConfig, _growth_rate, _lstdq_greedy
from hoverlab.rl._sb3 import SameStepAutoreset


@pytest.fixture(scope="module")
def lq():
    return QuadHoverLQEnv()


def test_quad_lq_optimum_is_x0_P_x0_to_the_episode_tail(lq):
    opt = lq.optimum()
    rho = np.max(np.abs(np.linalg.eigvals(lq.Ad - lq.Bd @ opt.K)))
    for x0 in standard_initial_states(lq.x_max)[::3]:
        obs, _ = lq.reset(options={"x0": x0})
        total = 0.0
        for _ in range(lq.max_steps):
            obs, r, term, trunc, _ = lq.step(lq.optimal_action(obs))
            total -= r
        assert trunc and not term
        # what is left after the episode is x_T' P x_T <= rho^(2T) x0' P x0: far below the tolerance
        assert rho ** (2 * lq.max_steps) < 1e-8
        assert total == pytest.approx(opt.cost_to_go(x0), rel=1e-6)


def test_quad_lq_is_the_linearization_of_the_3d_hover_env(lq):
    # ZOH of the continuous linearization (independently, with SciPy)
    n, m = lq.B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = lq.A, lq.B
    E = scipy.linalg.expm(F * lq.dt)
    np.testing.assert_allclose(lq.Ad, E[:n, :n], atol=1e-12)
    np.testing.assert_allclose(lq.Bd, E[:n, n:], atol=1e-12)
    # a small step of the nonlinear env from a small error state matches the LQ env (same scaling of obs/actions)
    quad = QuadHoverEnv()
    x0 = 1e-3 * standard_initial_states(lq.x_max)[-1]
    a = np.array([0.01, -0.02, 0.015, -0.005])
    o_lin = lq.reset(options={"x0": x0})[0]
    o_nl = quad.reset(options={"x0": x0})[0]
    np.testing.assert_allclose(o_lin, o_nl, atol=1e-7)
    o_lin, *_ = lq.step(a)
    o_nl, *_ = quad.step(a)
    np.testing.assert_allclose(o_nl, o_lin, atol=2e-5 * np.max(np.abs(o_lin)) + 1e-7)
    assert lq.observation_space.shape == quad.observation_space.shape
    np.testing.assert_array_equal(standard_initial_states(lq.x_max), standard_evaluation_states(quad))


def test_quad_lq_registered_and_checked():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("hoverlab/QuadHoverLQ-v0")
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == 1000 and env.observation_space.shape == (12,)


def test_certificate_3d_verdicts(lq):
    assert certify(lq.optimal_action).verdict == "recovers LQR"
    assert certify(lqr_policy(QuadHoverEnv())).verdict == "recovers LQR"  # the 3D env's LQR, unchanged
    big = certify(lambda obs: 1.5 * lq.optimal_action(obs))
    assert big.verdict != "recovers LQR" and big.gain_error == pytest.approx(0.5, rel=1e-3)
    assert big.env_id == "hoverlab/QuadHoverLQ-v0"
    zero = certify(LinearPolicy(np.zeros((4, 12))))
    assert zero.verdict == "unstable" and "under-trained" in zero.explanation
    flipped = certify(lambda obs: -lq.optimal_action(obs), lq)
    assert flipped.verdict == "unstable" and "sign error" in flipped.explanation
    scaled = certify(lambda obs: 5 * lq.optimal_action(obs), lq)
    assert scaled.verdict == "unstable" and "scaling error" in scaled.explanation


def test_certificate_refuses_what_it_cannot_judge(lq):
    with pytest.raises(HoverlabError, match="action_level 'attitude'"):
        certify(LinearPolicy(np.zeros((4, 12)), action_level="attitude"))
    with pytest.raises(HoverlabError, match="maps 12 to 3"):
        certify(LinearPolicy(np.zeros((3, 12))))  # a waypoint-level policy
    with pytest.raises(HoverlabError, match=r"shape \(2,\)"):
        certify(lambda obs: np.zeros(2), lq)  # the planar action on the 3D problem
    with pytest.raises(HoverlabError, match="cannot tell which hover"):
        certify(lambda obs: np.zeros(7))
    with pytest.raises(HoverlabError, match="cost_tol"):
        certify(lq.optimal_action, cost_tol=-1)


def test_certify_cli_3d(tmp_path, capsys):
    assert cli(["rl", "certify", "--env", "hoverlab/QuadHoverLQ-v0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["verdict"] == "recovers LQR"
    lq = QuadHoverLQEnv()
    K = lq.optimum().K * lq.x_max / lq.action_scale
    LinearPolicy(-K, action_level="motors").save(tmp_path / "k.npz")
    assert cli(["rl", "certify", "--policy", str(tmp_path / "k.npz"), "--json"]) == 0  # env from the file's spaces
    doc = json.loads(capsys.readouterr().out)
    assert doc["env_id"] == "hoverlab/QuadHoverLQ-v0" and doc["verdict"] == "recovers LQR"
    LinearPolicy(np.zeros((4, 12)), action_level="attitude").save(tmp_path / "att.npz")
    assert cli(["rl", "certify", "--policy", str(tmp_path / "att.npz")]) == 2
    assert "motor-level" in capsys.readouterr().err
    assert cli(["rl", "certify", "--env", "hoverlab/QuadHover-v0", "--policy", "zero"]) == 1
    assert "under-trained" in capsys.readouterr().out


def _lq_transitions(env, W, sigma, n, rng):
    obs, a, c, nxt = [], [], [], []
    for _ in range(n):
        env.reset(options={"x0": rng.uniform(-0.2, 0.2, env.state_dim) * env.x_max})
        o = env.x / env.x_max  # the exact (float64) observation: the data are then exactly linear
        for _ in range(20):
            act = o @ W.T + sigma * rng.standard_normal(W.shape[0])
            _, r, *_ = env.step(act)
            o2 = env.x / env.x_max
            obs.append(o), a.append(act), c.append(-r), nxt.append(o2)
            o = o2
    return [np.asarray(v, float) for v in (obs, a, c, nxt)]


def test_lstdq_step_equals_the_model_based_policy_improvement(lq):
    """On linear data, the greedy policy of the LSTD-Q fit at discount gamma is exactly one discounted
    policy-iteration (Hewer) step from the data-collecting policy — the step discount annealing takes."""
    rng = np.random.default_rng(0)
    gamma = 0.9
    data = _lq_transitions(lq, np.zeros((4, 12)), 0.1, 30, rng)
    W, b = _lstdq_greedy(data, np.zeros((4, 12)), np.zeros(4), gamma, ridge=0.0)
    # model-based: value of K = 0 at gamma in normalized coordinates, then the greedy gain
    S, U = np.diag(lq.x_max), lq.action_scale * np.eye(4)
    n = 12
    Wz = scipy.linalg.block_diag(S, U) @ lq.W @ scipy.linalg.block_diag(S, U)
    Qd, Nd, Rd = Wz[:n, :n], Wz[:n, n:], Wz[n:, n:]
    A = np.linalg.solve(S, lq.Ad @ S)
    B = np.linalg.solve(S, lq.Bd @ U)
    P = scipy.linalg.solve_discrete_lyapunov(np.sqrt(gamma) * A.T, Qd)
    W_model = -np.linalg.solve(Rd + gamma * B.T @ P @ B, Nd.T + gamma * B.T @ P @ A)
    np.testing.assert_allclose(W, W_model, rtol=1e-5, atol=1e-7 * np.abs(W_model).max())
    assert np.abs(b).max() < 1e-6


def test_growth_rate_estimate_matches_the_closed_loop_spectral_radius(lq):
    """The model-free stability margin that gates the discount: under LQR the measured per-step decay of |obs|
    is (close to) the spectral radius of the LQ closed loop, and a destabilizing gain is caught."""
    K = lq.optimum().K * lq.x_max / lq.action_scale
    venv = HoverVectorEnv(16, "quad_hover", episode_seconds=1.0, init_scale=0.2)
    rho = np.max(np.abs(np.linalg.eigvals(lq.Ad - lq.Bd @ lq.optimum().K)))
    assert _growth_rate(venv, -K, np.zeros(4), seed=0) == pytest.approx(rho, abs=0.01)
    assert _growth_rate(venv, 5 * -K, np.zeros(4), seed=0) > 1.0
    with pytest.raises(HoverlabError, match="shrink"):
        AnnealedLSPIConfig(shrink=1.5)


def test_same_step_autoreset_matches_the_native_next_step_env():
    """The SB3 adapter's core: a crashed vehicle is reset within the step that ends it (its last observation in
    the info), and every other vehicle evolves exactly as in the native env."""
    a = np.zeros((4, 2))
    a[0] = [1.0, -1.0]  # flips vehicle 0
    wrapped, native = SameStepAutoreset(HoverVectorEnv(4)), HoverVectorEnv(4)
    np.testing.assert_array_equal(wrapped.reset(seed=0), native.reset(seed=0)[0])
    for k in range(100):
        obs, rew, done, infos = wrapped.step(a)
        o_nat, r_nat, term, trunc, _ = native.step(a)
        np.testing.assert_array_equal(obs[1:], o_nat[1:])
        np.testing.assert_allclose(rew[1:], r_nat[1:], rtol=1e-6)
        if done[0]:
            break
    assert done[0] and term[0] and not infos[0]["TimeLimit.truncated"]
    np.testing.assert_array_equal(infos[0]["terminal_observation"], o_nat[0])
    assert np.all(np.abs(obs[0]) <= 0.5 + 1e-6) and obs.dtype == np.float32  # a fresh start
    assert all(not i for i in infos[1:]) and wrapped.env_steps == 4 * (k + 1) and wrapped.env_seconds > 0


def test_sb3_adapter_passes_the_vecenv_checks(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3", reason="Stable-Baselines3 is the optional 'rl' extra")
    import torch
    from stable_baselines3.common.vec_env import VecCheckNan, VecMonitor

    torch.set_num_threads(1)

    from hoverlab.rl._sb3 import sb3_vec_env

    venv = gym.make_vec("hoverlab/QuadHover-v0", num_envs=8, vectorization_mode="vector_entry_point")
    env = VecCheckNan(VecMonitor(sb3_vec_env(venv)), raise_exception=True)
    env.seed(3)
    obs = env.reset()
    assert obs.shape == (8, 12) and obs.dtype == np.float32 and env.observation_space.contains(obs[0])
    env.seed(3)
    np.testing.assert_array_equal(env.reset(), obs)  # seeded resets are reproducible
    obs, rew, done, infos = env.step(np.stack([env.action_space.sample() for _ in range(8)]))
    assert rew.shape == (8,) and done.shape == (8,) and len(infos) == 8
    assert env.get_attr("render_mode") == [None] * 8 and env.env_is_wrapped(gym.Wrapper) == [False] * 8
    model = sb3.PPO("MlpPolicy", env, n_steps=16, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    model.hoverlab_meta = {"action_level": "motors", "env_id": "hoverlab/QuadHover-v0"}
    model.save(str(tmp_path / "m.zip"))
    policy = rl.load_policy(tmp_path / "m.zip")
    assert policy.action_level == "motors"
    assert certify(policy).env_id == "hoverlab/QuadHoverLQ-v0"  # chosen from the model's spaces


def test_residual_rl_starts_at_lqr_and_never_accepts_a_worse_policy():
    from hoverlab.rl import ResidualConfig, compare_with_lqr, train_residual

    cfg = ResidualConfig(iterations=2, directions=2, top=1, horizon_s=0.2, validation=4, validation_s=0.3, seed=1)
    res = train_residual("quad_hover", config=cfg)
    costs = [c for _, c, accepted in res["history"] if accepted]
    assert res["history"][0][1] == res["validation_lqr_cost"]  # W = b = 0 is exactly LQR
    assert all(b <= a for a, b in zip(costs, costs[1:])) and res["validation_cost"] == costs[-1]
    zero = dict(res, W=np.zeros_like(res["W"]), b=np.zeros_like(res["b"]))
    same = compare_with_lqr(zero, scenarios=4)
    assert same["ratio"] == 1.0 and same["paired_difference"] == 0.0  # same seeded scenarios, same costs
    with pytest.raises(HoverlabError, match="top"):
        ResidualConfig(directions=2, top=3)


@pytest.mark.parametrize("argv, message", [
    (["--iterations", "-5"], "--iterations must be a positive integer"),
    (["--timesteps", "0"], "--timesteps"),
    (["--target", "-0.1"], "--target"),
    (["--algo", "lspi", "--action-level", "waypoint"], "motor-level"),
    (["--env", "hoverlab/QuadHover-v0", "--residual"], "--residual is for --algo ars"),
])
def test_train_cli_validates_every_option(argv, message, capsys):
    assert cli(["train", *argv]) == 2
    assert message in capsys.readouterr().err


def test_train_sb3_writes_progress_curve_and_a_certifiable_checkpoint(tmp_path):
    pytest.importorskip("stable_baselines3", reason="Stable-Baselines3 is the optional 'rl' extra")
    from hoverlab.rl import train_sb3

    model, history, info = train_sb3("ppo", "hoverlab/PlanarHover-v0", timesteps=64, eval_every=10**9, n_envs=8,
                                     n_steps=4, batch_size=32, n_epochs=1, out_dir=tmp_path, progress=False,
                                     eval_starts=standard_initial_states()[:1])
    assert [h[0] for h in history] == [8, 64] and info["env_steps"] == 64 and 0 < info["env_fraction"] < 1
    assert (tmp_path / "progress.csv").read_text().splitlines()[0].startswith("env_steps,wall_s,env_s")
    assert (tmp_path / "curve.png").stat().st_size > 1000
    policy = rl.load_policy(tmp_path / "model.zip")
    assert policy.action_level == "motors" and policy.env_id == "hoverlab/PlanarHover-v0"
    assert certify(policy).env_id == "hoverlab/PlanarHoverLQ-v0"
    _, again, _ = train_sb3("ppo", "hoverlab/PlanarHover-v0", timesteps=64, eval_every=10**9, n_envs=8, n_steps=4,
                            batch_size=32, n_epochs=1, progress=False, eval_starts=standard_initial_states()[:1])
    assert [h[3] for h in again] == [h[3] for h in history]  # --seed reproducible
    with pytest.raises(HoverlabError, match="algo must be"):
        train_sb3("a2c")


def test_discount_annealing_schedule_checkpoints_and_ctrl_c(tmp_path):
    from hoverlab.rl import train_annealed_lspi

    cfg = AnnealedLSPIConfig(iterations=3, envs=32, horizon_s=0.2, probe_s=0.3, seed=0)
    res = train_annealed_lspi("planar_hover", cfg, out_dir=tmp_path, progress=False)
    gammas = [h[4] for h in res.history]
    assert gammas[0] == cfg.gamma0 and all(b >= a for a, b in zip(gammas, gammas[1:])) and gammas[-1] > gammas[0]
    assert np.isfinite(res.history[-1][3])  # the last iteration is evaluated against LQR
    rows = (tmp_path / "progress.csv").read_text().splitlines()
    assert rows[0].startswith("iteration,wall_s,gamma,growth_rate") and len(rows) == 4
    assert rl.load_policy(tmp_path / "policy.npz").action_level == "motors"

    def interrupt(row):
        if row[0] == 2:
            raise KeyboardInterrupt

    stopped = train_annealed_lspi("planar_hover", cfg, out_dir=tmp_path / "stop", progress=False, callback=interrupt)
    assert stopped.interrupted and len(stopped.history) == 2 and (tmp_path / "stop" / "policy.npz").exists()
    again = train_annealed_lspi("planar_hover", cfg, progress=False)
    np.testing.assert_array_equal(again.policy.W, res.policy.W)  # seeded: reproducible
