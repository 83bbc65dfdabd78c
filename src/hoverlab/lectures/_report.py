"""The tour's outputs: a claims table for the terminal and a self-contained HTML report.

The report is in English. The course module it checks is Vietnamese, so each claim's own words are quoted
in Vietnamese (marked ``lang="vi"``) and every lecture's title is given in English with the original beside it.

Figure captions: a figure may carry its own (``save(fig, path, caption=...)`` in the lecture demos returns a
path with a ``caption`` attribute); otherwise :data:`CAPTIONS` holds one per known figure file; a figure with
neither gets a caption made from its file name, so a new figure never breaks the report.
"""

from __future__ import annotations

import base64
import html
import os
import pathlib
import shutil
import textwrap

from ._common import LectureResult, Verdict

_MARK = {Verdict.HOLDS: "✔ holds", Verdict.PARTLY: "◐ partly", Verdict.FAILS: "✘ fails"}

#: English lecture titles (the lectures' own, Vietnamese, titles are shown beside them)
TITLES = {
    1: "What robotics is: the Sense–Think–Act stack",
    2: "Dynamics: writing ẋ = f(x, u)",
    3: "Feedback control: why close the loop",
    4: "Stability and PD control",
    5: "LQR: the optimal gain from the model",
}

#: caption of each figure the lecture demos write, keyed by file name
CAPTIONS = {
    "lec05_tour_roa.png": "Region of attraction, planar, sampled over initial tilt x lateral offset (the tour's "
                          "3 x 3 grid, 2.5 s flights): which starts saturated LQR, gain scheduling and MPC (rotor "
                          "limits and a tilt limit as constraints, terminal cost P) bring back to hover, and the "
                          "peak rotor command each asks for against the motor limit.",
    "lec05_tour_reality_gap.png": "Lab 1's reality gap: the exported Crazyflie LQR gain on the nominal model and on "
                                  "randomized realistic vehicles (motor lag, latency, PWM quantization and curve, "
                                  "battery sag, sensor noise and bias, mass +-10 %), and the retune that wins most "
                                  "of the loss back (the tour's reduced run: 2 vehicles, 1.5 s flights, a 2 x 2 "
                                  "retune grid; the lecture's table is the full study's).",
    "lec01_tour_plugin_levels.png": "The same hover flown with the policy plugged in at each of Lecture 1's three "
                                    "levels (waypoint, attitude, motors), on the nominal model and on realistic "
                                    "vehicles: how much each level degrades (the tour's reduced run: 2 vehicles, "
                                    "2 s flights; the lecture's table is the full study's).",
    "lec01_loop_rates.png": "Which block of the flight stack runs when (first 30 ms; plant at 1 kHz), and the "
                            "closed loop running for real: gusty wind, noisy motion capture, Kalman estimate "
                            "against the true position and the waypoints.",
    "lec01_plug_in_points.png": "The three places an RL policy can plug into the same stack (waypoints, "
                                "thrust + attitude setpoint, motor forces) and the final position error of each "
                                "after 5 s to (0.5, 0.3) m (nominal model, no wind, perfect sensing).",
    "lec01_sampled_attitude.png": "The attitude loop run slower: spectral radius of the sampled PD loop (exact ZOH "
                                  "model) against its rate, with what the stack did at each rate of the sweep; "
                                  "it flips where the radius exceeds 1.",
    "lec02_open_loop.png": "Open loop of the planar quadrotor (Euler, dt = 1 ms): motors off (free fall), exact "
                           "hover, and a 1 % thrust imbalance that flips the vehicle.",
    "lec02_filmstrip.png": "The 1 % imbalance as a film strip: one frame every 0.1 s (yellow = last).",
    "lec02_validity.png": "Where the linearization can be trusted: relative error of the linear model against "
                          "the nonlinear one under LQR, over initial tilt and lateral offset, and along the "
                          "tilt axis beside the pointwise error of the linear f and its vertical (1 − cos θ) and "
                          "horizontal (θ − sin θ) parts.",
    "lec03_openloop_vs_p.png": "A constant wind on a double integrator: open loop drifts away, P oscillates, PD "
                               "settles with a static offset w/kp, PID reaches the target.",
    "lec03_p_only.png": "P only: an undamped oscillation about r + w/kp = 1.075 m, so the printed p(8 s) is not "
                        "the centre; and the same system under three integrators for 40 s (semi-implicit "
                        "Euler keeps the amplitude, forward Euler grows it, RK4 with the input held for 10 ms grows "
                        "it too).",
    "lec04_damping.png": "PD on the double integrator, kp = 9 (ωn = 3 rad/s): underdamped, critically damped "
                         "and overdamped step responses with overshoot (▼) and 2 % settling time (┆).",
    "lec04_splane.png": "Closed-loop eigenvalues in the s-plane as kd goes from 0 to 16, and the 2 % settling "
                        "time against the damping ratio ζ (fastest where the first overshoot just touches the 2 % "
                        "band, below ζ = 1).",
    "lec04_windup.png": "Integrator windup: PID (kp 9, ki 4, kd 6) on a 1 kg mass, unsaturated (dashed) and with "
                        "|u| ≤ 2 N without anti-windup, with clamping and with back-calculation; right, the input.",
    "lec04_integral.png": "Integral action on a 1 kg mass under a constant wind w (kp 9, kd 6, PID with ki 4): after a "
                          "1 m step PD keeps the steady-state error −w/kp and PID removes it; on a ramp r = a·t PD "
                          "lags by (kd·a − w)/kp and PID tracks it.",
    "lec04_margins.png": "Bode plot of the PD loop L(s) = (kd s + kp)/s² (kp 9, kd 6): the gain crossover ωc, the "
                         "phase margin 180° + ∠L(jωc) and the delay it tolerates, PM/ωc; the phase stays above "
                         "−180° at every ω > 0, so the gain margin is infinite.",
    "lec04_lyapunov.png": "Inverted pendulum held upright by a PD whose torque saturates below mgl: the region of "
                          "attraction from 12 s simulations on a grid of starts, and the Lyapunov estimate (the "
                          "largest ellipse V = δxᵀPδx = c, P from the linearization, with V̇ < 0 inside except at the "
                          "upright) lying inside it.",
    "lec05_stiff.png": "The course's LQR loop (Euler, dt = 2 ms) blows up: |1 + λ dt| > 1 per step for the "
                       "stiff attitude mode. The corrected version (Radau with the continuous K, or a discrete "
                       "LQR at 500 Hz) returns to 0.",
    "lec05_lqr_response.png": "Bryson LQR on the planar quadrotor from x0 = [1, −0.5, 0, …]: nonlinear against "
                              "linear response, and the rotor thrusts (clipped at the motor limit f_max).",
    "lec05_tradeoff.png": "The Q/R trade-off: a larger R gives smoother but slower tracking, a smaller R reaches "
                          "the motor's moment limit.",
    "lec05_gain_heatmap.png": "How much of the motors each gain entry asks for: log10 of |K_ji|·x_max,i divided by "
                              "input j's headroom, the share of it that state i uses at its maximum (a row's sum is "
                              "the worst-case demand over |x| ≤ x_max), for the course's weights and for Bryson's.",
    "lec05_pole_placement.png": "Pole placement at −2 … −4.5 1/s against Bryson LQR on the linearized planar "
                                "quadrotor from x0 = [1 m, −0.5 m, 0, …]: positions, and the moment each uses (the extra "
                                "fast poles of LQR's attitude loop cost far more moment).",
    "lec05_margins.png": "Nyquist plot of Bryson LQR on the linear model, the loop broken at one input (ΔF or M) "
                         "with the other closed: it stays outside the open disc of radius 1 centred at −1 "
                         "(|1 + L| ≥ 1), hence a phase margin of at least 60°.",
    "lec05_lqg.png": "LQG at 500 Hz on the linear model with white acceleration (process) noise: a Kalman filter "
                     "on noisy motion capture of y, z, θ and the discrete LQR on its estimate, from "
                     "x0 = [1, −0.5, 0, …] with the filter started at x̂(0) = 0; y measured, true and estimated "
                     "against full-state LQR, and the unmeasured velocity vy with its estimate.",
    "lec05_bryson.png": "The value function is V(x) = xᵀPx (simulated cost against x0ᵀPx0 from random starts), and the "
                        "worst-case actuator demand of the course's weights, Bryson's, and Bryson's with R "
                        "scaled until it fits, each input (ΔF, M) on its own with the other at hover (both share "
                        "the two rotors, so at the worst corner a rotor still asks more than its headroom).",
}

