"""Writes Lectures/LecNN_*/notebook.ipynb (run it after editing a notebook's cells here: the cells live in
this one file so that the five notebooks share their set-up and animation)."""

import pathlib

import nbformat

HERE = pathlib.Path(__file__).resolve().parent
SETUP = """# Colab / máy mới: cài hoverlab nếu chưa có
try:
    import hoverlab
except ImportError:
    %pip install -q hoverlab
    import hoverlab
import numpy as np
import matplotlib.pyplot as plt
from IPython.display import HTML, display
{widgets}
from hoverlab.lectures import animate_planar
print("hoverlab", hoverlab.__version__)"""
ANIMATE = """# Hoạt hình: quadrotor phẳng phi tuyến, LQR (Bryson) trên lực rotor, xuất phát lệch ngang 0.5 m và nghiêng
# `tilt` rad
from hoverlab.analysis import linearize
from hoverlab.control import StateFeedback, bryson, lqr
from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams
from hoverlab.sim import simulate

model = PlanarQuadrotor(PlanarQuadrotorParams.seed())
x_eq, u_eq = model.equilibrium()
A, B = linearize(model)
K = lqr(A, B, *bryson([0.5, 0.5, 0.3, 1, 1, 3], np.minimum(model.u_max - u_eq, u_eq))).K
tilt = 0.4  # rad: thử 0.2, 0.6, 1.0
traj = simulate(model, x_eq + np.array([0.5, 0, tilt, 0, 0, 0]), StateFeedback(K, x_eq, u_eq), T=3.0, dt=2e-3)
display(HTML(animate_planar(traj.t, traj.x, arm=model.params.arm, frames=30).to_jshtml()))"""
LECTURES = {
    "Lec01_Robotics": ("Lecture 1 — vòng attitude chạy chậm thì sao?", """from hoverlab import DivergenceError
from hoverlab.stack import flight_stack
from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams
cf = PlanarQuadrotor(PlanarQuadrotorParams.crazyflie())

# tilt > 0: đặt đúng tại cân bằng (tilt = 0) thì không có gì kích thích mode không ổn định, nên cả vòng 10 Hz
# cũng đứng yên — vòng không ổn định chỉ lộ ra khi có lệch ban đầu (hay nhiễu)
@interact(rate_hz=SelectionSlider(options=[500.0, 100.0, 50.0, 25.0, 20.0, 12.5, 10.0], value=20.0),
          tilt=FloatSlider(min=0.05, max=0.5, step=0.05, value=0.1))
def attitude_rate(rate_hz, tilt):
    x0 = np.zeros(6)
    x0[2] = tilt
    try:
        log = flight_stack(cf, rates={"attitude": rate_hz}).run(x0, 1.0)
        t, x = log["x"]
        plt.plot(t, x[:, 2], label=f"θ, attitude {rate_hz:g} Hz")
        plt.xlabel("t [s]")
        plt.ylabel("θ [rad]")
        plt.legend()
        plt.show()
    except DivergenceError as exc:
        print(f"{rate_hz:g} Hz: lật ở t = {exc.t:.2f} s")"""),
    "Lec02_Dynamics": ("Lecture 2 — open loop: lệch lực rotor và bước Euler", """\
from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams
from hoverlab.sim import simulate
quad = PlanarQuadrotor(PlanarQuadrotorParams.seed())
h = quad.params.hover_rotor_thrust

@interact(imbalance_pct=FloatSlider(min=0.0, max=2.0, step=0.25, value=1.0),
          dt=FloatLogSlider(base=10, min=-4, max=-2, value=1e-3))
def open_loop(imbalance_pct, dt):
    u = np.array([h * (1 + imbalance_pct / 100), h * (1 - imbalance_pct / 100)])
    tr = simulate(quad, np.zeros(6), u, T=2.0, dt=dt, method="euler", clip=False)
    plt.plot(tr.t, tr.state("theta"), label="θ")
    plt.xlabel("t [s]")
    plt.ylabel("θ [rad]")
    plt.title(f"lệch {imbalance_pct:g} %, Euler dt = {dt:.1e} s")
    plt.legend()
    plt.show()"""),
    "Lec03_Feedback": ("Lecture 3 — P, PD, PID dưới gió", """from hoverlab.control import PID
from hoverlab.models import DoubleIntegrator
from hoverlab.sim import simulate

@interact(kp=FloatSlider(min=0.5, max=20, step=0.5, value=4.0), kd=FloatSlider(min=0, max=10, step=0.5, value=0.0),
          ki=FloatSlider(min=0, max=5, step=0.5, value=0.0), dt=FloatLogSlider(base=10, min=-3, max=-1, value=0.01))
def wind(kp, kd, ki, dt):
    ctrl = PID(kp, ki, kd, dt=dt, anti_windup="none").as_controller(1.0, measured=0, rate=1)
    tr = simulate(DoubleIntegrator(), [0, 0], ctrl, T=10.0, dt=dt, method="semi_implicit", f_ext=np.array([0.3]))
    plt.plot(tr.t, tr.state("p"), label=f"kp {kp:g}, kd {kd:g}, ki {ki:g}")
    if ki == 0:  # the offset of P/PD; with 0 < ki < kp kd (Routh) the integral removes it
        plt.axhline(1 + 0.3 / kp, ls=":", color="C3", label="r + w/kp (P/PD)")
    plt.axhline(1, color="k", lw=0.8, label="đích r = 1 m")
    plt.xlabel("t [s]")
    plt.ylabel("p [m]")
    plt.title(f"khối 1 kg, gió w = 0.3 m/s², bước 1 m từ đứng yên, Euler bán ẩn dt = {dt:.1e} s")
    plt.legend()
    plt.show()"""),
    "Lec04_Stability_PD": ("Lecture 4 — PD: kp, kd, trị riêng", """from hoverlab.analysis import step_response

@interact(kp=FloatSlider(min=1, max=25, step=1, value=9.0), kd=FloatSlider(min=0, max=14, step=0.5, value=6.0))
def pd(kp, kd):
    A, B = np.array([[0, 1], [-kp, -kd]]), np.array([[0], [kp]])
    # exact (ZOH) step response of the unit mass: a 6 s horizon, doubled until a stable response has settled
    sr = step_response(A, B, T=6.0)
    lam = np.linalg.eigvals(A)
    zeta = kd / (2 * np.sqrt(kp))
    what = f"quá điều chỉnh {sr.metrics.overshoot:.1f} %" if kd > 0 else "P thuần: dao động không tắt"
    plt.plot(sr.t, sr.y, label=f"bước 1 m, ζ = {zeta:.2f}, {what}")
    plt.xlabel("t [s]")
    plt.ylabel("p [m]")
    plt.legend()
    plt.title(f"trị riêng {np.round(lam, 2)}")
    plt.show()"""),
    "Lec05_LQR": ("Lecture 5 — LQR: Q, R", """from hoverlab.control import lqr
from hoverlab.models import LinearModel
from hoverlab.sim import simulate_linear

@interact(q_scale=FloatLogSlider(base=10, min=-2, max=2, value=1.0),
          r_scale=FloatLogSlider(base=10, min=-2, max=2, value=1.0),
          tilt=FloatSlider(min=0, max=0.6, step=0.05, value=0.3))
def lqr_qr(q_scale, r_scale, tilt):
    Qb, Rb = bryson([0.5, 0.5, 0.3, 1, 1, 3], np.minimum(model.u_max - u_eq, u_eq))
    res = lqr(A, B, Qb * q_scale, Rb * r_scale)
    tr = simulate_linear(LinearModel(A, B), np.array([0.5, 0, tilt, 0, 0, 0]), res.K, T=4.0, dt=1e-3)
    plt.plot(tr.t, tr.x[:, 0], label="y [m]")
    plt.plot(tr.t, tr.x[:, 2], label="θ [rad]")
    plt.xlabel("t [s]")
    plt.ylabel("y [m], θ [rad]")
    plt.legend()
    peak = np.abs(tr.u @ [1, -1]).max()
    limit = 2 * np.min(np.minimum(model.u_max - u_eq, u_eq))  # |F1 − F2| the rotors give with the total at hover
    plt.title(f"Q×{q_scale:.2g}, R×{r_scale:.2g}: max|F1−F2| = {peak:.3f} N\\n"
              f"mô hình tuyến tính, không cắt lực (motor: |F1−F2| ≤ {limit:.3f} N)", fontsize=10)
    plt.show()"""),
}


WIDGETS = ("FloatLogSlider", "FloatSlider", "SelectionSlider")


def setup_cell(experiment):
    """The shared set-up, importing only the sliders that this notebook's experiment uses."""
    used = [w for w in WIDGETS if w + "(" in experiment]
    return SETUP.format(widgets=f"from ipywidgets import {', '.join(used + ['interact'])}")


def build(folder, title, experiment):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbformat.v4.new_markdown_cell(f"# {title}\n\nBài giảng: [README.md](README.md). Ô code thứ nhất cài "
                                              "đặt, ô thứ hai là hoạt hình quadrotor phẳng, ô cuối là thí nghiệm: "
                                              "kéo thanh trượt để chạy lại nó."),
                nbformat.v4.new_code_cell(setup_cell(experiment)), nbformat.v4.new_code_cell(ANIMATE),
                nbformat.v4.new_code_cell(experiment)]
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"{folder.lower()}-{i}"
    nbformat.write(nb, HERE / folder / "notebook.ipynb")


if __name__ == "__main__":
    for folder, (title, experiment) in LECTURES.items():
        build(folder, title, experiment)
