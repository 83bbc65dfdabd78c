"""Lecture 3 demo — open loop vs P control under a constant wind, the P-only oscillation and its offset.

Run it:  python Lectures/Lec03_Feedback/demo.py   (or: hoverlab lecture 3)

The plant is the course's: a unit mass on a line (``DoubleIntegrator``), the wind a constant push of
0.3 m/s², the controller hoverlab's ``PID``. Only hoverlab's public API is used.
"""

import pathlib

import numpy as np

from hoverlab.analysis import classify
from hoverlab.control import PID, lqr
from hoverlab.lectures import Claim, LectureResult, Verdict, format_result, pyplot, save_figure, seed_code
from hoverlab.models import DoubleIntegrator
from hoverlab.sim import simulate, step_matrix

TITLE = "Feedback control — vì sao cần vòng kín"
HERE = pathlib.Path(__file__).resolve().parent
DT, T, WIND, TARGET, KP = 0.01, 8.0, 0.3, 1.0, 4.0  # s, s, m/s^2, m, 1/s^2


def run(controller, method="semi_implicit", T=T):
    """The course's 1-D plant (unit mass, wind as a 0.3 m/s^2 push) through hoverlab's simulator."""
    model = DoubleIntegrator(mass=1.0)
    ctrl = (lambda t, x: np.zeros(1)) if controller is None else controller
    return simulate(model, [0.0, 0.0], ctrl, T=T, dt=DT, method=method, f_ext=np.array([WIND]))


def p_controller(kp=KP, kd=0.0, ki=0.0):
    """u = kp e + ki ∫e dt - kd v with e = TARGET - p (measured = state 0, rate = state 1)."""
    return PID(kp, ki, kd, dt=DT, anti_windup="none").as_controller(TARGET, measured=0, rate=1)


