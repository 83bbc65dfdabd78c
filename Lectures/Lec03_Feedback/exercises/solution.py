"""Reference solution, Lecture 3 exercises. Check: hoverlab grade Lec03 Lectures/Lec03_Feedback/exercises/solution.py"""

import numpy as np

from hoverlab.control import PID


def steady_state_offset(kp, w):
    return w / kp  # k_p e = −w, e = r − p  ⇒  p − r = w / k_p


def euler_growth_per_step(kp, dt):
    return float(np.sqrt(1 + kp * dt**2))


def make_controller(dt):
    # ω_n = 3 rad/s, ζ = 1; k_i = 4 puts the poles at −1, −1, −4: well damped, and fast enough to clear the
    # offset within the 20 s (k_i < k_p k_d = 54 is only the stability limit)
    return PID(kp=9.0, ki=4.0, kd=6.0, dt=dt).as_controller(1.0, measured=0, rate=1)
