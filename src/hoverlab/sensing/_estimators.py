"""State estimators: the identity (perfect sensing), a Kalman filter, a complementary filter."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .._block import Block
from .._validate import HoverlabError, as_array, describe, positive, scalar
from ..models import linearize
from ..models import PlanarQuadrotor, Quadrotor, quat_multiply, quat_to_rotvec, rotvec_to_quat
from ..sim import c2d


def _rate(rate_hz):
    return scalar("rate_hz", rate_hz, unit="Hz", low=0.0, low_open=True)


def _quadrotor(cls_name, model):
    if not isinstance(model, (PlanarQuadrotor, Quadrotor)):
        raise HoverlabError(f"{cls_name} needs a planar or 3D quadrotor model, got "
                            f"{getattr(model, 'name', None) or describe(model)}", "model")


def _broadcast(name, value, size, what):
    arr = as_array(name, value, what=what)
    try:
        return np.broadcast_to(arr, (size,))
    except ValueError:
        raise HoverlabError(f"{name} must be one number or {size} numbers{what}, got shape {arr.shape}", name) from None


def _state_outputs(model):
    return {"x_hat": (model.state.names, model.state.units)}


class PerfectEstimator(Block):
    """``x_hat = x``: with perfect sensing the estimator is the identity."""

    name = "estimator"

    def __init__(self, model, rate_hz: float = 500.0):
        if not hasattr(model, "state"):
            raise HoverlabError(f"model must be a hoverlab model, got {describe(model)}", "model")
        self.rate_hz = _rate(rate_hz)
        self.outputs = _state_outputs(model)

    def reset(self, bus, rng):
        return {"x_hat": bus["x"].copy()}

    def update(self, t, bus):
        return {"x_hat": bus["x"].copy()}


class KalmanFilter(Block):
    """Linear Kalman filter on the hover linearization, fed by motion capture and the gyro.

    The model is the ZOH discretization at ``rate_hz`` of ``linearize(model)`` (the 12-D error state
    for the 3D quadrotor); the input is the rotor thrust on the bus minus hover. ``process_std``
    (per state, in the state's unit per sqrt(s)) and the sensors' noise set the weights. With
    ``steady_state=True`` the gain is the DARE solution; otherwise the covariance is propagated.
    Measurement latency is not compensated.
    """

    name = "estimator"

    def __init__(self, model, rate_hz: float = 500.0, process_std=None, pose_std=1e-3, gyro_std=1e-2,
                 steady_state: bool = True, x0_std: float = 0.1):
        _quadrotor("KalmanFilter", model)
        self.model = model
        self.rate_hz = _rate(rate_hz)
        self.outputs = _state_outputs(model)
        self.three_d = isinstance(model, Quadrotor)
        x_eq, self.u_eq = model.equilibrium()
        A, B = linearize(model, x_eq, self.u_eq, error_state=self.three_d)
        n = A.shape[0]
        dt = 1.0 / rate_hz
        self.Ad, self.Bd = c2d(A, B, dt)
        if self.three_d:
            idx_pose, idx_gyro = [0, 1, 2, 6, 7, 8], [9, 10, 11]
        else:
            idx_pose, idx_gyro = [0, 1, 2], [5]
        self.idx_pose, self.idx_gyro = idx_pose, idx_gyro
        self.H = np.eye(n)[idx_pose + idx_gyro]
        pose_std = _broadcast("pose_std", pose_std, len(idx_pose), " (m and rad)")
        gyro_std = _broadcast("gyro_std", gyro_std, len(idx_gyro), " (rad/s)")
        if np.any(pose_std <= 0) or np.any(gyro_std <= 0):
            raise HoverlabError("pose_std and gyro_std must be > 0 (a Kalman filter cannot trust a sensor "
                                "infinitely); use PerfectEstimator for perfect sensing")
        self.Rv = np.diag(np.concatenate([pose_std, gyro_std]) ** 2)
        q = np.full(n, 0.5) if process_std is None else _broadcast("process_std", process_std, n, " (per state)")
        if np.any(q < 0):
            raise HoverlabError(f"process_std must be >= 0, got {process_std}")
        self.Qw = np.diag(q**2 * dt)
        self.steady_state = steady_state
        if steady_state:
            P = scipy.linalg.solve_discrete_are(self.Ad.T, self.H.T, self.Qw, self.Rv)
            self.L = P @ self.H.T @ np.linalg.inv(self.H @ P @ self.H.T + self.Rv)
        self.x0_std = positive("x0_std", x0_std)
        if not isinstance(steady_state, (bool, np.bool_)):
            raise HoverlabError(f"steady_state must be True or False, got {describe(steady_state)}", "steady_state")

    def _to_error(self, x):
        return self.model.to_error_state(x) if self.three_d else x

    def _from_error(self, e):
        return self.model.from_error_state(e) if self.three_d else e

    def reset(self, bus, rng):
        self.e = self._to_error(bus["x"]).copy()  # start at the first true state (known take-off pose)
        self.P = np.eye(self.Ad.shape[0]) * self.x0_std**2
        self.stamps = (-1, -1)
        return {"x_hat": self._from_error(self.e)}

    def update(self, t, bus):
        du = bus["u"] - self.u_eq
        self.e = self.e @ self.Ad.T + du @ self.Bd.T
        if not self.steady_state:
            self.P = self.Ad @ self.P @ self.Ad.T + self.Qw
        stamps = (bus.get("pose_meas_stamp", -1), bus.get("gyro_stamp", -1))
        if "pose_meas" in bus and "gyro" in bus and stamps != self.stamps:
            self.stamps = stamps
            z = np.concatenate([bus["pose_meas"], bus["gyro"]], axis=-1)
            if self.steady_state:
                L = self.L
            else:
                S = self.H @ self.P @ self.H.T + self.Rv
                L = self.P @ self.H.T @ np.linalg.inv(S)
                self.P = (np.eye(len(self.P)) - L @ self.H) @ self.P
            self.e = self.e + (z - self.e @ self.H.T) @ L.T
        return {"x_hat": self._from_error(self.e)}


class ComplementaryFilter(Block):
    """Attitude from the gyro, pulled towards the motion-capture attitude with time constant ``tau`` (s);
    position from motion capture, velocity from its differences low-passed with ``velocity_tau`` (s).

    High frequencies come from the gyro (accurate short-term, drifts with its bias), low frequencies
    from the absolute measurement (noisy, but does not drift).
    """

    name = "estimator"

    def __init__(self, model, rate_hz: float = 500.0, tau: float = 0.2, velocity_tau: float = 0.03):
        _quadrotor("ComplementaryFilter", model)
        self.model = model
        self.rate_hz = _rate(rate_hz)
        self.tau = positive("tau", tau, unit="s")
        self.velocity_tau = positive("velocity_tau", velocity_tau, unit="s")
        self.three_d = isinstance(model, Quadrotor)
        if not (self.three_d or isinstance(model, PlanarQuadrotor)):
            raise HoverlabError(f"ComplementaryFilter needs a quadrotor model, got {model.name}")
        self.outputs = _state_outputs(model)

    def reset(self, bus, rng):
        self.x_hat = bus["x"].copy()
        self.prev_pos = None
        self.stamp = -1
        return {"x_hat": self.x_hat.copy()}

    def update(self, t, bus):
        dt = 1.0 / self.rate_hz
        k = dt / (self.tau + dt)
        x = self.x_hat
        gyro = bus.get("gyro")
        if self.three_d:
            if gyro is not None:
                x[..., 10:13] = gyro
                x[..., 6:10] = quat_multiply(x[..., 6:10], rotvec_to_quat(gyro * dt))
        elif gyro is not None:
            x[..., 5] = gyro[..., 0]
            x[..., 2] = x[..., 2] + gyro[..., 0] * dt
        pose = bus.get("pose_meas")
        if pose is not None:
            if self.three_d:
                q_meas = rotvec_to_quat(pose[..., 3:6])
                err = quat_to_rotvec(quat_multiply(np.asarray(x[..., 6:10]) * np.array([1, -1, -1, -1]), q_meas))
                x[..., 6:10] = quat_multiply(x[..., 6:10], rotvec_to_quat(k * err))
                pos_idx, vel_idx = slice(0, 3), slice(3, 6)
            else:
                x[..., 2] = x[..., 2] + k * (pose[..., 2] - x[..., 2])
                pos_idx, vel_idx = slice(0, 2), slice(3, 5)
            stamp = bus.get("pose_meas_stamp", -1)
            if stamp != self.stamp:
                pos = pose[..., 0:3] if self.three_d else pose[..., 0:2]
                if self.prev_pos is not None:
                    elapsed = max(t - self.prev_t, dt)
                    kv = elapsed / (self.velocity_tau + elapsed)
                    x[..., vel_idx] = x[..., vel_idx] + kv * ((pos - self.prev_pos) / elapsed - x[..., vel_idx])
                x[..., pos_idx] = pos
                self.prev_pos, self.prev_t, self.stamp = pos.copy(), t, stamp
        self.x_hat = x
        return {"x_hat": x.copy()}
