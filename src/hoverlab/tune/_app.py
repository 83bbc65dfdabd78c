"""The tuner's page: Bokeh widgets and plots bound to :mod:`hoverlab.tune._model`.

One update has two halves. The fast half (closed loop, exact step response and its metrics, poles, actuator
demand) runs in the widget's callback, so the step plot follows a slider at once; the slow half (root locus,
nonlinear simulation, animation) runs on the next tick and is dropped when a newer change has arrived.
Typed values go through :func:`parse_value` (``float``, never ``eval``) and :class:`TuneParams`, so a bad value
shows the API's own error message in the page and the last valid state stays on screen.
"""

from __future__ import annotations

import html
import math
from functools import partial

import numpy as np
from bokeh.layouts import column, row
from bokeh.models import (BoxAnnotation, Button, ColumnDataSource, Div, Label, RadioButtonGroup, Select, Slider,
                          Span, TextInput)
from bokeh.plotting import figure

from .._validate import HoverlabError
from ..models import PlanarQuadrotor
from ._model import LIMITS, ControllerKind, TuneParams, evaluate, root_locus, simulate_nonlinear

#: slider ranges (a sub-range of LIMITS; any value inside LIMITS can be typed): (start, end, step, format)
SLIDERS = {
    "kp": (0.0, 60.0, 0.5, "0.0", "kp (1/s²)"),
    "kd": (0.0, 20.0, 0.1, "0.0", "kd (1/s)"),
    "ki": (0.0, 30.0, 0.5, "0.0", "ki (1/s³)"),
    "pos_max": (0.05, 2.0, 0.05, "0.00", "y, z max (m)"),
    "theta_max": (0.02, 1.5, 0.02, "0.00", "θ max (rad)"),
    "vel_max": (0.1, 5.0, 0.1, "0.0", "vy, vz max (m/s)"),
    "omega_max": (0.2, 30.0, 0.2, "0.0", "ω max (rad/s)"),
    "u_scale": (0.05, 1.0, 0.05, "0.00", "u max (× headroom)"),
    "dt": (0.0005, 0.02, 0.0005, "0.0000", "dt (s)"),
    "wind_y": (-0.2, 0.2, 0.005, "0.000", "wind Fy (N)"),
    "wind_z": (-0.2, 0.2, 0.005, "0.000", "wind Fz (N)"),
    "tilt": (-1.0, 1.0, 0.02, "0.00", "initial tilt θ0 (rad)"),
    "step": (0.1, 2.0, 0.1, "0.0", "step size (m)"),
}
GROUPS = [("Step", ["step"]), ("PID gains (position → attitude cascade)", ["kp", "kd", "ki"]),
          ("LQR: Bryson maxima", ["pos_max", "theta_max", "vel_max", "omega_max", "u_scale"]),
          ("Simulation", ["dt"]), ("World", ["wind_y", "wind_z", "tilt"])]
ARM_DRAWN = 0.12  #: half-width of the drawn vehicle, m (the real arm, 0.046 m, would be a dot on the plot)
FPS = 25
PLOT_POINTS = 600  #: samples sent to the browser per curve (the metrics use every sample)


