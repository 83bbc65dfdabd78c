"""Gymnasium environments: planar hover, planar tracking, 3D hover, and the linear-quadratic hover."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

from .._validate import HoverlabError
from ._quad_task import QuadTask
from ._task import OBS_BOUND, ActionLevel, PlanarTask

_RESET_OPTIONS = {"x0", "randomize"}


def _first(value) -> float:
    return float(np.asarray(value, float).reshape(-1)[0])


def _check_action(action, shape):
    a = np.asarray(action, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape} (normalized to [-1, 1]), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action must be finite, got {a}")
    return np.clip(a, -1.0, 1.0)


class PlanarHoverEnv(gym.Env):
    """Hover the planar quadrotor at the origin (or track a reference, see :class:`PlanarTrackEnv`).

    **Actions** ``Box(-1, 1, (2,))``, by ``action_level``:
    ``"motors"``: rotor thrusts ``F_i = hover + a_i * min(hover, f_max - hover)`` (N), at 100 Hz;
    ``"attitude"``: ``[F, theta_sp] = [F_hover + a_0 * spread, a_1 * 0.5 rad]`` tracked by the attitude loop
    at 500 Hz, policy at 50 Hz; ``"waypoint"``: position setpoint ``target + a * 1 m`` flown by the cascade,
    policy at 10 Hz. Out-of-range actions are clipped; "hover" follows the (randomized) true vehicle unless
    ``trim="nominal"``.

    **Observation** ``Box(-50, 50, (6,))``: the error ``[y, z, theta, vy, vz, omega] - reference``
    divided by ``x_max`` (Bryson maxima, default 0.5 m, 0.5 m, 0.3 rad, 1 m/s, 1 m/s, 3 rad/s), world frame,
    theta wrapped to [-pi, pi], clipped to +-50.

    **Reward** ``-integral(e'Qe + du'R du) dt`` over the step with Bryson's ``Q = diag(1/x_max^2)`` and
    ``R = diag(1/du_max^2)``, minus ``action_rate_penalty * |a - a_prev|^2``; ``crash_penalty`` when
    ``terminated`` (more than ``position_limit`` from the reference, tilt past 90 degrees). ``truncated`` at
    ``episode_seconds``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, action_level="motors", episode_seconds: float = 5.0, render_mode=None, **task_kwargs):
        self.task = self._make_task(action_level, **task_kwargs)
        self.level = self.task.level
        if render_mode not in (None, "rgb_array"):
            raise HoverlabError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        if episode_seconds <= 0:
            raise HoverlabError(f"episode_seconds must be > 0, got {episode_seconds}")
        self.max_steps = int(round(episode_seconds * self.task.control_hz))
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.task.action_dim,), np.float32)
        self.observation_space = gym.spaces.Box(-OBS_BOUND, OBS_BOUND, (self.task.obs_dim,), np.float32)
        self._fast = (self.level is ActionLevel.MOTORS and type(self.task) is PlanarTask
                      and self.task.reference is None)
        self._inv_x_max = (1.0 / self.task.x_max).tolist()
        self._state = None
        self.x = None

    def _make_task(self, action_level, **kwargs):
        return PlanarTask(1, action_level, **kwargs)

    # -- gymnasium API ------------------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - _RESET_OPTIONS
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; valid: {sorted(_RESET_OPTIONS)}")
        if self.task.randomization is not None and options.get("randomize", True):
            self.task.sample_vehicles(self.np_random)
        if "x0" in options:
            x = self.task.lift(np.asarray(options["x0"], float).reshape(1, -1))
            if x.shape[1] != self.task.nx or not np.all(np.isfinite(x)):
                raise ValueError(f"options['x0'] must be {self.task.nx} finite numbers "
                                 f"({', '.join(self.task.state_names)}), got {options['x0']}")
        else:
            x = self.task.lift(self.task.initial_states(self.np_random, 1))
        self.x = x
        self.t = 0.0
        self.steps = 0
        self.prev_action = np.zeros(self.task.action_dim)
        self.task.start_stack(self.x, self.np_random)
        if self._fast:
            self._fast_constants()
            self._state = None
            self.prev_action = (0.0, 0.0)
        return self.task.observe(self.x, self.t, self.np_random)[0], self._info(cost=0.0)

    def step(self, action):
        if self.x is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        if self._fast:
            return self._fast_step(action)
        a = _check_action(action, self.action_space.shape)
        x, u, cost = self.task.advance(self.x, a[None, :], self.t, self.np_random)
        cost = float(cost[0]) if np.ndim(cost) else float(cost)
        self.x = x
        self.t = (self.steps + 1) * self.task.dt
        self.steps += 1
        self.u = u
        reward = -cost - self.task.action_rate_penalty * float(np.sum((a - self.prev_action) ** 2))
        self.prev_action = a
        terminated = bool(self.task.crashed(self.x, self.t)[0])
        if terminated:
            reward -= self.task.crash_penalty
        truncated = self.steps >= self.max_steps
        obs = self.task.observe(self.x, self.t, self.np_random)[0]
        return obs, float(reward), terminated, truncated, self._info(cost=cost)

    def _fast_step(self, action):
        """Motor-level hover step without per-call array work (same numbers as the batched path)."""
        if getattr(action, "shape", (2,)) != (2,):
            _check_action(action, self.action_space.shape)  # raises with the expected shape
        try:
            a0, a1 = action
            a0, a1 = float(a0), float(a1)
        except (TypeError, ValueError):
            _check_action(action, self.action_space.shape)  # raises with the expected shape
            raise
        if not (math.isfinite(a0) and math.isfinite(a1)):
            _check_action(action, self.action_space.shape)
        a0, a1 = min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)
        state, u, cost = self._fast_motor_step((a0, a1))
        self.steps += 1
        self.t = self.steps * self.task.dt
        p0, p1 = self.prev_action
        reward = -cost
        if self.task.action_rate_penalty:
            reward -= self.task.action_rate_penalty * ((a0 - p0) ** 2 + (a1 - p1) ** 2)
        self.prev_action = (a0, a1)
        y, z, th = state[0], state[1], state[2]
        lim = self.task.position_limit
        terminated = not (abs(y) <= lim and abs(z) <= lim and abs(th) <= math.pi / 2)
        if terminated:
            reward -= self.task.crash_penalty
        self.x = np.array([state])
        self.u = u
        wrapped = (th + math.pi) % (2 * math.pi) - math.pi
        ix = self._inv_x_max
        obs = [state[0] * ix[0], state[1] * ix[1], wrapped * ix[2], state[3] * ix[3], state[4] * ix[4],
               state[5] * ix[5]]
        if self.task.obs_noise_std > 0:
            obs = (np.asarray(obs) + self.task.obs_noise_std * self.np_random.standard_normal(6)).tolist()
        obs = np.clip(np.array(obs, np.float32), -OBS_BOUND, OBS_BOUND)
        return obs, reward, terminated, self.steps >= self.max_steps, {"cost": cost, "t": self.t}

    def _info(self, cost):
        return {"cost": cost, "t": getattr(self, "t", 0.0), "state": self.x[0].copy() if self.x is not None else None}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from ._render import render_planar

        return render_planar(self.x[0], self.task)

    # -- the scalar fast path (checked against PlanarTask.advance in the tests) -----------------------
    def _fast_constants(self):
        task, p = self.task, self.task.true
        self._k = (_first(p.mass), _first(p.inertia), _first(p.arm), _first(p.gravity), _first(task.motor),
                   _first(task.u_hover_cmd), _first(task.u_scale), _first(task.nominal.rotor_thrust_max),
                   float(np.max(task.model.u_max)), _first(task.f_ext[:, 0]), _first(task.f_ext[:, 1]),
                   tuple(np.diag(task.Q).tolist()), float(task.R[0, 0]), _first(task.u_hover_true),
                   1.0 / task.physics_hz, task.substeps)

    def _fast_motor_step(self, a):
        """One motor-level step in plain floats; returns ``(state list, (u1, u2), cost)``."""
        (m, inertia, d, g, gain, h, s, f_max_cmd, f_max, fy, fz, qd, r, hov, dt, n) = self._k
        u1 = min(max(gain * min(max(h + float(a[0]) * s, 0.0), f_max_cmd), 0.0), f_max)
        u2 = min(max(gain * min(max(h + float(a[1]) * s, 0.0), f_max_cmd), 0.0), f_max)
        acc, alpha = (u1 + u2) / m, (u2 - u1) * d / inertia
        fy_m, fz_m = fy / m, fz / m
        q0, q1, q2, q3, q4, q5 = qd
        du2 = r * ((u1 - hov) ** 2 + (u2 - hov) ** 2)
        sin, cos, pi = math.sin, math.cos, math.pi

        def cost_rate(y, z, th, vy, vz, om):
            e = (th + pi) % (2 * pi) - pi
            return q0 * y * y + q1 * z * z + q2 * e * e + q3 * vy * vy + q4 * vz * vz + q5 * om * om + du2

        y, z, th, vy, vz, om = self._state if self._state is not None else self.x[0].tolist()
        cost = 0.5 * cost_rate(y, z, th, vy, vz, om) * dt
        h2, h6 = 0.5 * dt, dt / 6.0
        for k in range(n):
            # RK4 on the planar equations; the input is held over the step
            a1y, a1z = -acc * sin(th) + fy_m, acc * cos(th) - g + fz_m
            th2, vy2, vz2, om2 = th + h2 * om, vy + h2 * a1y, vz + h2 * a1z, om + h2 * alpha
            a2y, a2z = -acc * sin(th2) + fy_m, acc * cos(th2) - g + fz_m
            th3, vy3, vz3, om3 = th + h2 * om2, vy + h2 * a2y, vz + h2 * a2z, om + h2 * alpha
            a3y, a3z = -acc * sin(th3) + fy_m, acc * cos(th3) - g + fz_m
            th4, vy4, vz4, om4 = th + dt * om3, vy + dt * a3y, vz + dt * a3z, om + dt * alpha
            a4y, a4z = -acc * sin(th4) + fy_m, acc * cos(th4) - g + fz_m
            y += h6 * (vy + 2.0 * (vy2 + vy3) + vy4)
            z += h6 * (vz + 2.0 * (vz2 + vz3) + vz4)
            th += h6 * (om + 2.0 * (om2 + om3) + om4)
            vy += h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
            vz += h6 * (a1z + 2.0 * (a2z + a3z) + a4z)
            om += dt * alpha
            cost += (0.5 if k == n - 1 else 1.0) * cost_rate(y, z, th, vy, vz, om) * dt
        self._state = [y, z, th, vy, vz, om]
        return self._state, (u1, u2), cost


