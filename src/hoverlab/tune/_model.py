"""What the tuner computes, without any web code: the closed loop of the planar quadrotor for a set of
knobs, its exact linear step response and metrics, poles and a root locus, the actuator demand against the
motor limits, and a nonlinear simulation (integrator, dt, wind, initial tilt) for the animation.

Everything here goes through hoverlab's public API (``linearize``, ``lqr``/``bryson``, ``step_response``,
``step_metrics``, ``actuator_demand``, ``check_step_stability``, ``simulate``), so the numbers the page shows
are the numbers the library computes, and the errors it shows are the library's errors.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, fields, replace
from enum import Enum

import numpy as np

from .._validate import DivergenceError, HoverlabError, choice, positive
from ..analysis import StepMetrics, StepResponse, linearize, step_metrics, step_response
from ..control import ActuatorDemand, actuator_demand, bryson, lqr
from ..models import PlanarQuadrotor
from ..sim import Method, StepStability, Trajectory, check_step_stability, simulate


class ControllerKind(str, Enum):
    """``pid``: position PID (acceleration units) cascaded onto an attitude PD; ``lqr``: Bryson LQR."""

    PID = "pid"
    LQR = "lqr"


class StepAxis(str, Enum):
    Y = "y"
    Z = "z"


#: the range each knob may take in the tuner: (low, high, unit). The API's own checks come first
#: (``positive``, ``choice``, ``bryson``); these bounds keep one update small enough to stay interactive.
LIMITS: dict[str, tuple[float, float, str]] = {
    "kp": (0.0, 400.0, "1/s^2"),
    "kd": (0.0, 100.0, "1/s"),
    "ki": (0.0, 400.0, "1/s^3"),
    "pos_max": (1e-3, 100.0, "m"),
    "theta_max": (1e-3, math.pi / 2, "rad"),
    "vel_max": (1e-3, 100.0, "m/s"),
    "omega_max": (1e-3, 1000.0, "rad/s"),
    "u_scale": (1e-3, 1.0, "(fraction of the actuator headroom)"),
    "dt": (1e-4, 0.05, "s"),
    "wind_y": (-1.0, 1.0, "N"),
    "wind_z": (-1.0, 1.0, "N"),
    "tilt": (-1.5, 1.5, "rad"),
    "step": (-5.0, 5.0, "m"),
}


@dataclass(frozen=True)
class TuneParams:
    """The tuner's knobs (SI units). Invalid values raise :class:`hoverlab.HoverlabError` naming the knob."""

    controller: ControllerKind | str = ControllerKind.PID
    kp: float = 9.0  #: position gain of the PID, commanded acceleration per metre of error, 1/s^2
    kd: float = 3.0  #: velocity gain of the PID, 1/s
    ki: float = 0.0  #: integral gain of the PID, 1/s^3 (0: PD, no integrator state)
    pos_max: float = 0.5  #: Bryson maximum of y and z (LQR), m
    theta_max: float = 0.3  #: Bryson maximum of the pitch angle (LQR), rad
    vel_max: float = 1.0  #: Bryson maximum of vy and vz (LQR), m/s
    omega_max: float = 3.0  #: Bryson maximum of the pitch rate (LQR), rad/s
    u_scale: float = 1.0  #: Bryson maximum of [dF, M] as a fraction of the actuators' headroom at hover (LQR)
    dt: float = 0.005  #: step of the nonlinear simulation and of the controller, s
    integrator: Method | str = Method.RK4
    wind_y: float = 0.0  #: constant horizontal wind force, N
    wind_z: float = 0.0  #: constant vertical wind force, N
    tilt: float = 0.0  #: initial pitch angle of the nonlinear simulation, rad
    step: float = 1.0  #: size of the position step, m
    axis: StepAxis | str = StepAxis.Y  #: which position is stepped
    attitude_bandwidth: float = 25.0  #: natural frequency of the PID's inner attitude PD, rad/s
    attitude_damping: float = 0.7  #: damping ratio of the inner attitude PD

    def __post_init__(self):
        object.__setattr__(self, "controller", choice("controller", self.controller, ControllerKind))
        object.__setattr__(self, "integrator", choice("integrator", self.integrator, Method))
        object.__setattr__(self, "axis", choice("axis", self.axis, StepAxis))
        for name, (lo, hi, unit) in LIMITS.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise HoverlabError(f"{name} must be a number in {unit}, got {value!r}")
            value = float(value)
            object.__setattr__(self, name, value)
            if lo >= 0:
                positive(name, value, unit=unit, allow_zero=lo == 0)
            if not (np.isfinite(value) and lo <= value <= hi):
                raise HoverlabError(f"{name} must be in [{lo:g}, {hi:g}] {unit}, got {value!r}")
        if self.step == 0:
            raise HoverlabError("step must be a non-zero distance in m (the step response of a zero step is "
                                "undefined), got 0")
        positive("attitude_bandwidth", self.attitude_bandwidth, unit="rad/s")
        positive("attitude_damping", self.attitude_damping)

    def replace(self, **changes) -> "TuneParams":
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return {f.name: (v.value if isinstance(v := getattr(self, f.name), Enum) else v) for f in fields(self)}