def _thin(n: int) -> slice:
    return slice(None, None, max(1, -(-n // PLOT_POINTS)))


def _fmt(v: float, unit: str = "", digits: int = 4) -> str:
    if not math.isfinite(v):
        return "∞" if v > 0 else "—"
    return f"{v:.{digits}g}{(' ' + unit) if unit else ''}"


def _metric(cls: str, label: str, value: float, unit: str) -> str:
    # data-value holds the full-precision number for tests; the text is for people
    return (f"<span class='hl-metric {cls}' data-value='{value!r}'><b>{label}</b> {html.escape(_fmt(value, unit))}"
            f"</span>")


class TunerPage:
    """One browser session's widgets, sources and state."""

    def __init__(self, doc, params: TuneParams | None = None):
        self.doc = doc
        self.model = PlanarQuadrotor()
        self.params = params or TuneParams()
        self.generation = 0
        self._syncing = False
        self.frames = None
        self.frame = 0
        self._anim = None
        self._build()
        self.update()

    # -- widgets ------------------------------------------------------------------------------------------
    def _build(self):
        p = self.params
        self.controller = RadioButtonGroup(labels=["PID", "LQR"], active=0 if p.controller is ControllerKind.PID
                                           else 1, name="controller")
        self.controller.on_change("active", lambda a, o, n: self._set("controller", ["pid", "lqr"][n]))
        self.axis = Select(title="stepped position", value=p.axis.value, options=["y", "z"], name="axis")
        self.axis.on_change("value", lambda a, o, n: self._set("axis", n))
        self.integrator = Select(title="integrator", value=p.integrator.value,
                                 options=["euler", "semi_implicit", "rk4"], name="integrator")
        self.integrator.on_change("value", lambda a, o, n: self._set("integrator", n))
        self.sliders, self.texts = {}, {}
        for key, (lo, hi, step, fmt, title) in SLIDERS.items():
            v = getattr(p, key)
            s = Slider(start=min(lo, v), end=max(hi, v), value=v, step=step, format=fmt, title=title,
                       name=f"slider_{key}", width=230, css_classes=[f"hl-slider-{key}"])
            t = TextInput(value=repr(v), name=f"text_{key}", width=80, title="type", css_classes=[f"hl-text-{key}"])
            s.on_change("value", partial(self._slider, key))
            t.on_change("value", partial(self._typed, key))
            self.sliders[key], self.texts[key] = s, t
        self.error = Div(text="", name="error", css_classes=["hl-error"], width=560,
                         styles={"color": "#b00020", "font-weight": "bold"})
        self.warn = Div(text="", name="warnings", css_classes=["hl-warnings"], width=560,
                        styles={"color": "#a65a00"})
        self.metrics = Div(text="", name="metrics", css_classes=["hl-metrics"], width=560)
        self.sim_info = Div(text="", name="sim_info", css_classes=["hl-sim"], width=560)
        self.play = Button(label="▶ play animation", name="play", width=160)
        self.play.on_click(self._toggle_play)

        # step response
        self.src_lin = ColumnDataSource({"t": [], "y": []}, name="linear_step")
        self.src_sim = ColumnDataSource({"t": [], "y": []}, name="sim_step")
        f = figure(title="step response", width=560, height=300, x_axis_label="t (s)", y_axis_label="position (m)",
                   name="step_plot", tools="pan,wheel_zoom,box_zoom,reset,save")
        f.line("t", "y", source=self.src_lin, line_width=2, legend_label="linear (exact, step_response)")
        f.line("t", "y", source=self.src_sim, line_width=1.5, color="#d62728", line_dash="dashed",
               legend_label="nonlinear (integrator, dt, wind, tilt)")
        f.legend.location = "right"
        self.band = BoxAnnotation(fill_alpha=0.12, fill_color="green")
        self.rise = BoxAnnotation(fill_alpha=0.10, fill_color="navy")
        self.settle = Span(dimension="height", line_color="green", line_dash="dotted", line_width=2)
        self.final = Span(dimension="width", line_color="gray", line_dash="dashed")
        self.peak_src = ColumnDataSource({"t": [], "y": []})
        f.scatter("t", "y", source=self.peak_src, size=9, color="#d62728", marker="triangle")
        self.lab_os = Label(x=0, y=0, text="", text_font_size="11px", text_color="#d62728", x_offset=-8, y_offset=4,
                            text_align="right")
        self.lab_ts = Label(x=0, y=0, text="", text_font_size="11px", text_color="green", x_offset=4, y_units="screen")
        self.lab_tr = Label(x=0, y=0, text="", text_font_size="11px", text_color="navy", x_offset=2, y_units="screen")
        for a in (self.band, self.rise, self.settle, self.final, self.lab_os, self.lab_ts, self.lab_tr):
            f.add_layout(a)
        self.step_plot = f

        # poles and root locus
        self.src_poles = ColumnDataSource({"re": [], "im": []}, name="poles")
        self.src_locus = ColumnDataSource({"re": [], "im": [], "factor": []}, name="locus")
        g = figure(title="closed-loop poles and root locus", width=560, height=300, x_axis_label="Re (1/s)",
                   y_axis_label="Im (1/s)", name="pole_plot", tools="pan,wheel_zoom,box_zoom,reset,save,hover",
                   tooltips=[("s", "@re{0.000} + @im{0.000}j"), ("factor", "@factor")])
        g.scatter("re", "im", source=self.src_locus, size=3, color="gray", alpha=0.6, legend_label="root locus")
        g.scatter("re", "im", source=self.src_poles, size=11, marker="x", line_width=2, color="#1f77b4",
                  legend_label="poles now")
        g.add_layout(Span(location=0, dimension="height", line_color="black", line_width=1))
        g.legend.location = "top_left"
        self.pole_plot = g

        # actuator demand
        self.src_cmd = ColumnDataSource({"t": [], "F1": [], "F2": []}, name="rotor_command")
        h = figure(title="rotor thrust asked for vs the motor limit", width=560, height=300, x_axis_label="t (s)",
                   y_axis_label="rotor thrust (N)", name="actuator_plot", tools="pan,wheel_zoom,box_zoom,reset,save")
        h.line("t", "F1", source=self.src_cmd, color="#9467bd", legend_label="F1 asked")
        h.line("t", "F2", source=self.src_cmd, color="#2ca02c", legend_label="F2 asked")
        lim = float(self.model.params.rotor_thrust_max)
        h.add_layout(Span(location=lim, dimension="width", line_color="#b00020", line_width=2))
        h.add_layout(Span(location=0.0, dimension="width", line_color="#b00020", line_width=2))
        h.add_layout(Label(x=0, y=lim, text=f"motor limit {lim:.3g} N", text_color="#b00020",
                           text_font_size="11px", y_offset=3))
        h.add_layout(BoxAnnotation(bottom=lim, fill_color="#b00020", fill_alpha=0.07))
        h.add_layout(BoxAnnotation(top=0.0, fill_color="#b00020", fill_alpha=0.07))
        h.legend.location = "top_right"
        self.act_plot = h

        # animation
        self.src_path = ColumnDataSource({"y": [], "z": []}, name="path")
        self.src_body = ColumnDataSource({"y": [], "z": []}, name="body")
        self.src_rotor = ColumnDataSource({"y": [], "z": [], "y1": [], "z1": []}, name="rotors")
        self.src_target = ColumnDataSource({"y": [0.0], "z": [0.0]})
        k = figure(title="planar quadrotor (drawn 2.6x its size)", width=560, height=300, x_axis_label="y (m)",
                   y_axis_label="z (m)", match_aspect=True, name="anim_plot", tools="pan,wheel_zoom,reset,save")
        k.line("y", "z", source=self.src_path, color="lightgray", line_width=1)
        k.scatter("y", "z", source=self.src_target, marker="cross", size=14, color="green")
        k.line("y", "z", source=self.src_body, line_width=5, color="#333333")
        k.segment("y", "z", "y1", "z1", source=self.src_rotor, line_width=3, color="#ff7f0e")
        self.time_label = Label(x=10, y=10, x_units="screen", y_units="screen", text="t = 0.00 s",
                                text_font_size="11px")
        k.add_layout(self.time_label)
        self.anim_plot = k

        controls = [Div(text="<h3 style='margin:0'>hoverlab tune</h3><small>planar quadrotor, Crazyflie-size "
                        "numbers (m = 0.03 kg)</small>"), self.controller, self.axis]
        for title, keys in GROUPS:
            controls.append(Div(text=f"<b>{html.escape(title)}</b>"))
            if title == "Simulation":
                controls.append(self.integrator)
            controls += [row(self.sliders[key], self.texts[key]) for key in keys]
        left = column(*controls, width=340)
        right = column(self.error, self.metrics, self.warn, row(self.step_plot, self.pole_plot),
                       row(self.act_plot, column(self.anim_plot, row(self.play, self.sim_info))))
        self.doc.add_root(row(left, right))
        self.doc.title = "hoverlab tune"

    # -- events -------------------------------------------------------------------------------------------
    def _slider(self, key, attr, old, new):
        if self._syncing:
            return
        self._syncing = True
        try:
            self.texts[key].value = repr(float(new))
        finally:
            self._syncing = False
        self._set(key, float(new))

    def _typed(self, key, attr, old, new):
        if self._syncing:
            return
        from ._model import parse_value

        try:
            value = parse_value(key, new)
        except HoverlabError as exc:
            self.error.text = html.escape(str(exc))
            return
        if self._set(key, value):
            s = self.sliders[key]
            self._syncing = True
            try:
                s.start, s.end = min(s.start, value), max(s.end, value)
                s.value = value
            finally:
                self._syncing = False

    def _set(self, key, value) -> bool:
        try:
            params = self.params.replace(**{key: value})
        except HoverlabError as exc:
            self.error.text = html.escape(str(exc))
            return False
        self.error.text = ""
        self.params = params
        self.update()
        return True

    # -- updates ------------------------------------------------------------------------------------------
    def update(self):
        p = self.params
        for key in ("kp", "kd", "ki"):
            self.sliders[key].disabled = p.controller is not ControllerKind.PID
        for key in ("pos_max", "theta_max", "vel_max", "omega_max", "u_scale"):
            self.sliders[key].disabled = p.controller is not ControllerKind.LQR
        try:
            res = evaluate(p, self.model)
        except HoverlabError as exc:
            self.error.text = html.escape(str(exc))
            return
        self.result = res
        self._show_fast(res)
        self.generation += 1
        self.doc.add_next_tick_callback(partial(self._slow, self.generation))

    def _show_fast(self, res):
        p, m, lin = res.params, res.metrics, res.linear
        ts = m.settling_time
        t_show = 1.5 * ts if math.isfinite(ts) and ts > 0 else lin.t[-1]
        t_show = max(t_show, 1.0)
        keep = np.nonzero(lin.t <= t_show)[0]
        keep = keep[_thin(keep.size)]
        self.src_lin.data = {"t": lin.t[keep], "y": p.step * lin.y[keep]}
        final = m.final if math.isfinite(m.final) else 1.0
        self.final.location = p.step * final
        lo, hi = sorted([p.step * final * 0.98, p.step * final * 1.02])
        self.band.bottom, self.band.top = lo, hi
        if math.isfinite(m.overshoot):
            self.peak_src.data = {"t": [m.peak_time], "y": [p.step * m.peak]}
            self.lab_os.x, self.lab_os.y = m.peak_time, p.step * m.peak
            self.lab_os.text = f"overshoot {m.overshoot:.2f} %"
        else:
            self.peak_src.data = {"t": [], "y": []}
            self.lab_os.text = ""
        if math.isfinite(ts):
            self.settle.location = ts
            self.lab_ts.x, self.lab_ts.y, self.lab_ts.text = ts, 30, f"settling (2 %) {ts:.3g} s"
        else:
            self.settle.location = None
            self.lab_ts.text = ""
        s = lin.y / final if final else lin.y
        if math.isfinite(m.rise_time) and np.any(s >= 0.1):
            k = int(np.argmax(s >= 0.1))
            t10 = float(np.interp(0.1, [s[k - 1], s[k]], [lin.t[k - 1], lin.t[k]])) if k > 0 else float(lin.t[0])
            self.rise.left, self.rise.right = t10, t10 + m.rise_time
            self.lab_tr.x, self.lab_tr.y, self.lab_tr.text = t10, 50, f"rise {m.rise_time:.3g} s"
        else:
            self.rise.left = self.rise.right = None
            self.lab_tr.text = ""
        self.src_poles.data = {"re": res.loop.poles.real, "im": res.loop.poles.imag}
        stable = bool(np.all(res.loop.poles.real < 0))
        self.metrics.text = (
            f"<div>step of {p.step:g} m in <b>{p.axis.value}</b>, {p.controller.value.upper()}: "
            + (" · ".join([_metric("hl-overshoot", "overshoot", m.overshoot, "%"),
                           _metric("hl-rise", "rise (10–90 %)", m.rise_time, "s"),
                           _metric("hl-settling", "settling (2 %)", m.settling_time, "s")])
               if stable else "<b>unstable closed loop</b>")
            + f"</div><div><small>actuator demand at the start: dF {res.demand.ratio[0]:.3g}×, M "
              f"{res.demand.ratio[1]:.3g}× the headroom · K = {html.escape(np.array2string(res.loop.K, precision=3))}"
              f"</small></div>")
        self._show_warnings(res)

    def _show_warnings(self, res):
        self.warn.text = "".join(f"<div>⚠ {html.escape(w)}</div>" for w in res.warnings)
        over = not res.demand.feasible or any(w.startswith("the motors saturate") for w in res.warnings)
        self.act_plot.title.text = ("⚠ rotor thrust asked for exceeds the motor limit" if over else
                                    "rotor thrust asked for vs the motor limit")
        self.act_plot.title.text_color = "#b00020" if over else "black"

    def _slow(self, generation):
        if generation != self.generation:
            return  # a newer change is on its way
        res = self.result
        try:
            loc = root_locus(res.params, self.model)
            ev = loc.eigenvalues
            self.src_locus.data = {"re": ev.real.ravel(), "im": ev.imag.ravel(),
                                   "factor": np.repeat(loc.factors, ev.shape[1])}
            self.pole_plot.title.text = f"closed-loop poles and root locus ({loc.label})"
        except HoverlabError as exc:
            self.src_locus.data = {"re": [], "im": [], "factor": []}
            self.pole_plot.title.text = f"root locus unavailable: {exc}"
        simulate_nonlinear(res, self.model)
        if generation != self.generation:
            return
        self._show_warnings(res)
        if res.sim is None:
            self.src_sim.data = {"t": [], "y": []}
            self.src_cmd.data = {"t": [], "F1": [], "F2": []}
            self.sim_info.text = f"<span class='hl-sim-error' style='color:#b00020'>nonlinear run: " \
                                 f"{html.escape(res.error or '')}</span>"
            self.frames = None
            return
        tr, j = res.sim, 0 if res.params.axis.value == "y" else 1
        k, kc = _thin(tr.t.size), _thin(tr.t.size - 1)
        self.src_sim.data = {"t": tr.t[k], "y": tr.x[k, j]}
        self.src_cmd.data = {"t": tr.t[:-1][kc], "F1": res.rotor_command[kc, 0], "F2": res.rotor_command[kc, 1]}
        sm = res.sim_metrics
        self.sim_info.text = (f"<small>nonlinear run ({res.params.integrator.value}, dt = {res.params.dt:g} s): "
                              f"overshoot {_fmt(sm.overshoot, '%')}, final {sm.final:.3g} m</small>"
                              if sm is not None else f"<small>{html.escape(res.error or '')}</small>")
        idx = np.unique(np.searchsorted(tr.t, np.arange(0.0, tr.t[-1], 1.0 / FPS)))
        self.frames = (tr.t[idx], tr.x[idx], np.r_[res.rotor_command, res.rotor_command[-1:]][idx])
        target = np.zeros(2)
        target[j] = res.params.step
        self.src_target.data = {"y": [target[0]], "z": [target[1]]}
        self.src_path.data = {"y": tr.x[k, 0], "z": tr.x[k, 1]}
        self.frame = 0
        self._draw_frame()

    # -- animation ----------------------------------------------------------------------------------------
    def _draw_frame(self):
        if self.frames is None:
            return
        t, x, u = (a[self.frame] for a in self.frames)
        y, z, th = x[0], x[1], x[2]
        c, s = math.cos(th), math.sin(th)
        ends = np.array([[-ARM_DRAWN, 0.0], [ARM_DRAWN, 0.0]]) @ np.array([[c, s], [-s, c]])
        self.src_body.data = {"y": y + ends[:, 0], "z": z + ends[:, 1]}
        # thrust arrows along the body z axis, 0.15 m per rotor limit
        scale = 0.15 / self.model.params.rotor_thrust_max * np.clip(u, 0, None)
        self.src_rotor.data = {"y": y + ends[:, 0], "z": z + ends[:, 1],
                               "y1": y + ends[:, 0] - s * scale, "z1": z + ends[:, 1] + c * scale}
        self.time_label.text = f"t = {t:.2f} s"

    def _tick(self):
        if self.frames is None:
            return
        self.frame = (self.frame + 1) % len(self.frames[0])
        self._draw_frame()

    def _toggle_play(self):
        if self._anim is None:
            self._anim = self.doc.add_periodic_callback(self._tick, int(1000 / FPS))
            self.play.label = "⏸ pause"
        else:
            self.doc.remove_periodic_callback(self._anim)
            self._anim = None
            self.play.label = "▶ play animation"


def build_document(doc, params: TuneParams | None = None):
    """Bokeh application entry point: one :class:`TunerPage` per browser session."""
    return TunerPage(doc, params)


__all__ = ["LIMITS", "SLIDERS", "TunerPage", "build_document"]
