"""Stable-Baselines3 on the native batched env: N vehicles in one process, no SubprocVecEnv.

:class:`SameStepAutoreset` turns :class:`HoverVectorEnv`'s Gymnasium ``NEXT_STEP`` autoreset into the
same-step autoreset SB3 expects (a finished sub-environment is reset inside the step that ends it; its
last observation goes to ``info["terminal_observation"]``). It needs no SB3 and is tested without it.
:func:`sb3_vec_env` wraps it in an ``stable_baselines3.common.vec_env.VecEnv`` (optional ``rl`` extra).

A finished sub-environment is restarted with Gymnasium's partial reset,
``HoverVectorEnv.reset(options={"reset_mask": done})``.
"""

from __future__ import annotations

import time

import numpy as np

from .._validate import HoverlabError


class SameStepAutoreset:
    """Steps a :class:`~hoverlab.rl.HoverVectorEnv` with same-step autoreset and SB3's info conventions.

    ``step(actions) -> (obs, rewards, dones, infos)``; for each finished sub-environment ``infos[i]`` holds
    ``terminal_observation`` and ``TimeLimit.truncated`` (truncated and not terminated) and ``obs[i]`` is
    the first observation of its next episode. ``env_seconds`` accumulates the wall time spent in the env.
    """

    def __init__(self, venv):
        self.venv = venv
        self.num_envs = venv.num_envs
        self.single_observation_space = venv.single_observation_space
        self.single_action_space = venv.single_action_space
        self.env_seconds = 0.0
        self.env_steps = 0

    def reset(self, seed=None):
        t0 = time.perf_counter()
        obs, _ = self.venv.reset(seed=seed)
        self.env_seconds += time.perf_counter() - t0
        return np.asarray(obs, np.float32)

    def _reset_done(self, done):
        obs, _ = self.venv.reset(options={"reset_mask": done})
        return obs

    def step(self, actions):
        t0 = time.perf_counter()
        obs, rewards, terminated, truncated, _ = self.venv.step(actions)
        obs = np.asarray(obs, np.float32)
        dones = np.asarray(terminated | truncated, bool)
        infos = [{} for _ in range(self.num_envs)]
        if dones.any():
            final = obs.copy()
            fresh = np.asarray(self._reset_done(dones), np.float32)
            obs[dones] = fresh[dones]
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = final[i]
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        self.env_seconds += time.perf_counter() - t0
        self.env_steps += self.num_envs
        return obs, np.asarray(rewards, np.float32), dones, infos


def sb3_vec_env(venv):
    """An SB3 ``VecEnv`` over a :class:`~hoverlab.rl.HoverVectorEnv` (or a ``gymnasium.make_vec`` of a hoverlab
    id with ``vectorization_mode="vector_entry_point"``); needs the optional ``rl`` extra."""
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        raise HoverlabError("the SB3 adapter needs Stable-Baselines3: pip install 'hoverlab[rl]' torch==2.13.0") from None

    class HoverSB3VecEnv(VecEnv):
        """SB3 ``VecEnv`` over the native batched hover env (same-step autoreset, one process)."""

        def __init__(self, venv):
            self.core = SameStepAutoreset(getattr(venv, "unwrapped", venv))
            self.render_mode = None
            super().__init__(self.core.num_envs, self.core.single_observation_space, self.core.single_action_space)
            self._actions = None

        def reset(self):
            seed = self._seeds[0]
            obs = self.core.reset(seed=seed)
            self._reset_seeds()
            self._reset_options()
            return obs

        def step_async(self, actions):
            self._actions = np.asarray(actions, np.float64).reshape(self.num_envs, -1)

        def step_wait(self):
            return self.core.step(self._actions)

        def close(self):
            self.core.venv.close()

        def get_attr(self, attr_name, indices=None):
            if attr_name == "render_mode":
                return [None] * len(self._get_indices(indices))
            value = getattr(self.core.venv, attr_name)
            return [value] * len(self._get_indices(indices))

        def set_attr(self, attr_name, value, indices=None):
            setattr(self.core.venv, attr_name, value)

        def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
            result = getattr(self.core.venv, method_name)(*method_args, **method_kwargs)
            return [result] * len(self._get_indices(indices))

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * len(self._get_indices(indices))

        @property
        def env_seconds(self):
            return self.core.env_seconds

    return HoverSB3VecEnv(venv)