def parse_value(name: str, text) -> float:
    """A number typed into the page: ``float(text)``, never evaluated as code. Unknown ``name`` or text that
    is not a finite number raises :class:`HoverlabError`."""
    if name not in LIMITS:
        raise HoverlabError(f"unknown knob {name!r}; expected one of {', '.join(LIMITS)}")
    s = str(text).strip()
    try:
        value = float(s)
    except ValueError:
        raise HoverlabError(f"{name} must be a number in {LIMITS[name][2]}, got {s!r}") from None
    if not math.isfinite(value):
        raise HoverlabError(f"{name} must be a finite number in {LIMITS[name][2]}, got {s!r}")
    return value


@dataclass(frozen=True)
class ClosedLoop:
    """Linearized closed loop about hover in wrench inputs ``u = [dF, M]`` (N, N*m).

    ``x_dot = A x + Br r`` with ``x = [y, z, theta, vy, vz, omega]`` (plus the PID's integral states
    ``[iy, iz]`` in m*s when ``ki > 0``) and ``r = [y_ref, z_ref]`` (m); the law is ``u = -K (x - x_ref)``.
    """

    A: np.ndarray
    Br: np.ndarray
    K: np.ndarray  #: 2 x n gain on the error state, [dF; M]
    state_names: tuple[str, ...]
    poles: np.ndarray  #: eigenvalues of A, 1/s


def _plant(model: PlanarQuadrotor):
    A, B = linearize(model)
    return A, B @ np.linalg.inv(model.mixer_matrix)  # B in [dF, M]


def _pid_gain(p: TuneParams, model: PlanarQuadrotor, kp: float, kd: float, ki: float) -> np.ndarray:
    """PID on both positions in acceleration units; y through the pitch command ``theta_cmd = -a_y / g``."""
    m, inertia, g = model.params.mass, model.params.inertia, model.params.gravity
    wa, za = p.attitude_bandwidth, p.attitude_damping
    kt = inertia * wa**2
    with_int = p.ki > 0
    n = 8 if with_int else 6
    K = np.zeros((2, n))
    # dF = m a_z,  a_z = -kp ez - kd vz + ki iz
    K[0, 1], K[0, 4] = m * kp, m * kd
    # M = I wa^2 (theta_cmd - theta) - 2 I za wa omega,  theta_cmd = -a_y / g
    K[1, 0], K[1, 2], K[1, 3], K[1, 5] = -kt * kp / g, kt, -kt * kd / g, 2 * inertia * za * wa
    if with_int:
        K[0, 7] = -m * ki
        K[1, 6] = kt * ki / g
    return K


def _lqr_gain(p: TuneParams, model: PlanarQuadrotor, A, B, r_factor: float = 1.0) -> np.ndarray:
    lo, hi = model.wrench_limits()
    headroom = np.minimum(-lo, hi)
    x_max = [p.pos_max, p.pos_max, p.theta_max, p.vel_max, p.vel_max, p.omega_max]
    Q, R = bryson(x_max, p.u_scale * headroom)
    return lqr(A, B, Q, R * r_factor).K


