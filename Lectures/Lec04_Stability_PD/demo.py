"""Lecture 4 demo — stability and PD: the damping sweep, eigenvalues, integral action and windup,
gain and phase margins, and Lyapunov's direct method with a region of attraction.

Run it:  python Lectures/Lec04_Stability_PD/demo.py   (or: hoverlab lecture 4)

Only hoverlab's public API is used (plus SciPy and python-control for the textbook tools). Figures go
to ``figures/``.
"""

import pathlib

import control
import numpy as np
import scipy.linalg

from hoverlab.analysis import classify, step_metrics, step_response
from hoverlab.control import PID
from hoverlab.lectures import Claim, LectureResult, Verdict, format_result, pyplot, save_figure, seed_code
from hoverlab.models import DoubleIntegrator, Pendulum, PendulumParams
from hoverlab.sim import simulate

TITLE = "Ổn định & PD"
HERE = pathlib.Path(__file__).resolve().parent
DT, T, KP = 0.01, 6.0, 9.0  # s, s, 1/s^2 (unit mass: the gains are accelerations per metre)
CASES = [(1.5, "under"), (6.0, "critical"), (14.0, "over")]
WIND = 0.3  # m/s^2, the constant push of Lecture 3
#: the Lyapunov example: a pendulum held upright by a PD whose torque saturates at PEND.u_limit (N*m)
PEND = PendulumParams(mass=1.0, length=1.0, gravity=9.81, damping=0.0, u_limit=5.0)
PEND_KP, PEND_KD = 20.0, 6.0  # N*m/rad, N*m*s/rad
ROA_T = 12.0  # s, the region-of-attraction simulations: long enough that a longer one catches no more starts


def pd_run(kd, T=T):
    """The course's PD on the unit double integrator, stepped like the course (semi-implicit Euler)."""
    pid = PID(KP, 0.0, kd, dt=DT)
    return simulate(DoubleIntegrator(), [0.0, 0.0], pid.as_controller(1.0, measured=0, rate=1), T=T, dt=DT,
                    method="semi_implicit")


def closed_loop(kd, kp=KP):
    """(A, B) of p_ddot = kp (r - p) - kd v with state [p, v] and input r."""
    return np.array([[0.0, 1.0], [-kp, -kd]]), np.array([[0.0], [kp]])


def windup_run(anti_windup, u_max=2.0, T=12.0):
    """PID (kp 9, ki 4, kd 6) on the unit mass; |u| <= u_max (np.inf: no saturation)."""
    pid = PID(KP, 4.0, 6.0, dt=DT, u_min=-u_max, u_max=u_max, anti_windup=anti_windup)
    return simulate(DoubleIntegrator(u_limit=u_max), [0.0, 0.0], pid.as_controller(1.0, measured=0, rate=1), T=T,
                    dt=DT)


def tracking_run(ki, setpoint, T=12.0):
    """PD (ki = 0) or PID on the unit mass under the constant wind, tracking ``setpoint(t)`` (m)."""
    pid = PID(KP, ki, 6.0, dt=DT, anti_windup="none")
    return simulate(DoubleIntegrator(), [0.0, 0.0], pid.as_controller(setpoint, measured=0, rate=1), T=T, dt=DT,
                    f_ext=np.array([WIND]))


def pendulum_upright_pd(t, x):
    """Torque (N*m) holding the pendulum upright (theta = pi); the model clips it to |u| <= PEND.u_limit."""
    return -PEND_KP * (x[..., 0:1] - np.pi) - PEND_KD * x[..., 1:2]


