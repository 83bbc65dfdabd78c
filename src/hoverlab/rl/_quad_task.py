"""The 3D quadrotor hover task: the planar task's structure with 13 states and four rotors."""

from __future__ import annotations

import numpy as np

from ..models import Quadrotor, QuadrotorParams
from ._task import OBS_BOUND, TILT_MAX, WAYPOINT_RANGE, ActionLevel, PlanarTask

#: Bryson maxima of the 12-D error state [p, v, r, w] (m, m/s, rad, rad/s)
X_MAX_3D = np.array([0.5] * 3 + [1.0] * 3 + [0.3, 0.3, 0.5] + [3.0] * 3)


class QuadTask(PlanarTask):
    """3D hover. Observation: the 12-D error state ``[p, v, r, w] / x_max``; actions: 4 rotor thrusts,
    ``[F, roll, pitch, yaw]`` setpoints, or an ``[x, y, z]`` waypoint."""

    nx = 13
    state_names = Quadrotor.state.names
    wind_dim = 3

    def _default_params(self):
        return QuadrotorParams.crazyflie()

    def _nominal_model(self):
        return Quadrotor(self.nominal)

    def _default_x_max(self):
        return X_MAX_3D.copy()

    def _true_params(self, scale):
        p, si = self.nominal, scale["inertia"]
        return p.replace(mass=p.mass * scale["mass"], ixx=p.ixx * si, iyy=p.iyy * si, izz=p.izz * si,
                         arm=p.arm * scale["arm"])

    @property
    def action_dim(self):
        return {ActionLevel.MOTORS: 4, ActionLevel.ATTITUDE: 4, ActionLevel.WAYPOINT: 3}[self.level]

    @property
    def obs_dim(self):
        return 12

    def target(self, t):
        ref = np.zeros((self.num, 13))
        ref[:, 6] = 1.0
        return ref

    def lift(self, e):
        e = np.asarray(e, float)
        return e if e.shape[-1] == 13 else self.nominal_model.from_error_state(e)

    def _error(self, x):
        return self.nominal_model.to_error_state(x, self.target(0.0))

    def observe(self, x, t, rng=None):
        obs = self._error(x) / self.x_max
        if self.obs_noise_std > 0 and rng is not None:
            obs = obs + self.obs_noise_std * rng.standard_normal(obs.shape)
        return np.clip(np.nan_to_num(obs, nan=0.0), -OBS_BOUND, OBS_BOUND).astype(np.float32)

    def cost_rate(self, x, u_true, t):
        err = self._error(x)
        du = u_true - self.u_hover_true[:, None]
        return np.einsum("ni,ij,nj->n", err, self.Q, err) + np.einsum("ni,ij,nj->n", du, self.R, du)

    def crashed(self, x, t):
        tilt = np.arccos(np.clip(1 - 2 * (x[:, 7] ** 2 + x[:, 8] ** 2), -1, 1))
        return (np.max(np.abs(x[:, 0:3]), axis=1) > self.position_limit) | (tilt > np.pi / 2) | \
            ~np.all(np.isfinite(x), axis=1)

    def setpoint(self, a, t):
        if self.level is ActionLevel.ATTITUDE:
            h_total = 4 * self.u_hover_cmd * (self.motor if self.trim == "true" else 1.0)
            spread = np.minimum(h_total, 4 * self.nominal.rotor_thrust_max - h_total)
            return np.stack([h_total + a[:, 0] * spread, a[:, 1] * TILT_MAX, a[:, 2] * TILT_MAX, a[:, 3] * np.pi],
                            axis=1)
        return a * WAYPOINT_RANGE