def _augment(A, B, K):
    """Closed loop of ``u = -K (x - x_ref)`` with integral states ``i_dot = r - p`` when K has 8 columns."""
    n = K.shape[1]
    Aa = np.zeros((n, n))
    Aa[:6, :6] = A
    Ba = np.zeros((n, 2))
    Ba[:6] = B
    if n == 8:
        Aa[6, 0] = Aa[7, 1] = -1.0
    Acl = Aa - Ba @ K
    Br = Ba @ K[:, :2]  # x_ref = [y_ref, z_ref, 0, ...]
    if n == 8:
        Br[6, 0] += 1.0
        Br[7, 1] += 1.0
    return Acl, Br


def closed_loop(p: TuneParams, model: PlanarQuadrotor | None = None) -> ClosedLoop:
    """The linear closed loop for the knobs ``p``."""
    model = model or PlanarQuadrotor()
    A, B = _plant(model)
    K = _pid_gain(p, model, p.kp, p.kd, p.ki) if p.controller is ControllerKind.PID else _lqr_gain(p, model, A, B)
    Acl, Br = _augment(A, B, K)
    names = ("y", "z", "theta", "vy", "vz", "omega") + (("iy", "iz") if K.shape[1] == 8 else ())
    return ClosedLoop(Acl, Br, K, names, np.linalg.eigvals(Acl))


@dataclass(frozen=True)
class RootLocus:
    """Closed-loop eigenvalues (1/s) as one factor sweeps: PID gains scaled together, or LQR's R scaled."""

    factors: np.ndarray  #: (steps,)
    eigenvalues: np.ndarray  #: (steps, n), 1/s
    label: str


def root_locus(p: TuneParams, model: PlanarQuadrotor | None = None, points: int | None = None) -> RootLocus:
    """PID: ``(kp, kd, ki)`` all scaled by 0.1 ... 10; LQR: ``R`` scaled by 1e-3 ... 1e3 (the symmetric root
    locus: cheap control at one end, expensive at the other)."""
    model = model or PlanarQuadrotor()
    A, B = _plant(model)
    if p.controller is ControllerKind.PID:
        factors = np.logspace(-1, 1, points or 41)
        gains = [_pid_gain(p, model, f * p.kp, f * p.kd, f * p.ki) for f in factors]
        label = "kp, kd, ki scaled together by 0.1 ... 10"
    else:
        factors = np.logspace(-3, 3, points or 13)
        gains = [_lqr_gain(p, model, A, B, f) for f in factors]
        label = "R scaled by 1e-3 ... 1e3 (symmetric root locus)"
    eig = np.array([np.sort_complex(np.linalg.eigvals(_augment(A, B, k)[0])) for k in gains])
    return RootLocus(factors, eig, label)


@dataclass
class TuneResult:
    """Everything the page shows for one set of knobs."""

    params: TuneParams
    loop: ClosedLoop
    linear: StepResponse  #: unit step of the stepped position, exact (ZOH), from ``step_response``
    demand: ActuatorDemand  #: worst-case [dF, M] over the initial error box (step, tilt) vs the wrench limits
    step_stability: StepStability | None  #: the integrator at dt on the linear closed loop
    sim: Trajectory | None = None  #: nonlinear run (None until :func:`simulate_nonlinear`, or if it failed)
    sim_metrics: StepMetrics | None = None
    rotor_command: np.ndarray | None = None  #: (K, 2) rotor thrusts asked for before clipping, N
    rotor_limit: float = 0.0  #: upper limit of each rotor, N
    warnings: list[str] = field(default_factory=list)
    error: str | None = None  #: why the nonlinear simulation could not run

    @property
    def metrics(self) -> StepMetrics:
        return self.linear.metrics

    def summary(self) -> dict:
        m = self.metrics
        return {"overshoot_pct": m.overshoot, "rise_time_s": m.rise_time, "settling_time_s": m.settling_time,
                "peak": m.peak, "peak_time_s": m.peak_time, "stable": bool(np.all(self.loop.poles.real < 0)),
                "demand_ratio": self.demand.ratio.tolist(), "warnings": list(self.warnings), "error": self.error}