class PlanarTrackEnv(PlanarHoverEnv):
    """Track a moving reference: a circle of radius ``radius`` (m) at ``speed`` (m/s) in the y-z plane.

    The observation appends the reference velocity ``[vy_ref, vz_ref] / x_max[3:5]`` to the error."""

    def __init__(self, action_level="motors", radius: float = 0.5, speed: float = 0.5, episode_seconds: float = 8.0,
                 **kwargs):
        if radius <= 0 or speed <= 0:
            raise HoverlabError(f"radius and speed must be > 0 (m, m/s), got {radius}, {speed}")
        w = speed / radius

        def circle(t):
            return (np.array([radius * np.sin(w * t), radius * (1 - np.cos(w * t))]),
                    np.array([speed * np.cos(w * t), speed * np.sin(w * t)]))

        super().__init__(action_level, episode_seconds=episode_seconds, reference=circle, **kwargs)


class QuadHoverEnv(PlanarHoverEnv):
    """Hover the 3D quadrotor (13 states, Crazyflie parameters) at the origin.

    **Actions** ``Box(-1, 1)``: ``"motors"`` four rotor thrusts (as the planar env, 100 Hz);
    ``"attitude"`` ``[F, roll, pitch, yaw]`` setpoints (``F_hover + a0 * spread``, ``+-0.5 rad``,
    ``+-0.5 rad``, ``+-pi``) for the 500 Hz attitude loop, policy at 50 Hz; ``"waypoint"`` ``[x, y, z]``
    (``+-1 m``) for the cascade, policy at 10 Hz.
    **Observation** the 12-D error state ``[p, v, r, w] / x_max`` (r: rotation vector, rad; world-frame p, v;
    body rates w). Reward, termination and truncation as in :class:`PlanarHoverEnv`.
    """

    def _make_task(self, action_level, **kwargs):
        return QuadTask(1, action_level, **kwargs)

    def reset(self, *, seed=None, options=None):
        obs, info = super().reset(seed=seed, options=options)
        self._quad_fast = _QuadFastPath(self.task) if self.level is ActionLevel.MOTORS else None
        self._qstate = self.x[0].tolist()
        return obs, info

    def step(self, action):
        if self.x is None or self._quad_fast is None:
            return super().step(action)
        a = _check_action(action, self.action_space.shape)
        state, u, cost = self._quad_fast.step(self._qstate, a)
        self._qstate = state
        self.x = np.array([state])
        self.u = u
        self.steps += 1
        self.t = self.steps * self.task.dt
        reward = -cost - self.task.action_rate_penalty * float(np.sum((a - self.prev_action) ** 2))
        self.prev_action = a
        err = self._quad_fast.error(state)
        tilt = math.acos(min(max(1 - 2 * (state[7] ** 2 + state[8] ** 2), -1.0), 1.0))
        lim = self.task.position_limit
        terminated = not (max(abs(state[0]), abs(state[1]), abs(state[2])) <= lim and tilt <= math.pi / 2)
        if terminated:
            reward -= self.task.crash_penalty
        obs = np.asarray(err) / self.task.x_max
        if self.task.obs_noise_std > 0:
            obs = obs + self.task.obs_noise_std * self.np_random.standard_normal(12)
        obs = np.clip(obs, -OBS_BOUND, OBS_BOUND).astype(np.float32)
        return obs, float(reward), terminated, self.steps >= self.max_steps, {"cost": cost, "t": self.t}


