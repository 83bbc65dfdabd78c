"""The full rigid-body quadrotor: 13 states with a unit quaternion, four rotors in X configuration."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._validate import positive
from . import _crazyflie as cf
from ..engine._physics import quadrotor_rhs
from ._base import Model, Signal, _check_hover, _params_or_default


@dataclass(frozen=True)
class QuadrotorParams:
    """A quadrotor in X configuration; body frame x forward, y left, z up (FLU), world frame z up.

    Rotor ``i`` sits at ``arm/sqrt(2) * (sx_i, sy_i)`` with ``sx = [+1, -1, -1, +1]``,
    ``sy = [-1, -1, +1, +1]`` (front-right, back-right, back-left, front-left, as Crazyflie's M1..M4)
    and makes drag torque ``+-torque_per_thrust * f_i`` about body z, with signs ``[+1, -1, +1, -1]``.
    Fields may be arrays of shape ``(N,)`` for a batch of vehicles.
    """

    mass: float = cf.MASS  #: kg
    ixx: float = cf.IXX  #: kg*m^2
    iyy: float = cf.IYY  #: kg*m^2
    izz: float = cf.IZZ  #: kg*m^2
    arm: float = cf.ARM  #: centre of mass to rotor axis, m
    torque_per_thrust: float = cf.TORQUE_PER_THRUST  #: rotor drag torque / thrust, m
    gravity: float = cf.GRAVITY  #: m/s^2
    rotor_thrust_max: float = cf.ROTOR_THRUST_MAX  #: per-rotor thrust limit, N (lower limit 0)

    def __post_init__(self):
        positive("mass", self.mass, unit="kg")
        for name in ("ixx", "iyy", "izz"):
            positive(name, getattr(self, name), unit="kg*m^2")
        positive("arm", self.arm, unit="m")
        positive("torque_per_thrust", self.torque_per_thrust, unit="m")
        positive("gravity", self.gravity, unit="m/s^2", allow_zero=True)
        positive("rotor_thrust_max", self.rotor_thrust_max, unit="N")

    @classmethod
    def crazyflie(cls) -> "QuadrotorParams":
        """Crazyflie 2.x (sources in ``hoverlab.models._crazyflie``)."""
        return cls()

    def replace(self, **changes) -> "QuadrotorParams":
        return replace(self, **changes)

    @property
    def hover_thrust(self):
        """Total thrust at hover, m*g, N."""
        return self.mass * self.gravity

    @property
    def hover_rotor_thrust(self):
        """Thrust of each rotor at hover, m*g/4, N."""
        return 0.25 * self.hover_thrust

    @property
    def max_roll_moment(self):
        """Largest roll (and pitch) moment, two rotors full and two off: 2 f_max arm/sqrt(2), N*m."""
        return np.sqrt(2) * self.arm * self.rotor_thrust_max

    @property
    def max_yaw_moment(self):
        """Largest yaw moment, 2 f_max * torque_per_thrust, N*m."""
        return 2 * self.rotor_thrust_max * self.torque_per_thrust

    @property
    def thrust_to_weight(self):
        return 4 * self.rotor_thrust_max / self.hover_thrust

    @property
    def mixer_matrix(self) -> np.ndarray:
        """``[F, tau_x, tau_y, tau_z] = mixer_matrix @ [f1, f2, f3, f4]`` (scalar parameters only)."""
        a = float(np.mean(self.arm)) / np.sqrt(2)
        k = float(np.mean(self.torque_per_thrust))
        return np.array([[1, 1, 1, 1], [-a, -a, a, a], [-a, a, a, -a], [k, -k, k, -k]], dtype=float)


class Quadrotor(Model):
    """Rigid-body quadrotor with 13 states.

    State ``[px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz]``: world position (m) and velocity (m/s),
    the unit quaternion body->world with the scalar first, and body angular rates (rad/s).
    Input: rotor thrusts ``[f1, f2, f3, f4]`` (N). ``f_ext`` is an external world-frame force (N).
    """

    name = "quadrotor"
    state = Signal(("px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz"),
                   ("m",) * 3 + ("m/s",) * 3 + ("1",) * 4 + ("rad/s",) * 3)
    input = Signal(("f1", "f2", "f3", "f4"), ("N",) * 4)
    velocity_mask = np.array([False] * 3 + [True] * 3 + [False] * 4 + [True] * 3)
    #: the 12-dimensional error state used for linearization and LQR: attitude as a rotation vector
    error_state = Signal(("px", "py", "pz", "vx", "vy", "vz", "rx", "ry", "rz", "wx", "wy", "wz"),
                         ("m",) * 3 + ("m/s",) * 3 + ("rad",) * 3 + ("rad/s",) * 3)

    def __init__(self, params: QuadrotorParams | None = None, **kwargs):
        self.params = _params_or_default(self.name, params, QuadrotorParams, kwargs)

    @property
    def u_min(self):
        return np.zeros(4)

    @property
    def u_max(self):
        return np.asarray(self.params.rotor_thrust_max, float)[..., None] * np.ones(4)

    @property
    def mixer_matrix(self) -> np.ndarray:
        return self.params.mixer_matrix

    def wrench(self, u):
        """``(F, tau_x, tau_y, tau_z)`` from rotor thrusts; each of shape ``u.shape[:-1]``."""
        p = self.params
        a = p.arm / np.sqrt(2)
        f1, f2, f3, f4 = u[..., 0], u[..., 1], u[..., 2], u[..., 3]
        return (f1 + f2 + f3 + f4, a * (-f1 - f2 + f3 + f4), a * (-f1 + f2 + f3 - f4),
                p.torque_per_thrust * (f1 - f2 + f3 - f4))

    def _derivatives(self, x, u, f_ext):
        p = self.params
        fx, fy, fz = (0.0, 0.0, 0.0) if f_ext is None else (f_ext[..., 0], f_ext[..., 1], f_ext[..., 2])
        return quadrotor_rhs(*(x[..., k] for k in range(3, 13)), *(u[..., k] for k in range(4)), fx, fy, fz,
                             p.mass, p.ixx, p.iyy, p.izz, p.arm, p.torque_per_thrust, p.gravity)

    def project(self, x):
        q = x[..., 6:10]
        x = x.copy()
        x[..., 6:10] = q / np.linalg.norm(q, axis=-1, keepdims=True)
        return x

    def equilibrium(self):
        _check_hover(self.params, "rotor")
        h = np.asarray(self.params.hover_rotor_thrust, float)
        x = np.zeros(h.shape + (13,))
        x[..., 6] = 1.0
        return x, h[..., None] * np.ones(4)

    # -- rotations and the error state -------------------------------------------------------
    def to_error_state(self, x, x_ref=None):
        """12-D error ``[p, v, r, w]`` with ``r`` the rotation vector of the attitude (rad).

        With ``x_ref`` the position, velocity and rates are differences and ``r`` is the rotation
        vector of ``q_ref^-1 q``.
        """
        x = np.asarray(x, float)
        q = x[..., 6:10]
        if x_ref is not None:
            x_ref = np.asarray(x_ref, float)
            q = quat_multiply(quat_conjugate(x_ref[..., 6:10]), q)
            x = x - x_ref
        r = quat_to_rotvec(q)
        return np.concatenate([x[..., 0:6], r, x[..., 10:13]], axis=-1)

    def from_error_state(self, e):
        """Inverse of :meth:`to_error_state` about the identity attitude."""
        e = np.asarray(e, float)
        return np.concatenate([e[..., 0:6], rotvec_to_quat(e[..., 6:9]), e[..., 9:12]], axis=-1)


def quat_multiply(a, b):
    """Hamilton product of scalar-first quaternions, batched."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                    aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_conjugate(q):
    q = np.asarray(q, float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_to_rotvec(q):
    """Rotation vector (axis * angle, rad) of a unit quaternion, taking the shorter rotation."""
    q = np.asarray(q, float)
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2 * np.arctan2(s, q[..., :1])
    # angle/s -> 2 as s -> 0; the series keeps small angles exact
    scale = np.where(s > 1e-8, angle / np.where(s > 1e-8, s, 1.0), 2.0 + s**2 / 3.0)
    return v * scale


def rotvec_to_quat(r):
    """Unit quaternion of a rotation vector (rad)."""
    r = np.asarray(r, float)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    scale = np.where(angle > 1e-8, np.sin(half) / np.where(angle > 1e-8, angle, 1.0), 0.5 - angle**2 / 48)
    return np.concatenate([np.cos(half), r * scale], axis=-1)


def quat_from_euler(roll, pitch, yaw):
    """Quaternion of Z-Y-X (yaw, pitch, roll) Euler angles in rad."""
    cr, sr = np.cos(0.5 * np.asarray(roll)), np.sin(0.5 * np.asarray(roll))
    cp, sp = np.cos(0.5 * np.asarray(pitch)), np.sin(0.5 * np.asarray(pitch))
    cy, sy = np.cos(0.5 * np.asarray(yaw)), np.sin(0.5 * np.asarray(yaw))
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                    cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=-1)


def quat_to_euler(q):
    """Z-Y-X Euler angles ``(roll, pitch, yaw)`` in rad of a unit quaternion."""
    w, x, y, z = np.moveaxis(np.asarray(q, float), -1, 0)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def quat_to_matrix(q):
    """Rotation matrix body->world, shape ``(..., 3, 3)``."""
    w, x, y, z = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)
