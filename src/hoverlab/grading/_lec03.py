"""Lecture 3 exercises: the P loop's offset, forward Euler's growth, a controller that rejects the wind."""

import numpy as np

from .. import DivergenceError
from ..models import DoubleIntegrator
from ..sim import simulate, step_matrix
from ._core import Exercise, Wrong, close

WIND, TARGET, DT = 0.3, 1.0, 0.01
#: a PID's loop s³ + k_d s² + k_p s + k_i is asymptotically stable iff k_p, k_i, k_d > 0 and k_i < k_p k_d
UNSTABLE = "check the signs of your gains and, for a PID, that k_i < k_p k_d (Routh)"


def check_offset(fn):
    for kp, w in ((4.0, 0.3), (10.0, -0.5)):
        close(f"steady_state_offset({kp}, {w})", fn(kp, w), w / kp,
              hint="at rest k_p (r − p) + w = 0, so p − r = w/k_p (the wind displaces p from the target in the "
                   "direction of w, w < 0 included)")
    return "p∞ − r = w/k_p"


def check_growth(fn):
    for kp, dt in ((4.0, 0.01), (9.0, 0.1)):
        M = step_matrix("euler", np.array([[0.0, 1.0], [-kp, 0.0]]), dt)
        close(f"euler_growth_per_step({kp}, {dt})", fn(kp, dt), np.max(np.abs(np.linalg.eigvals(M))),
              hint="eigenvalues of I + dt A are 1 ± j√k_p·dt")
    return "|1 ± j√k_p·dt| = √(1 + k_p dt²) > 1: forward Euler grows"


def check_controller(fn):
    ctrl = fn(DT)
    if not callable(ctrl):
        raise Wrong(f"make_controller(dt) must return a callable (t, x) -> u, got {type(ctrl).__name__}")
    try:
        tr = _fly(ctrl, T=20.0)
    except DivergenceError as exc:
        raise Wrong(f"the closed loop diverges ({exc}); {UNSTABLE}") from None
    p = tr.state("p")
    if not np.all(np.isfinite(p)):
        raise Wrong("the position became NaN")
    err = float(p[-1] - TARGET)
    swing = float(np.ptp(p[-201:]))  # over the last 2 s (t = 18.00 … 20.00 s)
    if swing <= 5e-3 and abs(err) <= 5e-3:
        _check_integral_action(fn)
        return f"p(20 s) = {p[-1]:.4f} m under the 0.3 m/s² wind, and u integrates a held error"
    # what kind of failure: 2 s of a slow loop can look like a run-away or a creep, so the same loop (a fresh
    # controller) is also run for 60 s. It is unstable when it diverges or when its speed over the last 20 s
    # exceeds that of the first 40 s (a stable loop comes to rest, whatever its offset)
    longer = _longer_run(fn)
    n = int(round(20.0 / DT))
    growing = longer is None or float(np.max(np.abs(longer.state("v")[-n:]))) > float(
        np.max(np.abs(longer.state("v")[:2 * n])))
    # turns of p from 18 s on (from 10 s when it diverges before 60 s): a loop whose poles are all real turns
    # back at most (number of poles − 1) times in all, twice for a PID; an oscillation keeps turning
    steps = np.diff(p[int(round(10.0 / DT)):] if longer is None else longer.state("p")[len(p) - 201:])
    steps = np.sign(steps[np.abs(steps) > 1e-9])
    oscillating = int(np.count_nonzero(steps[1:] != steps[:-1])) >= 3
    # a loop still moving has no steady state: say so first, or its p(20 s) would read as an "offset"
    if swing > 5e-3:
        if growing and not oscillating:  # e.g. a real pole in the right half-plane (a wrong sign)
            raise Wrong(f"running away over the last 2 s (moved {swing:.3f} m without oscillating, and run for "
                        f"60 s it speeds up or diverges): the closed loop is unstable; {UNSTABLE}")
        if not oscillating:
            raise Wrong(f"still creeping over the last 2 s (moved {swing:.3f} m without oscillating): a slow "
                        "closed-loop pole: k_d too large for k_p (overdamped), or k_i too small")
        raise Wrong(f"still oscillating over the last 2 s (peak-to-peak {swing:.3f} m, "
                    f"{'growing: the closed loop is unstable' if growing else 'not yet settled'}): "
                    "add damping (k_d) or lower k_i")
    if growing:
        raise Wrong(f"error p(20 s) − 1 = {err:+.4f} m (allowed ±0.005 m), and run for 60 s the loop speeds up or "
                    f"diverges: the closed loop is unstable; {UNSTABLE}")
    err_60s = float(longer.final[0] - TARGET)
    if abs(err_60s) < 0.99 * abs(err):  # still shrinking: a slow pole, not a constant offset
        raise Wrong(f"error p(20 s) − 1 = {err:+.4f} m (allowed ±0.005 m), still shrinking (run for 60 s: "
                    f"p(60 s) − 1 = {err_60s:+.4f} m): a slow closed-loop pole; with a PID, k_i too small (the "
                    "slow pole is near −k_i/k_p): raise k_i, keeping k_i < k_p k_d")
    hint = " — the wind holds p past the target, as it does under a PD (offset w/k_p): add integral action" \
        if err > 0 else ""
    raise Wrong(f"steady-state error p(20 s) − 1 = {err:+.4f} m (allowed ±0.005 m){hint}")


def _fly(ctrl, T):
    """The grader's loop: the 1 kg mass from rest at 0, the constant wind, ``T`` s at ``DT``."""
    return simulate(DoubleIntegrator(), [0.0, 0.0], ctrl, T=T, dt=DT, f_ext=np.array([WIND]))


def _longer_run(fn, T=60.0):
    """The grader's loop with a fresh controller, run for ``T`` s (None when it diverges)."""
    try:
        return _fly(fn(DT), T)
    except DivergenceError:
        return None


def _check_integral_action(fn, error=1e-3, T=20.0):
    """'No steady-state error' means infinite gain at zero frequency: a fresh controller held ``error`` m
    below the target must keep raising u. A high-gain PD passes the 5 mm tolerance but not this."""
    ctrl = fn(DT)
    x = np.array([TARGET - error, 0.0])
    u = [float(np.ravel(ctrl(k * DT, x))[0]) for k in range(int(round(T / DT)) + 1)]
    if not np.all(np.isfinite(u)):
        raise Wrong("held at a constant state, your controller returned NaN or inf")
    if u[-1] - u[1] <= 1e-6:
        raise Wrong(f"no integral action: held {1e3 * error:g} mm below the target for {T:g} s, u goes from "
                    f"{u[1]:.4f} N to {u[-1]:.4f} N instead of growing; a PD meets the 5 mm tolerance with a large "
                    "k_p, but its offset w/k_p is never 0 — 'no steady-state error' needs an integral term (k_i > 0)")


EXERCISES = [
    Exercise(3, 1, "steady_state_offset", "sai số xác lập của luật P dưới nhiễu hằng", check_offset),
    Exercise(3, 2, "euler_growth_per_step", "Euler hiện trên dao động không tắt: hệ số nhân biên độ mỗi bước", check_growth),
    Exercise(3, 3, "make_controller", "thiết kế PID khử gió, không còn sai số xác lập", check_controller),
]
