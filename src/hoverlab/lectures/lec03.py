"""Lecture 3 demo: open loop vs P control under a constant wind, the P-only oscillation and its offset."""

from __future__ import annotations

import numpy as np

from ..analysis import StabilityClass, classify
from ..control import PID
from ..models import DoubleIntegrator
from ..sim import simulate
from . import _seed
from ._common import Claim, LectureResult, Verdict, figure_path, pyplot, save

TITLE = "Feedback control — vì sao cần vòng kín"
DT, T, WIND, TARGET, KP = 0.01, 8.0, 0.3, 1.0, 4.0


def run(controller, method="semi_implicit", T=T):
    """The course's 1-D plant (unit mass, wind as a 0.3 m/s^2 push) through hoverlab's simulator."""
    model = DoubleIntegrator(mass=1.0)
    ctrl = (lambda t, x: np.zeros(1)) if controller is None else controller
    return simulate(model, [0.0, 0.0], ctrl, T=T, dt=DT, method=method, f_ext=np.array([WIND]))


def p_controller(kp=KP, kd=0.0, ki=0.0):
    return PID(kp, ki, kd, dt=DT, anti_windup="none").as_controller(TARGET, measured=0, rate=1)


def main(out_dir="hoverlab-out/lec03") -> LectureResult:
    plt = pyplot()
    res = LectureResult(3, TITLE)
    seed = _seed.lec3_sim()
    open_loop = run(None)
    p_only = run(p_controller())
    p = p_only.state("p")
    center, amplitude = TARGET + WIND / KP, 0.5 * (p.max() - p.min())
    res.numbers = {
        "openloop_final_m": open_loop.final[0], "openloop_formula_m": 0.5 * WIND * T**2,
        "p_final_m": p_only.final[0], "p_center_m": 0.5 * (p.max() + p.min()), "p_center_theory_m": center,
        "p_amplitude_m": amplitude, "matches_seed_code": float(max(np.max(np.abs(open_loop.x[1:, 0] - seed["openloop"])),
                                                                  np.max(np.abs(p[1:] - seed["pctrl"])))),
        "closed_loop_class_P": classify(np.array([[0, 1], [-KP, 0]])).value,
    }
    # the undamped oscillation is where integrators differ: energy kept, grown, or bled away
    amp = {}
    for method in ("semi_implicit", "euler", "rk4"):
        pm = run(p_controller(), method=method, T=40.0).state("p") - center
        amp[method] = float(np.max(np.abs(pm[-400:])) / np.max(np.abs(pm[:400])))
    res.numbers["amplitude_ratio_after_40s"] = amp
    pd = run(p_controller(kd=2 * np.sqrt(KP)), T=20.0)
    pid = run(p_controller(kd=2 * np.sqrt(KP), ki=2.0), T=20.0)
    res.numbers["pd_final_m"], res.numbers["pid_final_m"] = pd.final[0], pid.final[0]
    res.claims = [
        Claim(3, "open-loop cuối: trôi vô hạn theo gió", f"p(8 s) = {open_loop.final[0]:.3f} m, growing as "
              f"w t²/2 ({res.numbers['openloop_formula_m']:.2f} m)", Verdict.HOLDS,
              "The push integrates twice; nothing pushes back."),
        Claim(3, "P-control cuối: dao động quanh ~1.075 (lệch tĩnh + lắc)",
              f"printed p(8 s) = {p_only.final[0]:.3f} m; the oscillation is centred at "
              f"{res.numbers['p_center_m']:.4f} m (theory r + w/kp = {center:.3f}) with amplitude {amplitude:.3f} m",
              Verdict.PARTLY,
              "The centre 1.075 is right, but the printed number is not it: an undamped oscillation has no final "
              "value, and p(8 s) is wherever the phase is at t = 8 s (between 0 and 2.15). Print the mean over a "
              "period, or add damping (PD: p -> 1.075; PID: p -> 1.000)."),
        Claim(3, "P thuần: dao động không tắt (robot lắc quanh đích mãi mãi)",
              f"amplitude after 40 s / initial: semi-implicit {amp['semi_implicit']:.3f}, Euler {amp['euler']:.2f}, "
              f"RK4 {amp['rk4']:.3f}; eigenvalues ±j·2 ({res.numbers['closed_loop_class_P']})", Verdict.HOLDS,
              "True for the continuous loop (marginally stable). What a simulation shows depends on how it "
              "steps: the course's update is semi-implicit Euler, which keeps the energy exactly; forward Euler "
              "makes the swing grow; RK4 integrates the plant accurately with the input held for 10 ms, as a "
              "digital controller does, and that hold (half a sample of delay) also makes it grow."),
        Claim(3, "Lệch tĩnh dưới nhiễu hằng — P không khử được",
              f"PD settles at {pd.final[0]:.4f} m (offset {pd.final[0] - TARGET:+.4f} = w/kp), PID at "
              f"{pid.final[0]:.4f} m", Verdict.HOLDS, "Only an integral term can supply the force the wind takes away."),
    ]
    assert classify(np.array([[0, 1], [-KP, 0]])) is StabilityClass.MARGINALLY_STABLE

    fig, ax = plt.subplots(figsize=(8, 3.8))
    ax.plot(open_loop.t, open_loop.state("p"), label="open loop (u = 0)")
    ax.plot(p_only.t, p, label=f"P, kp = {KP:g}")
    ax.plot(pd.t, pd.state("p"), label="PD (kd = 2√kp)")
    ax.plot(pid.t, pid.state("p"), label="PID (ki = 2)")
    ax.axhline(TARGET, color="k", lw=0.8, ls="--")
    ax.set_ylim(-0.5, 3.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("p [m]")
    ax.set_title("Open loop trôi theo gió; P dao động; PD lệch tĩnh w/kp; PID về đích")
    ax.legend(loc="upper right")
    res.figures.append(save(fig, figure_path(out_dir, "lec03_openloop_vs_p.png")))

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
    a1.plot(p_only.t, p, label="P thuần")
    a1.axhline(center, color="C3", ls="--", label=f"tâm r + w/kp = {center:.3f}")
    a1.axhline(TARGET, color="k", lw=0.8, label="đích r = 1")
    a1.plot([T], [p_only.final[0]], "o", color="C1", label=f"giá trị in ra p(8 s) = {p_only.final[0]:.2f}")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("p [m]")
    a1.legend(fontsize=7)
    a1.set_title("P thuần: dao động quanh 1.075, không dừng")
    for method, label in (("semi_implicit", "semi-implicit (như bài giảng)"), ("euler", "Euler"),
                          ("rk4", "RK4 + giữ u 10 ms (ZOH)")):
        tr = run(p_controller(), method=method, T=40.0)
        a2.plot(tr.t, tr.state("p"), label=label, lw=0.8)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("p [m]")
    a2.set_title("Cùng hệ, 3 bộ tích phân, 40 s")
    a2.legend(fontsize=7)
    res.figures.append(save(fig, figure_path(out_dir, "lec03_p_only.png")))
    return res
