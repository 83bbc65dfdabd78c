"""MPC and gain scheduling as normalized-action baseline policies for the motor-level envs, like
:func:`~hoverlab.rl.lqr_policy`."""

from __future__ import annotations

import numpy as np

from .._validate import HoverlabError
from ..control import GainScheduled, LinearMPC
from ._baselines import _task_of
from ._lq import PlanarHoverLQEnv
from ._task import QuadTask
from ._task import ActionLevel


def _motor_task(env, what):
    task = _task_of(env)
    if isinstance(task, PlanarHoverLQEnv):
        raise HoverlabError(f"{what} is for the quadrotor envs; on the linear-quadratic env use lqr_policy(env)")
    if task.level is not ActionLevel.MOTORS:
        raise HoverlabError(f"{what} acts on rotor thrusts; for action_level {task.level.value!r} use pid_policy(env)")
    return task


def _errors(task, obs):
    o = np.atleast_2d(np.asarray(obs, float))
    n = 12 if isinstance(task, QuadTask) else 6
    return o[:, :n] * task.x_max[:n]


def mpc_policy(env, horizon: int = 20, tilt_max: float | None = None):
    """Linear MPC with the env's rotor limits as a policy ``obs -> a`` (single or batched observations).

    Same model, weights (the task's ``Q, R``) and rate as :func:`lqr_policy`, so with inactive constraints it
    is that policy; the returned callable carries ``.mpc`` (its :class:`~hoverlab.control.LinearMPC`, with
    ``.mpc.stats`` counting the fallbacks to saturated LQR)."""
    from ..analysis import linearize

    task = _motor_task(env, "mpc_policy")
    A, B = linearize(task.nominal_model, error_state=isinstance(task, QuadTask))
    h = float(np.mean(task.u_hover_cmd))
    f_max = float(np.max(task.nominal.rotor_thrust_max))
    n = A.shape[0]
    bounds = None
    if tilt_max is not None:
        bounds = np.full(n, np.inf)
        bounds[[6, 7] if isinstance(task, QuadTask) else [2]] = tilt_max
    core = LinearMPC(A, B, task.Q, task.R, dt=task.dt, horizon=horizon, u_min=np.full(B.shape[1], -h),
                     u_max=np.full(B.shape[1], f_max - h), x_min=None if bounds is None else -bounds, x_max=bounds)

    def policy(obs):
        e = _errors(task, obs)
        du = np.array([core.control(row, key=i) for i, row in enumerate(e)])
        a = np.clip(du / task.u_scale[:len(du), None], -1.0, 1.0)
        return a[0] if np.ndim(obs) == 1 else a

    policy.mpc = core
    policy.reset = lambda: core._warm.clear()
    return policy


def scheduled_policy(env, tilts=None):
    """The tilt gain schedule (:meth:`~hoverlab.control.GainScheduled.tilt` with the task's ``Q, R`` at its
    rate) as a policy ``obs -> a``; ``tilts`` (rad) default to 13 points over +-1.5 rad."""
    task = _motor_task(env, "scheduled_policy")
    tilts = np.linspace(-1.5, 1.5, 13) if tilts is None else tilts
    sched = GainScheduled.tilt(task.nominal_model, task.Q, task.R, tilts, rate_hz=task.control_hz)

    def policy(obs):
        e = _errors(task, obs)
        K = sched.gain(sched.scheduling_variable(e))
        a = np.clip(-np.einsum("nij,nj->ni", K, e) / task.u_scale[:len(e), None], -1.0, 1.0)
        return a[0] if np.ndim(obs) == 1 else a

    policy.schedule = sched
    return policy