def main(out_dir=HERE / "figures") -> LectureResult:
    plt = pyplot()
    res = LectureResult(4, TITLE)
    seed = seed_code.lec4_sweep()
    runs = {name: pd_run(kd) for kd, name in CASES}
    exact = {name: step_response(*closed_loop(kd)) for kd, name in CASES}
    numbers = {}
    for kd, name in CASES:
        p = runs[name].state("p")
        m_sim = step_metrics(runs[name].t, p, final=1.0)
        zeta = kd / (2 * np.sqrt(KP))
        numbers[name] = {"kd": kd, "zeta": zeta, "seed_print_overshoot": float(seed[name].max() - 1),
                         "p_T": float(p[-1]), "overshoot_pct": m_sim.overshoot,
                         "overshoot_exact_pct": exact[name].metrics.overshoot,
                         "settling_2pct_s": exact[name].metrics.settling_time,
                         "formula_overshoot_pct": float(100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)))
                         if zeta < 1 else 0.0,
                         "eigenvalues": [[z.real, z.imag] for z in np.linalg.eigvals(closed_loop(kd)[0])],
                         "class": classify(closed_loop(kd)[0]).value}
    numbers["matches_seed_code"] = float(max(np.max(np.abs(runs[n].x[1:, 0] - seed[n])) for _, n in CASES))

    # 1. which damping settles fastest (2 %)? A coarse grid, then a fine one from 0.76 up to its best point (0.8),
    # against the closed form: the fastest 2 % settling is where the first overshoot is exactly 2 %
    zetas = np.linspace(0.3, 2.0, 69)
    ts = [step_response(*closed_loop(2 * z * np.sqrt(KP))).metrics.settling_time for z in zetas]
    fine = np.linspace(0.76, 0.80, 21)
    ts_fine = [step_response(*closed_loop(2 * z * np.sqrt(KP))).metrics.settling_time for z in fine]
    z_best = float(fine[int(np.argmin(ts_fine))])
    numbers["fastest_settling_zeta_coarse"] = float(zetas[int(np.argmin(ts))])
    numbers["fastest_settling_zeta"] = z_best
    numbers["fastest_settling_zeta_formula"] = float(-np.log(0.02) / np.hypot(np.pi, np.log(0.02)))
    numbers["fastest_settling_s"] = float(min(ts_fine))
    # the optimum depends on the band: zeta = 0.7 overshoots the 2 % band (and settles later than critical
    # damping there); the same closed form with a 5 % band gives about 0.69
    at_07 = step_response(*closed_loop(2 * 0.7 * np.sqrt(KP))).metrics
    numbers["zeta_0.7_settling_2pct_s"] = at_07.settling_time
    numbers["zeta_0.7_overshoot_pct"] = at_07.overshoot
    numbers["fastest_settling_zeta_formula_5pct"] = float(-np.log(0.05) / np.hypot(np.pi, np.log(0.05)))

    # 2. integral action: wind rejection and ramp tracking
    wind = {a: windup_run(a) for a in ("none", "clamp", "back_calculation")}
    unsaturated = windup_run("none", u_max=np.inf)
    numbers["windup_overshoot_pct"] = {a: step_metrics(tr.t, tr.state("p"), final=1.0).overshoot
                                       for a, tr in wind.items()}
    numbers["unsaturated_overshoot_pct"] = step_metrics(unsaturated.t, unsaturated.state("p"), final=1.0).overshoot
    ramp_rate = 0.2  # m/s
    track = {"PD, bước": tracking_run(0.0, 1.0), "PID, bước": tracking_run(4.0, 1.0),
             "PD, dốc": tracking_run(0.0, lambda t: ramp_rate * t), "PID, dốc": tracking_run(4.0, lambda t: ramp_rate * t)}
    errors = {k: float((1.0 if "bước" in k else ramp_rate * tr.t[-1]) - tr.final[0]) for k, tr in track.items()}
    numbers["tracking_final_error_m"] = errors
    numbers["ramp_error_formula_pd_m"] = float((6.0 * ramp_rate - WIND) / KP)

    # 3. gain and phase margins of the PD loop (critical damping): L(s) = (kd s + kp) / s^2
    L = control.tf([6.0, KP], [1.0, 0.0, 0.0])
    gm, pm, wcg, wcp = control.margin(L)
    numbers["pd_gain_margin"] = float(gm)
    numbers["pd_phase_margin_deg"] = float(pm)
    numbers["pd_crossover_rad_s"] = float(wcp)
    numbers["pd_delay_margin_s"] = float(np.radians(pm) / wcp)

    # 4. Lyapunov's direct method: V = dx' P dx from the linearization, checked on the nonlinear loop
    pend = Pendulum(PEND)
    a21 = PEND.gravity / PEND.length - PEND_KP / (PEND.mass * PEND.length**2)
    A_pend = np.array([[0.0, 1.0], [a21, -PEND_KD / (PEND.mass * PEND.length**2)]])
    P = scipy.linalg.solve_continuous_lyapunov(A_pend.T, -np.eye(2))  # A'P + PA = -I
    th = np.linspace(-np.pi, np.pi, 121) + np.pi
    om = np.linspace(-8.0, 8.0, 121)
    TH, OM = np.meshgrid(th, om)
    grid = np.stack([TH.ravel(), OM.ravel()], axis=-1)
    dx = grid - [np.pi, 0.0]
    V = np.einsum("...i,ij,...j->...", dx, P, dx)

    def v_dot(d):
        """dV/dt = 2 dx' P f(x, u) on the nonlinear, saturated loop."""
        x = d + [np.pi, 0.0]
        u = np.clip(pendulum_upright_pd(0, x), -PEND.u_limit, PEND.u_limit)
        return 2 * np.einsum("...i,ij,...j->...", d, P, pend.f(x, u))

    # largest level c with Vdot < 0 on {0 < V < c}. The coarse simulation grid only bounds it from above
    # (its lowest point with Vdot >= 0), so the level sets below that bound are sampled finely: with
    # P = L L', V = |L' dx|^2, i.e. dx = L'^-1 r (cos a, sin a) has V = r^2; c is the last ring before the
    # first one with a point where Vdot >= 0
    bad = (v_dot(dx) >= 0) & (np.linalg.norm(dx, axis=-1) > 1e-9)
    c_grid = float(np.min(V[bad]))
    angles = np.linspace(0.0, 2 * np.pi, 1440, endpoint=False)
    radii = np.sqrt(c_grid) * np.linspace(0.0, 1.0, 501)[1:]
    rings = radii[:, None, None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    dx_fine = np.linalg.solve(np.linalg.cholesky(P).T, rings.reshape(-1, 2).T).T
    bad_fine = v_dot(dx_fine).reshape(len(radii), len(angles)) >= 0
    first_bad = int(np.argmax(bad_fine.any(axis=1))) if bad_fine.any() else len(radii)
    c_level = float(radii[first_bad - 1] ** 2) if first_bad > 0 else 0.0
    sim = simulate(pend, grid, pendulum_upright_pd, T=ROA_T, dt=0.01, method="rk4")
    end = sim.final
    caught = (np.abs(np.angle(np.exp(1j * (end[:, 0] - np.pi)))) < 0.05) & (np.abs(end[:, 1]) < 0.05)
    inside = V < c_level
    numbers["lyapunov_P"] = P.tolist()
    numbers["lyapunov_level_c"] = c_level
    numbers["lyapunov_level_c_grid"] = c_grid  # the simulation grid's upper bound (too large: Vdot >= 0 inside)
    numbers["roa_estimate_all_converge"] = bool(np.all(caught[inside]))
    numbers["roa_area_fraction_true"] = float(np.mean(caught))
    numbers["roa_area_fraction_lyapunov"] = float(np.mean(inside))
    res.numbers = numbers

    u_, c, o = numbers["under"], numbers["critical"], numbers["over"]
    res.claims = [
        Claim(4, "ζ < 1 (underdamped): vọt lố rồi lắc tắt dần",
              f"kd = 1.5 (ζ = {u_['zeta']:.2f}): overshoot {u_['overshoot_pct']:.1f} % (formula "
              f"{u_['formula_overshoot_pct']:.1f} %), p(6 s) = {u_['p_T']:.3f}", Verdict.HOLDS),
        Claim(4, "ζ = 1 (critical): về nhanh nhất không vọt lố",
              f"kd = 6 (ζ = 1): overshoot {c['overshoot_pct']:.2g} %, settles (2 %) in {c['settling_2pct_s']:.2f} s; "
              f"the fastest 2 % settling is at ζ ≈ {z_best:.3f} ({numbers['fastest_settling_s']:.2f} s; closed form "
              f"{numbers['fastest_settling_zeta_formula']:.3f})", Verdict.HOLDS,
              "True as worded: fastest among responses that never overshoot. Allowing 2 % of overshoot "
              f"(ζ ≈ {z_best:.2f}, where the first peak touches the 2 % band) settles sooner. The optimum depends "
              f"on the band: ζ = 0.7 overshoots by {numbers['zeta_0.7_overshoot_pct']:.1f} %, outside the 2 % band, "
              f"and settles in {numbers['zeta_0.7_settling_2pct_s']:.2f} s, later than critical damping; the "
              f"fastest for a 5 % band is ζ ≈ {numbers['fastest_settling_zeta_formula_5pct']:.3f} (closed form)."),
        Claim(4, "ζ > 1 (overdamped): về từ từ, chậm",
              f"kd = 14 (ζ = {o['zeta']:.2f}): the seed prints overshoot = {o['seed_print_overshoot']:+.3f}; "
              f"true overshoot 0 %, p(6 s) = {o['p_T']:.3f}, settles (2 %) in {o['settling_2pct_s']:.2f} s",
              Verdict.PARTLY,
              "The behaviour holds, but the printed 'overshoot' is tr.max() - 1, which is negative when the "
              "response has not arrived yet: it measures a shortfall at T = 6 s, not an overshoot. Use "
              "max(0, peak - final) and a horizon that lasts until the response has settled."),
        Claim(4, "Ổn định tiệm cận ⇔ mọi eigenvalue có phần thực âm",
              "; ".join(f"kd = {numbers[n]['kd']:g}: {numbers[n]['class']}" for _, n in CASES) +
              "; kd = 0: " + classify(closed_loop(0.0)[0]).value, Verdict.HOLDS),
        Claim(4, "Khâu I: khử lệch tĩnh, giá phải trả là windup",
              f"overshoot without saturation {numbers['unsaturated_overshoot_pct']:.0f} %; with |u| <= 2 N: " +
              ", ".join(f"{a} {v:.0f} %" for a, v in numbers["windup_overshoot_pct"].items()) +
              f"; error after 12 s under the wind: PD {errors['PD, bước']:+.4f} m, PID {errors['PID, bước']:+.4f} m",
              Verdict.HOLDS,
              "Clamping stops the integral while the output is saturated and the error pushes it further into "
              "saturation; back-calculation bleeds it by k_b (u_sat - u)."),
    ]

    # -- figure: damping sweep --------------------------------------------------------------
    fig, ax = plt.subplots(figsize=(8, 4))
    for kd, name in CASES:
        tr = runs[name]
        m = exact[name].metrics
        line, = ax.plot(tr.t, tr.state("p"), label=f"{name}: kd = {kd:g} 1/s, ζ = {numbers[name]['zeta']:.2f}")
        if m.overshoot > 0.5:
            ax.plot(m.peak_time, m.peak, "v", color=line.get_color(), label=f"đỉnh, độ quá điều chỉnh {m.overshoot:.0f} %")
        if m.settling_time < T:
            ax.axvline(m.settling_time, color=line.get_color(), ls=":", lw=1,
                       label=f"xác lập 2 % ({name}) {m.settling_time:.2f} s")
    ax.axhspan(0.98, 1.02, color="gray", alpha=0.15, label="dải ±2 %")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("vị trí p [m]")
    ax.set_title("PD trên double integrator (1 kg), bước 1 m, kp = 9 1/s² (ωn = 3 rad/s): đường = Euler bán ẩn "
                 "dt = 10 ms;\nđỉnh và vạch xác lập 2 % = đáp ứng bước chính xác (step_response)", fontsize=9)
    ax.legend(fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec04_damping.png"))

    # -- figure: eigenvalues and settling time against zeta ------------------------------------
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    kds = np.linspace(0, 16, 161)
    locus = np.array([np.linalg.eigvals(closed_loop(k)[0]) for k in kds])
    a1.plot(locus.real.ravel(), locus.imag.ravel(), ".", color="lightgray", ms=3, label="kd từ 0 đến 16 1/s")
    for kd, name in CASES:
        eig = np.linalg.eigvals(closed_loop(kd)[0])
        a1.plot(eig.real, eig.imag, "x", ms=10, mew=2, label=f"{name} (kd = {kd:g} 1/s)")
    eig0 = np.linalg.eigvals(closed_loop(0.0)[0])
    a1.plot(eig0.real, eig0.imag, "o", mfc="none", ms=9, label="P thuần (kd = 0)")
    a1.axvline(0, color="k", lw=0.8, label="trục ảo")
    a1.set_xlabel("Re λ [1/s]")
    a1.set_ylabel("Im λ [rad/s]")
    a1.set_title("Trị riêng vòng kín trong mặt phẳng phức (kp = 9 1/s²)")
    a1.legend(fontsize=7)
    a2.plot(zetas, ts, label="lưới thô (bước 0.025)")
    a2.plot(fine, ts_fine, label="lưới mịn (bước 0.002)")
    a2.axvline(1.0, color="C1", ls="--", label="ζ = 1")
    a2.axvline(z_best, color="C2", ls=":", label=f"nhanh nhất ζ ≈ {z_best:.3f}")
    a2.set_xlabel("hệ số tắt dần ζ [–]")
    a2.set_ylabel("thời gian xác lập 2 % [s]")
    a2.legend(fontsize=7)
    a2.set_title("Xác lập theo ζ (ωn = 3 rad/s, đáp ứng bước chính xác)")
    res.figures.append(save_figure(fig, out_dir, "lec04_splane.png"))

    # -- figure: windup with the unsaturated baseline ----------------------------------------
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
    a1.plot(unsaturated.t, unsaturated.state("p"), "k--", lw=1, label="không bão hòa (|u| tùy ý)")
    a2.plot(unsaturated.t[:-1], unsaturated.input("F"), "k--", lw=1, label="không bão hòa (|u| tùy ý)")
    for a, tr in wind.items():
        a1.plot(tr.t, tr.state("p"), label=f"|u| ≤ 2 N, anti-windup: {a}")
        a2.plot(tr.t[:-1], tr.input("F"), label=f"|u| ≤ 2 N, anti-windup: {a}")
    a1.axhline(1.0, color="k", lw=0.8, label="đích 1 m")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("vị trí p [m]")
    a1.set_title("PID (kp 9, ki 4, kd 6) trên khối 1 kg, bước 1 m")
    a1.legend(fontsize=7)
    a2.set_ylim(-3, 10)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("lực u [N]")
    a2.set_title("Input: bão hòa ở ±2 N (baseline không bão hòa: đỉnh 9 N ở t = 0)")
    a2.legend(fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec04_windup.png"))

    # -- figure: integral action, step and ramp under the wind ---------------------------------
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
    for k in ("PD, bước", "PID, bước"):
        a1.plot(track[k].t, track[k].state("p"), label=f"{k}: sai số cuối {errors[k] * 1000:+.1f} mm")
    a1.axhline(1.0, color="k", lw=0.8, label="đích 1 m")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("vị trí p [m]")
    a1.set_title("Bước 1 m dưới gió 0.3 m/s² (kp 9, kd 6; PID: ki 4): chỉ PID hết sai số xác lập")
    a1.legend(fontsize=7)
    for k in ("PD, dốc", "PID, dốc"):
        tr = track[k]
        a2.plot(tr.t, ramp_rate * tr.t - tr.state("p"), label=f"{k}: sai số cuối {errors[k] * 1000:+.1f} mm")
    a2.axhline(numbers["ramp_error_formula_pd_m"], color="C0", ls=":", label="công thức PD: (kd·a − w)/kp")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("sai số r(t) − p [m]")
    a2.set_title(f"Bám dốc r = {ramp_rate:g}·t m dưới gió (kp 9, kd 6; PID: ki 4)")
    a2.legend(fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec04_integral.png"))

    # -- figure: Bode plot with the margins ----------------------------------------------------
    w = np.logspace(-1, 2, 400)
    mag, phase, _ = control.frequency_response(L, w)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a1.semilogx(w, 20 * np.log10(mag), label="|L(jω)|, L = (kd s + kp)/s²")
    a1.axhline(0, color="k", lw=0.8, label="0 dB")
    a1.axvline(wcp, color="C3", ls=":", label=f"ω cắt = {wcp:.2f} rad/s")
    a1.set_ylabel("biên độ [dB]")
    a1.legend(fontsize=7)
    delay_ms = numbers["pd_delay_margin_s"] * 1000
    a1.set_title(f"PD kp 9, kd 6: dự trữ pha {pm:.1f}°, dự trữ biên độ ∞, trễ chịu được {delay_ms:.0f} ms")
    a2.semilogx(w, np.degrees(phase), label="∠L(jω)")
    a2.axhline(-180, color="k", lw=0.8, label="−180°")
    a2.axvline(wcp, color="C3", ls=":", label="ω cắt")
    a2.set_xlabel("tần số ω [rad/s]")
    a2.set_ylabel("pha [°]")
    a2.legend(fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec04_margins.png"))

    # -- figure: region of attraction and the Lyapunov estimate --------------------------------
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.contourf(TH, OM, caught.reshape(TH.shape).astype(float), levels=[-0.5, 0.5, 1.5], colors=["#f6d3d3", "#d3ecd3"])
    ax.contour(TH, OM, V.reshape(TH.shape), levels=[c_level], colors="C0", linewidths=2)
    ax.plot([], [], "s", color="#d3ecd3", label=f"mô phỏng {ROA_T:g} s: về thẳng đứng (miền hút thật)")
    ax.plot([], [], "s", color="#f6d3d3", label=f"mô phỏng {ROA_T:g} s: không về")
    ax.plot([], [], "-", color="C0", lw=2, label=f"ước lượng Lyapunov V(x) = {c_level:.2f}")
    ax.plot(np.pi, 0, "k*", ms=10, label="cân bằng θ = π (thẳng đứng)")
    ax.set_xlabel("góc θ [rad]")
    ax.set_ylabel("tốc độ góc ω [rad/s]")
    ax.set_title(f"Con lắc ngược, PD (kp {PEND_KP:g} N·m/rad, kd {PEND_KD:g} N·m·s/rad), |u| ≤ {PEND.u_limit:g} N·m",
                 fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    res.figures.append(save_figure(fig, out_dir, "lec04_lyapunov.png"))
    return res


if __name__ == "__main__":
    print(format_result(main()))
