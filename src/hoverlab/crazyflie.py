"""Lab 1: export gains for an out-of-tree Crazyflie controller (C header + JSON).

The firmware's ``controllerOutOfTree(control_t*, const setpoint_t*, const sensorData_t*, const state_t*,
tick)`` can write ``control->controlMode = controlModeForceTorque`` with ``thrustSi`` (N) and
``torqueX/Y/Z`` (N*m), so an SI gain is usable directly once the state is in SI units. The firmware's
``state_t`` reports attitude in degrees and ``sensorData_t`` the gyro in deg/s, hence the conversions
written into the files.
"""

from __future__ import annotations

import json
import os
import pathlib
import warnings

import numpy as np

from ._io import write_atomically
from ._validate import HoverlabError, as_matrix, as_vector, describe, scalar
from .analysis import linearize
from .control import ActuatorLimitWarning, actuator_demand
from .models import Quadrotor
from .sim import c2d

#: the Crazyflie firmware's main loop rate (RATE_MAIN_LOOP), Hz; controller rates must divide it
FIRMWARE_MAIN_LOOP_HZ = 1000

#: the default region |e_i| <= x_max_i of the export's Bryson weights and actuator check: position (m), velocity
#: (m/s), rotation vector (rad: roll, pitch 0.3, yaw 0.5), angular rate (rad/s)
DEFAULT_X_MAX = (0.3, 0.3, 0.3, 1.0, 1.0, 1.0, 0.3, 0.3, 0.5, 3.0, 3.0, 3.0)

#: Förster (2015), eq. 3.4: thrust of one motor (N) as a function of the PWM command 0..65535
PWM_TO_THRUST = (2.130295e-11, 1.032633e-6, 5.484560e-4)


def c_float(value: float) -> str:
    """A C float literal: ``0`` -> ``0.0f``, ``1e-05`` -> ``1e-05f`` (``0f`` is not valid C)."""
    text = f"{float(value):.9g}"
    if not any(ch in text for ch in ".en"):  # n: nan/inf are refused before this point
        text += ".0"
    return text + "f"


def cascade_gains() -> dict[str, float]:
    """The default gains of hoverlab's cascaded PID (read from the controllers' signatures), in
    acceleration units: position ``m/s^2 per m`` (kp), ``per m*s`` (ki), ``per m/s`` (kd); attitude
    ``rad/s per rad`` (kp_att) and ``rad/s^2 per rad/s`` (kp_rate). Multiply by mass / inertia for N, N*m."""
    import inspect

    from .control import AttitudeController, PositionController

    pos = inspect.signature(PositionController).parameters
    att = inspect.signature(AttitudeController).parameters
    return {"pos_kp": pos["kp"].default, "pos_ki": pos["ki"].default, "pos_kd": pos["kd"].default,
            "pos_rate_hz": pos["rate_hz"].default, "tilt_max_rad": pos["tilt_max"].default,
            "att_kp": att["kp_att"].default, "rate_kp": att["kp_rate"].default, "rate_ki": att["ki_rate"].default,
            "att_rate_hz": att["rate_hz"].default}


def _wrench_gain(model: Quadrotor, K_rotor: np.ndarray) -> np.ndarray:
    """A rotor-thrust gain (4x12) as a gain on ``[F, tau_x, tau_y, tau_z]``."""
    return model.mixer_matrix @ K_rotor