#: recommended settings per algorithm, measured on the 2-core machine (see the rl README's table)
RECOMMENDED = {
    # SB3's PPO defaults but 8 x 256-step rollouts (2048 samples, 320 minibatch steps per update): 1.07x LQR
    # at 200 k steps on the planar hover; n_steps=2048 (the default) gives only ~13 updates in 200 k steps
    "ppo": {"n_envs": 8, "kwargs": {"n_steps": 256, "batch_size": 64, "n_epochs": 10, "learning_rate": 3e-4,
                                    "gamma": 0.99, "gae_lambda": 0.95, "ent_coef": 0.0,
                                    "policy_kwargs": {"net_arch": [64, 64]}}},
    "sac": {"n_envs": 8, "kwargs": {"learning_rate": 1e-3, "buffer_size": 200_000, "batch_size": 256,
                                    "learning_starts": 2_000, "train_freq": 1, "gradient_steps": 2, "gamma": 0.99,
                                    "policy_kwargs": {"net_arch": [64, 64]}}},
    "td3": {"n_envs": 8, "kwargs": {"learning_rate": 1e-3, "buffer_size": 200_000, "batch_size": 256,
                                    "learning_starts": 2_000, "train_freq": 1, "gradient_steps": 2, "gamma": 0.99,
                                    "policy_kwargs": {"net_arch": [64, 64]}}},
}
_TASK_OF = {"hoverlab/PlanarHover-v0": "planar_hover", "hoverlab/QuadHover-v0": "quad_hover",
            "hoverlab/PlanarTrack-v0": "planar_track"}


def _baseline(env):
    from ._baselines import lqr_policy, pid_policy

    return (lqr_policy(env), "LQR") if env.level.value == "motors" else (pid_policy(env), "PID")


