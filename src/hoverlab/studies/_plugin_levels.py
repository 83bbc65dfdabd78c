"""Lecture 1's claim, measured: where the policy plugs in (waypoint / attitude / motors) decides most of the
sim-to-real difficulty. The same hover and tracking tasks are flown by the baseline policy of each level,
first on the nominal model, then on the realistic vehicle of :mod:`hoverlab.studies._vehicle`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validate import HoverlabError, positive
from ..analysis import linearize
from ..control import PositionController, lqr
from ..models import Quadrotor, QuadrotorParams
from ..stack import flight_stack
from ._common import bryson_weights, claim, pyplot, save
from ._vehicle import FirmwareMotors, ImperfectState, RealisticVehicle

LEVELS = ("waypoint", "attitude", "motors")
#: the stack block each level replaces (the policy runs at that block's rate)
STACK_BLOCK = {"waypoint": "planner", "attitude": "position", "motors": "attitude"}
#: the rate each level's policy runs at (Hz): the environments' defaults
RATE_HZ = {"waypoint": 10.0, "attitude": 50.0, "motors": 100.0}
TASKS = ("hover", "track")
#: where the hover task starts, relative to the hover point [x, y, z] (m)
HOVER_START = (0.2, 0.2, -0.1)


@dataclass(frozen=True)
class PluginConfig:
    vehicles: int = 4  #: realistic vehicles (masses drawn from the seed)
    T: float = 4.0  #: flight time, s
    settle: float = 1.0  #: the error is measured after this time, s
    radius: float = 0.5  #: tracking circle radius, m
    period: float = 4.0  #: tracking circle period, s
    tasks: tuple = TASKS
    vehicle: RealisticVehicle = field(default_factory=RealisticVehicle)

    def __post_init__(self):
        positive("vehicles", self.vehicles)
        positive("T", self.T, unit="s")
        if not 0 <= self.settle < self.T:
            raise HoverlabError(f"settle must be in [0, T) s, got {self.settle}")
        if not self.tasks or set(self.tasks) - set(TASKS):
            raise HoverlabError(f"tasks must be some of {TASKS}, got {self.tasks}")


def _reference(task, cfg):
    w = 2 * np.pi / cfg.period

    def ref(t):
        if task == "hover":
            return np.zeros(3), np.zeros(3)
        return (np.array([cfg.radius * np.cos(w * t) - cfg.radius, cfg.radius * np.sin(w * t), 0.0]),
                np.array([-cfg.radius * w * np.sin(w * t), cfg.radius * w * np.cos(w * t), 0.0]))
    return ref


def _policy(level, nominal, ref):
    if level == "waypoint":
        return lambda t, x, wp: np.broadcast_to(ref(t)[0], x.shape[:-1] + (3,)).copy()
    if level == "attitude":
        pos = PositionController(nominal, rate_hz=RATE_HZ["attitude"])
        state = {}

        def attitude_policy(t, x, wp):
            bus = {"x": x, "x_hat": x, "waypoint": np.broadcast_to(ref(t)[0], x.shape[:-1] + (3,))}
            if state.get("shape") != x.shape:
                pos.reset(bus, None)
                state["shape"] = x.shape
            return pos.update(t, bus)["attitude_sp"]
        return attitude_policy
    Q, R = bryson_weights(nominal)
    K = lqr(*linearize(nominal, error_state=True), Q, R, dt=1.0 / RATE_HZ["motors"]).K
    x_eq, u_eq = nominal.equilibrium()

    def motor_policy(t, x, wp):
        p, v = ref(t)
        target = np.broadcast_to(x_eq, x.shape).copy()
        target[..., 0:3], target[..., 3:6] = p, v
        return u_eq - nominal.to_error_state(x, target) @ K.T
    return motor_policy


def _fly(level, task, cfg, realistic, mass, seed):
    nominal = Quadrotor(QuadrotorParams.crazyflie())
    plant = Quadrotor(nominal.params.replace(mass=mass)) if realistic else nominal
    ref = _reference(task, cfg)
    n = len(mass) if realistic else 1
    x0 = np.broadcast_to(nominal.equilibrium()[0], (n, 13)).copy()
    if task == "hover":
        x0[:, 0:3] = HOVER_START
    kw = {"estimator": ImperfectState(nominal, cfg.vehicle, rate_hz=500.0)} if realistic else {}
    loop = flight_stack(plant, nominal, policy=_policy(level, nominal, ref), policy_level=level,
                        rates={STACK_BLOCK[level]: RATE_HZ[level]}, max_tilt=None, **kw)
    if realistic:
        loop.blocks = [FirmwareMotors(plant, cfg.vehicle, rate_hz=b.rate_hz) if b.name == "actuator" else b
                       for b in loop.blocks]
    loop.divergence_bound = 1e6
    log = loop.run(x0, cfg.T, seed=seed)
    t, xs = log["x"]
    refs = np.array([ref(tk)[0] for tk in t])
    err = np.linalg.norm(xs[..., 0:3] - refs[:, None, :], axis=-1)
    late = t >= cfg.settle
    return float(np.sqrt(np.mean(err[late] ** 2))), float(np.mean(np.max(err, axis=0) > 1.0))


@dataclass(frozen=True)
class PluginResult:
    """``rms[task][level] = (nominal, realistic)`` RMS position error after ``settle`` (m);
    ``lost[task][level]`` = fraction of realistic vehicles more than 1 m off at some time."""

    seed: int
    rms: dict
    lost: dict

    def degradation(self, task: str, level: str) -> float:
        nom, real = self.rms[task][level]
        return real / nom

    def riskiest(self, task: str) -> str:
        return max(LEVELS, key=lambda lv: self.degradation(task, lv))

    def as_dict(self) -> dict:
        return {"seed": self.seed, "rms_m": self.rms, "lost": self.lost,
                "degradation": {task: {lv: self.degradation(task, lv) for lv in LEVELS} for task in self.rms},
                "riskiest": {task: self.riskiest(task) for task in self.rms}}

    def table(self) -> str:
        """A Markdown table (Vietnamese headers) of the RMS errors and their ratio."""
        rows = ["| nhiệm vụ | mức cắm | RMS danh nghĩa [mm] | RMS xe thực tế [mm] | tỉ lệ |", "|---|---|---|---|---|"]
        for task in self.rms:
            for lv in LEVELS:
                nom, real = self.rms[task][lv]
                rows.append(f"| {task} | {lv} | {1e3 * nom:.1f} | {1e3 * real:.1f} | ×{real / nom:.2f} |")
        return "\n".join(rows)

    def figure(self, path):
        plt = pyplot()
        tasks = list(self.rms)
        fig, axes = plt.subplots(1, len(tasks), figsize=(5.5 * len(tasks), 3.6), squeeze=False)
        for ax, task in zip(axes[0], tasks):
            idx = np.arange(len(LEVELS))
            nom = [1e3 * self.rms[task][lv][0] for lv in LEVELS]
            real = [1e3 * self.rms[task][lv][1] for lv in LEVELS]
            ax.bar(idx - 0.2, nom, 0.4, label="mô hình danh nghĩa")
            ax.bar(idx + 0.2, real, 0.4, label="xe thực tế")
            ax.set_xticks(idx, LEVELS)
            ax.set_xlabel("mức cắm policy (policy_level)")
            ax.set_ylabel("RMS sai lệch vị trí [mm]")
            ax.set_title(f"{task}: tỉ lệ thực tế / danh nghĩa lớn nhất ở mức {self.riskiest(task)}", fontsize=10)
            ax.legend(fontsize=7)
        return save(fig, path)

    def claims(self) -> list[dict]:
        parts = "; ".join(f"{task}: " + ", ".join(f"{lv} ×{self.degradation(task, lv):.2f}" for lv in LEVELS)
                          for task in self.rms)
        risky = {self.riskiest(task) for task in self.rms}
        return [claim(1, "Việc chọn “chỗ cắm” của policy thường quyết định phần lớn độ khó sim-to-real",
                      f"RMS position error realistic / nominal per plug-in level — {parts}",
                      "holds" if risky == {"motors"} else "partly",
                      "The motor-level policy faces the motor lag, PWM curve, battery sag and latency alone at "
                      "100 Hz; at the attitude and waypoint levels the firmware's 500 Hz attitude loop absorbs "
                      "them. What remains at every level is the trim error (mass, thrust curve): the motor-level LQR has "
                      "no integral action and keeps it; at the other two levels the position PID's integral removes "
                      "it only slowly (slowest position-loop pole at s = -1 1/s).")]


def plugin_levels(seed: int = 0, config: PluginConfig | None = None) -> PluginResult:
    """Fly every level on every task, nominal and realistic (``config.vehicles`` masses drawn from ``seed``)."""
    cfg = config or PluginConfig()
    rng = np.random.default_rng(seed)
    mass = cfg.vehicle.sample_mass(QuadrotorParams.crazyflie().mass, cfg.vehicles, rng)
    rms, lost = {}, {}
    for task in cfg.tasks:
        rms[task], lost[task] = {}, {}
        for lv in LEVELS:
            nom, _ = _fly(lv, task, cfg, False, mass, seed)
            real, gone = _fly(lv, task, cfg, True, mass, seed)
            rms[task][lv] = (nom, real)
            lost[task][lv] = gone
    return PluginResult(seed, rms, lost)
