"""Lecture 4 demo: the damping sweep (under / critical / over), eigenvalues, and PID windup."""

from __future__ import annotations

import numpy as np

from ..analysis import classify, step_metrics, step_response
from ..control import PID
from ..models import DoubleIntegrator
from ..sim import simulate
from . import _seed
from ._common import Claim, LectureResult, Verdict, figure_path, pyplot, save

TITLE = "Ổn định & PD"
DT, T, KP = 0.01, 6.0, 9.0
CASES = [(1.5, "under"), (6.0, "critical"), (14.0, "over")]


def pd_run(kd, T=T):
    """The course's PD on the unit double integrator, stepped like the course (semi-implicit Euler)."""
    pid = PID(KP, 0.0, kd, dt=DT)
    return simulate(DoubleIntegrator(), [0.0, 0.0], pid.as_controller(1.0, measured=0, rate=1), T=T, dt=DT,
                    method="semi_implicit")


def closed_loop(kd):
    return np.array([[0.0, 1.0], [-KP, -kd]]), np.array([[0.0], [KP]])


def windup_run(anti_windup, u_max=2.0, T=12.0):
    pid = PID(KP, 4.0, 6.0, dt=DT, u_min=-u_max, u_max=u_max, anti_windup=anti_windup)
    return simulate(DoubleIntegrator(u_limit=u_max), [0.0, 0.0], pid.as_controller(1.0, measured=0, rate=1), T=T,
                    dt=DT)


def main(out_dir="hoverlab-out/lec04") -> LectureResult:
    plt = pyplot()
    res = LectureResult(4, TITLE)
    seed = _seed.lec4_sweep()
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
    # which damping settles fastest (2 %)?
    zetas = np.linspace(0.3, 2.0, 69)
    ts = [step_response(*closed_loop(2 * z * np.sqrt(KP))).metrics.settling_time for z in zetas]
    z_best = float(zetas[int(np.argmin(ts))])
    numbers["fastest_settling_zeta"] = z_best
    numbers["fastest_settling_s"] = float(min(ts))
    wind = {a: windup_run(a) for a in ("none", "clamp", "back_calculation")}
    numbers["windup_overshoot_pct"] = {a: step_metrics(tr.t, tr.state("p"), final=1.0).overshoot
                                       for a, tr in wind.items()}
    res.numbers = numbers
    u, c, o = numbers["under"], numbers["critical"], numbers["over"]
    res.claims = [
        Claim(4, "ζ < 1 (underdamped): vọt lố rồi lắc tắt dần",
              f"kd = 1.5 (ζ = {u['zeta']:.2f}): overshoot {u['overshoot_pct']:.1f} % (formula "
              f"{u['formula_overshoot_pct']:.1f} %), p(6 s) = {u['p_T']:.3f}", Verdict.HOLDS),
        Claim(4, "ζ = 1 (critical): về nhanh nhất không vọt lố",
              f"kd = 6 (ζ = 1): overshoot {c['overshoot_pct']:.2g} %, settles (2 %) in {c['settling_2pct_s']:.2f} s; "
              f"the fastest 2 % settling is at ζ ≈ {z_best:.2f} ({numbers['fastest_settling_s']:.2f} s)",
              Verdict.HOLDS,
              "True as worded: fastest among responses that never overshoot. Allowing a few percent of overshoot "
              f"(ζ ≈ {z_best:.2f}) settles sooner, which is why many tuning rules aim at ζ ≈ 0.7."),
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
              "overshoot with |u| <= 2: " + ", ".join(f"{a} {v:.0f} %" for a, v in
                                                       numbers["windup_overshoot_pct"].items()), Verdict.HOLDS,
              "Clamping stops the integral while the output is saturated; back-calculation bleeds it."),
    ]

    fig, ax = plt.subplots(figsize=(8, 4))
    for kd, name in CASES:
        tr = runs[name]
        m = exact[name].metrics
        line, = ax.plot(tr.t, tr.state("p"), label=f"{name}: kd = {kd:g}, ζ = {numbers[name]['zeta']:.2f}")
        if m.overshoot > 0.5:
            ax.plot(m.peak_time, m.peak, "v", color=line.get_color())
            ax.annotate(f"{m.overshoot:.0f} %", (m.peak_time, m.peak), textcoords="offset points", xytext=(5, 5))
        if m.settling_time < T:
            ax.axvline(m.settling_time, color=line.get_color(), ls=":", lw=1)
    ax.axhspan(0.98, 1.02, color="gray", alpha=0.15, label="dải ±2 %")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("p [m]")
    ax.set_title("PD trên double integrator, kp = 9 (ωn = 3 rad/s): vọt lố ▼, thời gian xác lập ┆")
    ax.legend(fontsize=8)
    res.figures.append(save(fig, figure_path(out_dir, "lec04_damping.png")))

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    kds = np.linspace(0, 16, 161)
    locus = np.array([np.linalg.eigvals(closed_loop(k)[0]) for k in kds])
    a1.plot(locus.real.ravel(), locus.imag.ravel(), ".", color="lightgray", ms=3, label="kd từ 0 đến 16")
    for kd, name in CASES:
        eig = np.linalg.eigvals(closed_loop(kd)[0])
        a1.plot(eig.real, eig.imag, "x", ms=10, mew=2, label=f"{name} (kd = {kd:g})")
    eig0 = np.linalg.eigvals(closed_loop(0.0)[0])
    a1.plot(eig0.real, eig0.imag, "o", mfc="none", ms=9, label="P thuần (kd = 0)")
    a1.axvline(0, color="k", lw=0.8)
    a1.set_xlabel("Re λ [1/s]")
    a1.set_ylabel("Im λ [rad/s]")
    a1.set_title("Eigenvalue trong mặt phẳng s")
    a1.legend(fontsize=7)
    a2.plot(zetas, ts)
    a2.axvline(1.0, color="C1", ls="--", label="ζ = 1")
    a2.axvline(z_best, color="C2", ls=":", label=f"nhanh nhất ζ ≈ {z_best:.2f}")
    a2.set_xlabel("ζ")
    a2.set_ylabel("thời gian xác lập 2 % [s]")
    a2.legend()
    a2.set_title("Xác lập theo ζ (ωn = 3 rad/s)")
    res.figures.append(save(fig, figure_path(out_dir, "lec04_splane.png")))

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
    for a, tr in wind.items():
        a1.plot(tr.t, tr.state("p"), label=a)
        a2.plot(tr.t[:-1], tr.input("F"), label=a)
    a1.axhline(1.0, color="k", lw=0.8)
    a1.set_xlabel("t [s]")
    a1.set_ylabel("p [m]")
    a1.set_title("PID (kp 9, ki 4, kd 6) với |u| ≤ 2")
    a1.legend()
    a2.set_xlabel("t [s]")
    a2.set_ylabel("u [N]")
    a2.set_title("Input bão hòa")
    res.figures.append(save(fig, figure_path(out_dir, "lec04_windup.png")))
    return res