def train_sb3(algo: str = "ppo", env_id: str = "hoverlab/PlanarHover-v0", action_level: str = "motors",
              timesteps: int = 200_000, seed: int = 0, out_dir=None, eval_every: int = 20_000, n_envs: int | None = None,
              progress: bool = True, target: float | None = None, stream=None, torch_threads: int | None = 1,
              max_seconds: float | None = None, eval_starts=None, normalize_reward: bool = False,
              **algo_kwargs):
    """Train an SB3 ``algo`` (``ppo``, ``sac``, ``td3``) on ``n_envs`` native batched vehicles in one process.

    Every ``eval_every`` env steps the deterministic policy is evaluated on the standard states against the
    level's baseline (LQR at the motor level, the PID cascade above it) and the row ``(env steps, wall s,
    env s, cost, cost / baseline, crash rate)`` goes to ``out_dir/progress.csv`` (and TensorBoard when installed);
    ``out_dir/model.zip`` is checkpointed at each evaluation and on Ctrl-C, ``out_dir/curve.png`` plots
    cost / baseline against steps and wall time. Defaults come from :data:`RECOMMENDED`; ``algo_kwargs``
    override them. ``target``: stop once cost / baseline <= 1 + target; ``max_seconds``: stop (after an
    evaluation) once this much wall time has passed; ``eval_starts`` replaces the standard evaluation states.
    ``normalize_reward`` wraps the training env in SB3's ``VecNormalize(norm_obs=False)`` (the observations
    are already scaled by Bryson's maxima; it was worse here). ``torch_threads`` (default 1) caps PyTorch's
    intra-op threads: on a small shared CPU its default (all cores) made PPO 20x slower here for 64-unit
    networks; None leaves it alone. Returns ``(model, history, info)``.
    """
    try:
        import stable_baselines3 as sb3
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    except ImportError:
        raise HoverlabError(f"--algo {algo} needs Stable-Baselines3: pip install 'hoverlab[rl]' torch==2.13.0") from None
    import gymnasium as gym

    from ._baselines import evaluate, standard_evaluation_states
    from ._train_ux import TrainingLog
    from ._vector import HoverVectorEnv

    if algo not in RECOMMENDED:
        raise HoverlabError(f"algo must be one of {', '.join(RECOMMENDED)}, got {algo!r}")
    if env_id not in _TASK_OF:
        raise HoverlabError(f"env must be one of {', '.join(_TASK_OF)} (the vectorized hoverlab ids), got {env_id!r}")
    if torch_threads is not None:
        import torch

        torch.set_num_threads(int(torch_threads))
    rec = RECOMMENDED[algo]
    n_envs = int(n_envs or rec["n_envs"])
    kwargs = {**rec["kwargs"], **algo_kwargs}
    venv = HoverVectorEnv(n_envs, _TASK_OF[env_id], action_level=action_level)
    monitored = VecMonitor(sb3_vec_env(venv))
    env = VecNormalize(monitored, norm_obs=False, norm_reward=True) if normalize_reward else monitored
    env.seed(seed)
    eval_env = gym.make(env_id, action_level=action_level).unwrapped
    starts = standard_evaluation_states(eval_env) if eval_starts is None else np.asarray(eval_starts, float)
    base_policy, base_name = _baseline(eval_env)
    base_cost = evaluate(eval_env, base_policy, starts)["mean_cost"]
    if not base_cost > 0:
        raise HoverlabError(f"eval_starts give the {base_name} baseline a cost of {base_cost}: cost / baseline is "
                            "undefined; start away from hover")
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]
    model = cls("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **kwargs)
    model.hoverlab_meta = {"action_level": action_level, "env_id": env_id, "algo": algo}
    log = TrainingLog(out_dir, base_name, base_cost, total=timesteps, progress=progress, stream=stream)
    start = time.perf_counter()
    core = monitored.venv.core

    def save():
        if log.out:
            model.save(str(log.out / "model.zip"))

    class EvalAgainstBaseline(BaseCallback):
        def __init__(self):
            super().__init__()
            self.next_eval = 0

        def _on_step(self):
            log.advance(self.num_timesteps)
            late = max_seconds is not None and time.perf_counter() - start > max_seconds
            if self.num_timesteps < self.next_eval and not late:
                return True
            self.next_eval = self.num_timesteps + eval_every

            def policy(obs):
                return self.model.predict(np.asarray(obs, np.float32), deterministic=True)[0]

            res = evaluate(eval_env, policy, starts)
            ratio = log.row(self.num_timesteps, time.perf_counter() - start, core.env_seconds, res["mean_cost"],
                            res["crash_rate"])
            save()
            return not (late or (target is not None and ratio <= 1 + target))

    interrupted = False
    try:
        model.learn(total_timesteps=timesteps, callback=EvalAgainstBaseline())
    except KeyboardInterrupt:
        interrupted = True
    cb_policy = lambda obs: model.predict(np.asarray(obs, np.float32), deterministic=True)[0]  # noqa: E731
    if not interrupted and (not log.history or log.history[-1][0] != model.num_timesteps):
        res = evaluate(eval_env, cb_policy, starts)
        log.row(model.num_timesteps, time.perf_counter() - start, core.env_seconds, res["mean_cost"], res["crash_rate"])
    save()
    log.close()
    wall = time.perf_counter() - start
    info = {"algo": algo, "env_id": env_id, "action_level": action_level, "n_envs": n_envs, "seed": seed,
            "env_steps": int(model.num_timesteps), "seconds": wall, "env_seconds": core.env_seconds,
            "env_fraction": core.env_seconds / wall if wall > 0 else float("nan"), "baseline": base_name,
            "baseline_cost": base_cost, "interrupted": interrupted,
            "model_file": str(log.out / "model.zip") if log.out else None,
            "seconds_to_target": log.seconds_to(target) if target is not None else None}
    if log.history:
        info.update(eval_cost=log.history[-1][3], ratio_to_baseline=log.history[-1][4],
                    best_ratio=min(h[4] for h in log.history))
    return model, log.history, info
