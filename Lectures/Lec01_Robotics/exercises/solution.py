"""Reference solution, Lecture 1 exercises. Check: hoverlab grade Lec01 Lectures/Lec01_Robotics/exercises/solution.py"""

import numpy as np
import scipy.linalg


def ticks_per_update(rate_hz, plant_hz=1000.0):
    ticks = plant_hz / rate_hz
    if abs(ticks - round(ticks)) > 1e-9 * ticks:
        raise ValueError(f"{rate_hz} Hz does not divide the {plant_hz} Hz plant rate")
    return int(round(ticks))


def sampled_pd_spectral_radius(kp, kd, rate_hz):
    T = 1.0 / rate_hz
    Ad = np.array([[1.0, T], [0.0, 1.0]])  # expm([[0, 1], [0, 0]] T)
    Bd = np.array([[T**2 / 2], [T]])  # ∫ expm(A s) B ds over one hold
    return float(np.max(np.abs(scipy.linalg.eigvals(Ad - Bd @ np.array([[kp, kd]])))))


def kalman_update(x, P, z, R):
    K = P / (P + R)
    return x + K * (z - x), (1 - K) * P