SEED_CLAIM_EXPLAINED = (
    "A <b>seed claim</b> is a sentence of the course module this project started from (its <i>seed</i>, a "
    "Vietnamese summary of “Module 1 — Dynamics &amp; Feedback Control”): each of its demo scripts prints "
    "some numbers with a comment such as “the drone falls about 19.6 m in 2 s”. hoverlab re-runs each demo "
    "with its own models, integrators and controllers, and checks every such comment against what it measures: "
    "<span class='holds'>✔ holds</span>, <span class='partly'>◐ partly</span> (true in spirit, but the "
    "printed number does not show it), or <span class='fails'>✘ fails</span>. Where a claim does not hold "
    "fully, the <i>why / correction</i> column explains it and gives the corrected version. The claims are "
    "quoted in the course's own words (Vietnamese).")

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
table{border-collapse:collapse;width:100%;font-size:13px;margin:.5em 0 1em}
td,th{border:1px solid #ccc;padding:4px 6px;vertical-align:top}th{background:#f3f5f8;text-align:left}
.holds{color:#176317}.partly{color:#a66b00}.fails{color:#b00020;font-weight:bold}
figure{margin:1em 0}img{max-width:100%;border:1px solid #eee}
figcaption{font-size:14px;color:#333;margin-top:4px}
nav{background:#f7f8fa;border:1px solid #e2e5ea;padding:.5em 1.2em;border-radius:6px}
nav ol{margin:.3em 0}.vi{color:#555}.links a{margin-right:1.2em}.muted{color:#777}
"""


def _cell_lines(text: str, width: int) -> list[str]:
    return textwrap.wrap(text, width, break_long_words=True, break_on_hyphens=False) or [""]


def claims_table(results: list[LectureResult], width: int | None = None) -> str:
    """The claims as a plain-text table that fits ``width`` columns (default: the terminal's width, at
    least 60 and at most 160); long cells wrap onto further lines instead of running past the edge."""
    if width is None:
        width = shutil.get_terminal_size((100, 24)).columns
    width = max(60, min(int(width), 160))
    rows = [("Lec", "seed claim", "hoverlab measured", "verdict")]
    for r in results:
        for c in r.claims:
            rows.append((str(c.lecture), c.seed_says, c.measured, _MARK[c.verdict]))
    w_verdict = 9
    free = width - 3 - w_verdict - 3 * 2 - 1  # three gutters of 2, one spare column against wrapping
    w_claim = max(16, int(free * 0.42))
    w_meas = free - w_claim
    lines = []
    for k, (a, b, c, d) in enumerate(rows):
        bl, cl = _cell_lines(b, w_claim), _cell_lines(c, w_meas)
        for i in range(max(len(bl), len(cl))):
            lines.append(f"{a if i == 0 else '':>3s}  {bl[i] if i < len(bl) else '':<{w_claim}s}  "
                         f"{cl[i] if i < len(cl) else '':<{w_meas}s}  {d if i == 0 else ''}".rstrip())
        if k == 0:
            lines.append("-" * (width - 1))
    return "\n".join(lines)


def caption_for(fig) -> str:
    """The caption of a figure: its own ``caption`` attribute, else :data:`CAPTIONS`, else one from its name."""
    own = getattr(fig, "caption", None)
    if own:
        return str(own)
    name = pathlib.Path(fig).name
    if name in CAPTIONS:
        return CAPTIONS[name]
    stem = pathlib.Path(name).stem.split("_", 1)[-1].replace("_", " ")
    return stem[:1].upper() + stem[1:] + "."


def lectures_dir() -> pathlib.Path | None:
    """The repository's ``Lectures/`` folder when hoverlab runs from a checkout (an editable install)."""
    here = pathlib.Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "Lectures"
        if cand.is_dir() and any(cand.glob("Lec0*")):
            return cand
    return None


def lecture_links(number: int, out: pathlib.Path, root: pathlib.Path | None = None) -> dict[str, str]:
    """Relative links from ``out`` to lecture ``number``'s text and, if it exists, its notebook."""
    root = root if root is not None else lectures_dir()
    if root is None:
        return {}
    folders = sorted(root.glob(f"Lec{number:02d}_*")) or sorted(root.glob(f"Lec{number:02d}"))
    if not folders:
        return {}
    folder = folders[0]
    links = {}
    rel = lambda p: pathlib.Path(os.path.relpath(p, pathlib.Path(out).resolve())).as_posix()  # noqa: E731
    if (folder / "README.md").exists():
        links["text"] = rel(folder / "README.md")
    notebooks = [folder / f"lec{number:02d}.ipynb"] + sorted(folder.glob("*.ipynb"))
    for nb in notebooks:
        if nb.exists():
            links["notebook"] = rel(nb)
            break
    return links


def _claims_rows(claims) -> list[str]:
    rows = ["<table><tr><th>seed claim (the course's words, Vietnamese)</th><th>hoverlab measured</th>"
            "<th>verdict</th><th>why / correction</th></tr>"]
    for c in claims:
        why = html.escape(c.why) if c.why else "<span class='muted'>—</span>"
        rows.append(f"<tr><td lang='vi'><q>{html.escape(c.seed_says)}</q></td><td>{html.escape(c.measured)}</td>"
                    f"<td class='{c.verdict.value}'>{_MARK[c.verdict]}</td><td>{why}</td></tr>")
    rows.append("</table>")
    return rows


def write_html(results: list[LectureResult], out: pathlib.Path, embed: bool = True,
               lectures_root: pathlib.Path | None = None) -> pathlib.Path:
    """``index.html``: table of contents, what a seed claim is, a summary, then one section per lecture with
    links to its text and notebook, its claims (with the why / correction) and its captioned figures.
    With ``embed`` (the default) figures are base64 PNG inside the file, so it is self-contained."""
    out = pathlib.Path(out)
    counts = {v: sum(c.verdict is v for r in results for c in r.claims) for v in Verdict}
    parts = ["<!doctype html><html lang='en'><head><meta charset='utf-8'>"
             "<meta name='viewport' content='width=device-width, initial-scale=1'>"
             f"<title>hoverlab tour — Module 1</title><style>{_CSS}</style></head><body>",
             "<h1>hoverlab tour — Module 1: Dynamics &amp; Feedback Control</h1>",
             "<p>The five lecture demos of the course, re-run with hoverlab: every number the course prints is "
             "measured again, and every comment it makes about them is checked.</p>",
             "<nav id='toc'><b>Contents</b><ol><li><a href='#seed-claims'>What a seed claim is</a></li>"
             "<li><a href='#summary'>Summary</a></li>"]
    for r in results:
        parts.append(f"<li><a href='#lec{r.number:02d}'>Lecture {r.number} — "
                     f"{html.escape(TITLES.get(r.number, r.title))}</a><ol>")
        for k, fig in enumerate(r.figures, 1):
            short = textwrap.shorten(caption_for(fig).split(":")[0].split(". ")[0], 90, placeholder=" …")
            parts.append(f"<li><a href='#fig-{r.number}-{k}'>Figure {r.number}.{k}</a> "
                         f"<span class='muted'>{html.escape(short)}</span></li>")
        parts.append("</ol></li>")
    parts.append("</ol></nav>")
    parts.append(f"<h2 id='seed-claims'>What a seed claim is</h2><p>{SEED_CLAIM_EXPLAINED}</p>")
    parts.append(f"<h2 id='summary'>Summary</h2><p>{counts[Verdict.HOLDS]} claims hold, "
                 f"{counts[Verdict.PARTLY]} partly, {counts[Verdict.FAILS]} fail.</p><table><tr><th>lecture</th>"
                 "<th>claims</th><th>holds</th><th>partly</th><th>fails</th></tr>")
    for r in results:
        c = {v: sum(x.verdict is v for x in r.claims) for v in Verdict}
        parts.append(f"<tr><td><a href='#lec{r.number:02d}'>{r.number}. "
                     f"{html.escape(TITLES.get(r.number, r.title))}</a></td><td>{len(r.claims)}</td>"
                     f"<td class='holds'>{c[Verdict.HOLDS]}</td><td class='partly'>{c[Verdict.PARTLY]}</td>"
                     f"<td class='fails'>{c[Verdict.FAILS]}</td></tr>")
    parts.append("</table>")
    for r in results:
        title = TITLES.get(r.number, r.title)
        parts.append(f"<section id='lec{r.number:02d}'><h2>Lecture {r.number} — {html.escape(title)}</h2>")
        if title != r.title:
            parts.append(f"<p class='vi'>Vietnamese title: <span lang='vi'>{html.escape(r.title)}</span></p>")
        links = lecture_links(r.number, out, lectures_root)
        items = []
        if "text" in links:
            items.append(f"<a class='lecture-text' href='{html.escape(links['text'])}'>lecture text "
                         "(Vietnamese)</a>")
        if "notebook" in links:
            items.append(f"<a class='lecture-notebook' href='{html.escape(links['notebook'])}'>notebook</a>")
        if items:
            parts.append(f"<p class='links'>{''.join(items)}</p>")
        if r.claims:
            parts.append("<h3>Claims</h3>")
            parts += _claims_rows(r.claims)
        if r.figures:
            parts.append("<h3>Figures</h3>")
        for k, fig in enumerate(r.figures, 1):
            path = pathlib.Path(fig)
            if embed:
                src = "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode()
            else:
                src = html.escape(pathlib.Path(os.path.relpath(path.resolve(), out.resolve())).as_posix())
            cap = caption_for(fig)
            parts.append(f"<figure id='fig-{r.number}-{k}'><img src='{src}' alt='{html.escape(cap)}' "
                         f"data-file='{html.escape(path.name)}'><figcaption><b>Figure {r.number}.{k}.</b> "
                         f"{html.escape(cap)}</figcaption></figure>")
        parts.append("</section>")
    parts.append("<p class='muted'>Written by <code>hoverlab tour</code>; one self-contained file.</p>"
                 "</body></html>")
    path = out / "index.html"
    path.write_text("\n".join(parts), encoding="utf-8")
    return path