def _quad_f(s, f1, f2, f3, f4, c):
    """The 3D rigid-body equations of :class:`hoverlab.models.Quadrotor` in plain floats."""
    m, ixx, iyy, izz, a, kt, g, fx, fy, fz = c
    px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = s
    thrust = f1 + f2 + f3 + f4
    tx, ty, tz = a * (-f1 - f2 + f3 + f4), a * (-f1 + f2 + f3 - f4), kt * (f1 - f2 + f3 - f4)
    acc = thrust / m
    return (vx, vy, vz,
            acc * 2 * (qx * qz + qw * qy) + fx / m,
            acc * 2 * (qy * qz - qw * qx) + fy / m,
            acc * (1 - 2 * (qx * qx + qy * qy)) - g + fz / m,
            -0.5 * (qx * wx + qy * wy + qz * wz), 0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy + qz * wx - qx * wz), 0.5 * (qw * wz + qx * wy - qy * wx),
            (tx - (izz - iyy) * wy * wz) / ixx, (ty - (ixx - izz) * wz * wx) / iyy, (tz - (iyy - ixx) * wx * wy) / izz)


def _rotvec(qw, qx, qy, qz):
    if qw < 0:
        qw, qx, qy, qz = -qw, -qx, -qy, -qz
    s = math.sqrt(qx * qx + qy * qy + qz * qz)
    k = 2 * math.atan2(s, qw) / s if s > 1e-8 else 2.0 + s * s / 3.0
    return qx * k, qy * k, qz * k