def export_lqr(path_stem, model: Quadrotor, K: np.ndarray, rate_hz: float = 500.0, x_max=None,
               force: bool = False, pid_gains: dict | None = None) -> tuple[pathlib.Path, pathlib.Path]:
    """Write ``<stem>.h`` and ``<stem>.json`` with the LQR gain for the 3D quadrotor's 12-D error state.

    The gain is exported as ``[thrustSi, torqueX, torqueY, torqueZ] = wrench_hover - K_wrench @ e`` with
    ``e = [p - p_ref (m), v (m/s), r (rad, rotation vector ~ roll, pitch, yaw for small angles),
    w (rad/s)]``. The firmware holds each command for ``1/rate_hz`` s, so ``K`` should be the sampled-data
    LQR of that period (``lqr(A, B, Q, R, dt=1/rate_hz)``, what ``hoverlab export`` designs). Two checks
    must pass, or the export is refused unless ``force``: the loop sampled at ``rate_hz`` (ZOH) is stable,
    and the actuator-realism check over ``x_max`` (default :data:`DEFAULT_X_MAX`).
    """
    if not isinstance(model, Quadrotor):
        raise HoverlabError(f"model must be the 3D Quadrotor (12-D error state), got "
                            f"{getattr(model, 'name', None) or describe(model)}", "model")
    if not isinstance(path_stem, (str, os.PathLike)) or not str(path_stem):
        raise HoverlabError(f"path_stem must be a file path without suffix (str or pathlib.Path), got "
                            f"{describe(path_stem)}", "path_stem")
    K = as_matrix("K", K, (4, 12), what=" (rotor thrusts x error state)")
    rate_hz = scalar("rate_hz", rate_hz, unit="Hz", low=0.0, low_open=True)
    if rate_hz != round(rate_hz) or FIRMWARE_MAIN_LOOP_HZ % round(rate_hz):
        valid = [r for r in range(FIRMWARE_MAIN_LOOP_HZ, 0, -1) if FIRMWARE_MAIN_LOOP_HZ % r == 0][:10]
        raise HoverlabError(f"rate_hz must be a whole number of Hz that divides the firmware's {FIRMWARE_MAIN_LOOP_HZ} "
                            f"Hz main loop (RATE_DO_EXECUTE), e.g. {', '.join(map(str, valid))}, got {rate_hz:g}",
                            "rate_hz")
    x_eq, u_eq = model.equilibrium()
    x_max = np.array(DEFAULT_X_MAX) if x_max is None else \
        as_vector("x_max", x_max, 12, what=" (largest error of each state: m, m/s, rad, rad/s)")
    if np.any(x_max <= 0):
        raise HoverlabError(f"x_max must be > 0 for every state (m, m/s, rad, rad/s), got {x_max}", "x_max")
    if pid_gains is not None:
        if not isinstance(pid_gains, dict):
            raise HoverlabError(f"pid_gains must be a dict name -> gain, got {describe(pid_gains)}", "pid_gains")
        pid_gains = {str(k): scalar(f"pid_gains[{k!r}]", v) for k, v in pid_gains.items()}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ActuatorLimitWarning)
        demand = actuator_demand(K, x_max, u_eq, model.u_min, model.u_max, model.input.names, warn=False)
    if not demand.feasible and not force:
        raise HoverlabError(f"refusing to export: {demand.message()} (pass force=True to export anyway)")
    A, B = linearize(model, error_state=True)
    eig = np.linalg.eigvals(A - B @ K)
    Ad, Bd = c2d(A, B, 1.0 / rate_hz)
    eig_sampled = np.linalg.eigvals(Ad - Bd @ K)
    radius = float(np.max(np.abs(eig_sampled)))
    if radius >= 1.0 and not force:
        raise HoverlabError(f"refusing to export: K does not stabilize the loop sampled at {rate_hz:g} Hz (spectral "
                            f"radius of Ad - Bd K = {radius:.4g} >= 1); design it for that period with "
                            f"lqr(A, B, Q, R, dt=1/{rate_hz:g}) or raise rate_hz (pass force=True to export anyway)",
                            "K")
    Kw = _wrench_gain(model, K)
    Kw[np.abs(Kw) < 1e-9 * np.abs(Kw).max()] = 0.0  # round-off of exact zeros, for a readable header
    p = model.params
    doc = {
        "format": "hoverlab-crazyflie-gains/1",
        "controller": "LQR about hover, controlModeForceTorque",
        "loop_rate_hz": rate_hz,
        "state_order": list(model.error_state.names),
        "state_units": list(model.error_state.units),
        "output_order": ["thrustSi", "torqueX", "torqueY", "torqueZ"],
        "output_units": ["N", "N*m", "N*m", "N*m"],
        "law": "out = hover - K_wrench @ e, e = state error in SI units (see state_order)",
        "hover": [float(p.hover_thrust), 0.0, 0.0, 0.0],
        "K_wrench": Kw.tolist(),
        "K_rotor": K.tolist(),
        "closed_loop_eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
        "sampled_loop": {"dt_s": 1.0 / rate_hz, "spectral_radius": radius,
                         "eigenvalues": [[float(z.real), float(z.imag)] for z in eig_sampled]},
        "actuator_demand": demand.as_dict(),
        "firmware_conversions": {
            "attitude": "state->attitude is in degrees (pitch sign inverted in the legacy convention); "
                        "use state->attitudeQuaternion and convert to a rotation vector in rad",
            "gyro": "sensors->gyro is in deg/s: multiply by pi/180 to get rad/s",
            "thrust_pwm_per_motor": {"formula": "f[N] = a*pwm^2 + b*pwm + c (Forster 2015)",
                                     "a": PWM_TO_THRUST[0], "b": PWM_TO_THRUST[1], "c": PWM_TO_THRUST[2]},
        },
        "vehicle": {"mass_kg": float(p.mass), "arm_m": float(p.arm), "ixx": float(p.ixx), "iyy": float(p.iyy),
                    "izz": float(p.izz), "rotor_thrust_max_N": float(p.rotor_thrust_max)},
        "pid_gains": pid_gains,
    }
    stem = pathlib.Path(path_stem)
    json_path, header_path = stem.with_suffix(".json"), stem.with_suffix(".h")
    json_text = json.dumps(doc, indent=2, allow_nan=False)
    rows = ",\n".join("  {" + ", ".join(c_float(v) for v in row) + "}" for row in Kw)
    pid_lines = ""
    if pid_gains:
        pid_lines = "\n".join(f"#define HOVERLAB_PID_{k.upper()} {c_float(v)}" for k, v in pid_gains.items()) + "\n"
    header_text = (f"""/* Generated by hoverlab: LQR hover gain for an out-of-tree Crazyflie controller.
 *
 * Use with control->controlMode = controlModeForceTorque:
 *   [thrustSi, torqueX, torqueY, torqueZ] = HOVERLAB_HOVER - HOVERLAB_K * e
 * e (SI units) = {{{', '.join(f'{n} [{u}]' for n, u in zip(model.error_state.names, model.error_state.units))}}}
 * r is the rotation vector of the attitude (rad), ~ (roll, pitch, yaw) for small angles.
 * The firmware gives attitude in degrees and the gyro in deg/s: convert with M_PI_F/180.
 * Run at {rate_hz:g} Hz (RATE_DO_EXECUTE(HOVERLAB_RATE_HZ, tick)); sampled at that rate with the command
 * held between updates, the loop's spectral radius is {radius:.6f}.
 * Worst-case rotor demand over the checked region: {np.max(demand.ratio):.3g}x the available range.
 */
#pragma once
#define HOVERLAB_RATE_HZ {int(round(rate_hz))}
#define HOVERLAB_STATE_DIM 12
#define HOVERLAB_INPUT_DIM 4
static const float HOVERLAB_HOVER[4] = {{{c_float(p.hover_thrust)}, 0.0f, 0.0f, 0.0f}};
static const float HOVERLAB_K[4][12] = {{
{rows}
}};
{pid_lines}""")
    # the header and its JSON are one pair: both land, or neither changes (no mismatched pair on failure)
    write_atomically({json_path: json_text, header_path: header_text})
    return header_path, json_path