def evaluate(p: TuneParams, model: PlanarQuadrotor | None = None) -> TuneResult:
    """The fast part of an update: closed loop, exact step response, actuator demand, step-size check."""
    model = model or PlanarQuadrotor()
    loop = closed_loop(p, model)
    j = 0 if p.axis is StepAxis.Y else 1
    linear = step_response(loop.A, loop.Br, input_index=j, output_index=j)
    x_box = np.zeros(loop.K.shape[1])
    x_box[j] = abs(p.step)
    x_box[2] = abs(p.tilt)
    lo, hi = model.wrench_limits()
    demand = actuator_demand(loop.K, x_box, 0.0, lo, hi, input_names=("dF (N)", "M (N*m)"), warn=False)
    msgs = []
    if not np.all(loop.poles.real < 0):
        msgs.append(f"the closed loop is unstable: largest real part of a pole {np.max(loop.poles.real):.4g} 1/s")
    if not demand.feasible:
        msgs.append("actuator limit: " + demand.message())
    stab = check_step_stability(loop.A, p.dt, p.integrator, warn=False)
    if stab is not None and not stab.stable:
        msgs.append(stab.message())
    return TuneResult(p, loop, linear, demand, stab, rotor_limit=float(model.params.rotor_thrust_max),
                      warnings=msgs)


def sim_horizon(result: TuneResult) -> float:
    """Length of the nonlinear run, s: twice the linear settling time, kept within [1, 5] s."""
    ts = result.metrics.settling_time
    return float(np.clip(2.0 * ts, 1.0, 5.0)) if np.isfinite(ts) else 2.0


def simulate_nonlinear(result: TuneResult, model: PlanarQuadrotor | None = None) -> TuneResult:
    """Run the gain on the nonlinear plant with the knobs' integrator, dt, wind and initial tilt; fills
    ``sim``, ``sim_metrics`` and ``rotor_command`` (or ``error`` with the library's message)."""
    p = result.params
    model = model or PlanarQuadrotor()
    K = result.loop.K
    n = K.shape[1]
    j = 0 if p.axis is StepAxis.Y else 1
    ref = np.zeros(6)
    ref[j] = p.step
    u_hover = model.equilibrium()[1]
    unmix = np.linalg.inv(model.mixer_matrix)
    integral = np.zeros(2)
    commands = []

    def control(t, x):
        e = np.zeros(n)
        e[:6] = x - ref
        if n == 8:
            e[6:] = integral
            integral[:] += -(x[:2] - ref[:2]) * p.dt  # i_dot = r - p, held with the input (ZOH)
        u = u_hover + unmix @ (-K @ e)
        commands.append(u)
        return u

    x0 = np.zeros(6)
    x0[2] = p.tilt
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the step-size check is reported by evaluate()
            traj = simulate(model, x0, control, T=sim_horizon(result), dt=p.dt, method=p.integrator,
                            f_ext=np.array([p.wind_y, p.wind_z]), divergence_bound=1e3, check_stability=False)
    except (DivergenceError, HoverlabError) as exc:
        result.error = str(exc)
        return result
    result.sim = traj
    result.rotor_command = np.array(commands[: len(traj.t) - 1])
    y = traj.x[:, j]
    try:
        result.sim_metrics = step_metrics(traj.t, y, final=None, reference=p.step, y0=0.0)
    except HoverlabError as exc:
        result.error = str(exc)
    peak = float(np.max(result.rotor_command))
    if peak > result.rotor_limit or float(np.min(result.rotor_command)) < 0:
        result.warnings.append(f"the motors saturate in the nonlinear run: a rotor is asked for "
                               f"{peak:.4g} N (limit {result.rotor_limit:.4g} N) or less than 0 N; the "
                               "simulation clips it")
    return result