class _QuadFastPath:
    """Motor-level 3D hover step in plain floats for the single environment (checked against the
    batched task in the tests)."""

    def __init__(self, task):
        p = task.true
        self.c = (_first(p.mass), _first(p.ixx), _first(p.iyy), _first(p.izz), _first(p.arm) / math.sqrt(2),
                  _first(p.torque_per_thrust), _first(p.gravity), *(float(v) for v in task.f_ext[0]))
        self.gain, self.h, self.s = _first(task.motor), _first(task.u_hover_cmd), _first(task.u_scale)
        self.f_max_cmd, self.f_max = _first(task.nominal.rotor_thrust_max), float(np.max(task.model.u_max))
        self.q = np.diag(task.Q).tolist()
        self.r = float(task.R[0, 0])
        self.hov = _first(task.u_hover_true)
        self.dt = 1.0 / task.physics_hz
        self.n = task.substeps

    def error(self, s):
        rx, ry, rz = _rotvec(s[6], s[7], s[8], s[9])
        return (s[0], s[1], s[2], s[3], s[4], s[5], rx, ry, rz, s[10], s[11], s[12])

    def step(self, s, a):
        u = [min(max(self.gain * min(max(self.h + float(ai) * self.s, 0.0), self.f_max_cmd), 0.0), self.f_max)
             for ai in a]
        du2 = self.r * sum((ui - self.hov) ** 2 for ui in u)
        q = self.q

        def cost_rate(s):
            return sum(qi * e * e for qi, e in zip(q, self.error(s))) + du2

        dt, c = self.dt, self.c
        cost = 0.5 * cost_rate(s) * dt
        for k in range(self.n):
            k1 = _quad_f(s, *u, c)
            k2 = _quad_f([si + 0.5 * dt * ki for si, ki in zip(s, k1)], *u, c)
            k3 = _quad_f([si + 0.5 * dt * ki for si, ki in zip(s, k2)], *u, c)
            k4 = _quad_f([si + dt * ki for si, ki in zip(s, k3)], *u, c)
            s = [si + dt / 6.0 * (a1 + 2.0 * (a2 + a3) + a4) for si, a1, a2, a3, a4 in zip(s, k1, k2, k3, k4)]
            norm = math.sqrt(s[6] ** 2 + s[7] ** 2 + s[8] ** 2 + s[9] ** 2)
            s[6:10] = [v / norm for v in s[6:10]]
            cost += (0.5 if k == self.n - 1 else 1.0) * cost_rate(s) * dt
        return s, u, cost