def main(out_dir=HERE / "figures") -> LectureResult:
    plt = pyplot()
    res = LectureResult(3, TITLE)
    seed = seed_code.lec3_sim()
    open_loop = run(None)
    p_only = run(p_controller())
    p = p_only.state("p")
    center, amplitude = TARGET + WIND / KP, 0.5 * (p.max() - p.min())
    A_cl = np.array([[0.0, 1.0], [-KP, 0.0]])
    res.numbers = {
        "openloop_final_m": open_loop.final[0], "openloop_formula_m": 0.5 * WIND * T**2,
        "p_final_m": p_only.final[0], "p_center_m": 0.5 * (p.max() + p.min()), "p_center_theory_m": center,
        "p_amplitude_m": amplitude, "matches_seed_code": float(max(np.max(np.abs(open_loop.x[1:, 0] - seed["openloop"])),
                                                                  np.max(np.abs(p[1:] - seed["pctrl"])))),
        "closed_loop_class_P": classify(A_cl).value,
    }
    # the undamped oscillation is where integrators differ: |eigenvalues| of one step of each method
    semi = step_matrix("semi_implicit", A_cl, DT, velocity_mask=[False, True])  # v first, then p with the new v
    euler = step_matrix("euler", A_cl, DT)
    res.numbers["step_eigenvalue_modulus"] = {"semi_implicit": float(np.max(np.abs(np.linalg.eigvals(semi)))),
                                              "euler": float(np.max(np.abs(np.linalg.eigvals(euler))))}
    res.numbers["semi_implicit_step_det"] = float(np.linalg.det(semi))
    amp = {}
    for method in ("semi_implicit", "euler", "rk4"):
        pm = run(p_controller(), method=method, T=40.0).state("p") - center
        amp[method] = float(np.max(np.abs(pm[-400:])) / np.max(np.abs(pm[:400])))
    res.numbers["amplitude_ratio_after_40s"] = amp
    # the 10 ms hold is a delay tau = dt/2: k_p p(t - tau) ~ k_p p - k_p tau v, a negative damping that grows the
    # swing as exp(sigma t), sigma = k_p tau/2, between the first and the last 4 s windows (36 s apart)
    sigma = KP * (DT / 2) / 2
    res.numbers["hold_delay_growth_rate_per_s"] = sigma
    res.numbers["hold_delay_growth_over_36s"] = float(np.exp(36.0 * sigma))
    res.numbers["openloop_minus_formula_m"] = open_loop.final[0] - 0.5 * WIND * T**2  # = w T dt/2 (first order)
    pd = run(p_controller(kd=2 * np.sqrt(KP)), T=20.0)
    pid = run(p_controller(kd=2 * np.sqrt(KP), ki=2.0), T=20.0)
    res.numbers["pd_final_m"], res.numbers["pid_final_m"] = pd.final[0], pid.final[0]
    # at rest k_p e + w = 0: the controller's push cancels the wind, so k_p e = -w
    res.numbers["pd_kp_times_error"] = KP * (TARGET - pd.final[0])
    # a cost with no velocity term (Q = diag(1, 0); R = rho > 0 still weighs the force; the text's ρ, not the
    # target r) is already damped: zeta = 1/sqrt(2) for every rho > 0
    A_open, B_open = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])  # p_ddot = u
    zeta = {}
    for rho in (1.0, 1e-4):
        k = lqr(A_open, B_open, np.diag([1.0, 0.0]), np.array([[rho]])).K[0]
        zeta[f"{rho:g}"] = float(k[1] / (2 * np.sqrt(k[0])))
        if rho == 1.0:
            res.numbers["position_only_lqr_K_r1"] = k.tolist()
    res.numbers["position_only_lqr_zeta"] = zeta
    res.claims = [
        Claim(3, "open-loop cuối: trôi vô hạn theo gió", f"p(8 s) = {open_loop.final[0]:.3f} m, growing as "
              f"w t²/2 ({res.numbers['openloop_formula_m']:.2f} m)", Verdict.HOLDS,
              "The push integrates twice; nothing pushes back."),
        Claim(3, "P-control cuối: dao động quanh ~1.075 (lệch tĩnh + lắc)",
              f"printed p(8 s) = {p_only.final[0]:.3f} m; the oscillation is centred at "
              f"{res.numbers['p_center_m']:.4f} m (theory r + w/kp = {center:.3f}) with amplitude {amplitude:.3f} m",
              Verdict.PARTLY,
              "The centre 1.075 is right, but the printed number is not it: an undamped oscillation has no final "
              f"value, and p(8 s) is wherever the phase is at t = 8 s (between {np.round(p.min(), 2) + 0.0:.2f} and "
              f"{p.max():.2f}). Print the mean over a period, or add damping (PD: p -> "
              f"{pd.final[0]:.3f}; PID: p -> {pid.final[0]:.3f})."),
        Claim(3, "P thuần: dao động không tắt (robot lắc quanh đích mãi mãi)",
              f"amplitude after 40 s / initial: semi-implicit {amp['semi_implicit']:.3f}, forward Euler {amp['euler']:.2f}, "
              f"RK4 {amp['rk4']:.2f}; eigenvalues ±j·2 ({res.numbers['closed_loop_class_P']})", Verdict.HOLDS,
              "True for the continuous loop (marginally stable). What a simulation shows depends on how it "
              "steps: the course's update is semi-implicit Euler, whose one-step matrix has determinant 1 and "
              "eigenvalues on the unit circle, so it keeps a slightly tilted quadratic energy exactly and the "
              "amplitude neither grows nor decays (it is not the true energy: that one wobbles by O(dt)); "
              "forward Euler multiplies the swing by sqrt(1 + kp dt²) per step; RK4 integrates the plant "
              "accurately with the input held for 10 ms, as a digital controller does, and that hold (half a "
              "sample of delay) also makes it grow."),
        Claim(3, "Steady-state error dưới nhiễu hằng — vì sao P không khử được?",
              f"PD settles at {pd.final[0]:.4f} m (offset {pd.final[0] - TARGET:+.4f} = w/kp), PID at "
              f"{pid.final[0]:.4f} m", Verdict.HOLDS,
              "Unless w is measured and cancelled directly (feedforward), only an integral term can supply the "
              "force that cancels the wind with no error left."),
    ]

    fig, ax = plt.subplots(figsize=(8, 3.8))
    ax.plot(open_loop.t, open_loop.state("p"), label="open loop (u = 0)")
    ax.plot(p_only.t, p, label=f"P, kp = {KP:g} 1/s²")
    ax.plot(pd.t, pd.state("p"), label="PD (kd = 2√kp = 4 1/s)")
    ax.plot(pid.t, pid.state("p"), label="PID (PD + ki = 2 1/s³)")
    ax.axhline(TARGET, color="k", lw=0.8, ls="--", label="đích r = 1 m")
    ax.set_ylim(-0.5, 3.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("vị trí p [m]")
    ax.set_title("Gió 0.3 m/s², khối lượng 1 kg, Euler bán ẩn dt = 10 ms: open loop trôi; P dao động; PD lệch w/kp; "
                 "PID về đích",
                 fontsize=8)
    ax.legend(loc="upper right", fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec03_openloop_vs_p.png"))

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
    a1.plot(p_only.t, p, label="P thuần")
    a1.axhline(center, color="C3", ls="--", label=f"tâm r + w/kp = {center:.3f} m")
    a1.axhline(TARGET, color="k", lw=0.8, label="đích r = 1 m")
    a1.plot([T], [p_only.final[0]], "o", color="C1", label=f"giá trị in ra p(8 s) = {p_only.final[0]:.2f} m")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("vị trí p [m]")
    a1.legend(fontsize=7)
    a1.set_title(f"P thuần: dao động quanh 1.075 m, không dừng\n(kp = {KP:g} 1/s², gió {WIND:g} m/s², "
                 "Euler bán ẩn dt = 10 ms)", fontsize=9)
    for method, label in (("semi_implicit", "Euler bán ẩn (như bản tóm tắt)"), ("euler", "Euler hiện"),
                          ("rk4", "RK4 + giữ u 10 ms (ZOH)")):
        tr = run(p_controller(), method=method, T=40.0)
        a2.plot(tr.t, tr.state("p"), label=label, lw=0.8)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("vị trí p [m]")
    a2.set_title("Cùng hệ P thuần, 3 bộ tích phân số, dt = 10 ms, 40 s")
    a2.legend(fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec03_p_only.png"))
    return res


if __name__ == "__main__":
    print(format_result(main()))
