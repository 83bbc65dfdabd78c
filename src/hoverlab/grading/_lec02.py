"""Lecture 2 exercises: A, B at hover, thrust to hold height when tilted, Euler's free-fall error."""

import numpy as np

from ..analysis import linearize
from ..models import PlanarQuadrotor, PlanarQuadrotorParams
from ..sim import simulate
from ._core import Exercise, Wrong, close


def check_jacobians(fn):
    for params in (PlanarQuadrotorParams.seed(), PlanarQuadrotorParams(mass=0.5, inertia=2e-3, arm=0.2, gravity=9.81,
                                                                           rotor_thrust_max=5.0)):
        A_ref, B_ref = linearize(PlanarQuadrotor(params))
        out = fn(params.mass, params.inertia, params.arm, params.gravity)
        if not isinstance(out, tuple) or len(out) != 2:
            raise Wrong(f"hover_jacobians must return (A, B), got {type(out).__name__}")
        close("A", out[0], A_ref, atol=1e-9, hint="A = ∂f/∂x at hover; remember A[3, 2] = ∂(−F sinθ/m)/∂θ = −g")
        close("B", out[1], B_ref, atol=1e-9, hint="B = ∂f/∂[F1, F2]: row vz gets 1/m each, row ω gets ∓d/I")
    return "A and B match hoverlab.analysis.linearize (complex-step Jacobian) for two vehicles"


def check_tilt(fn):
    for m, g, th in ((0.03, 9.81, 0.0), (0.03, 9.81, 0.3), (1.0, 9.81, 1.0)):
        close(f"tilt_thrust({m}, {g}, {th})", fn(m, g, th), m * g / np.cos(th),
              hint="only F cosθ holds the weight: F cosθ = m g")
    return "F = m g / cosθ"


def check_euler(fn):
    for T, dt in ((2.0, 1e-3), (1.0, 0.01)):
        model = PlanarQuadrotor(PlanarQuadrotorParams.seed())
        z = simulate(model, np.zeros(6), np.zeros(2), T=T, dt=dt, method="euler", clip=False).final[1]
        g = model.params.gravity
        close(f"euler_free_fall_error({g}, {T}, {dt})", fn(g, T, dt), z + 0.5 * g * T**2, rtol=1e-6,
              hint="sum the Euler steps: z_N = −g dt² N(N−1)/2, compare with −g T²/2 (sign: Euler falls less)")
    return "z_Euler − z_exact = g T dt / 2, as hoverlab's Euler gives"


EXERCISES = [
    Exercise(2, 1, "hover_jacobians", "suy ra A, B của quadrotor phẳng tại hover", check_jacobians),
    Exercise(2, 2, "tilt_thrust", "lực đẩy tổng để giữ độ cao khi nghiêng θ", check_tilt),
    Exercise(2, 3, "euler_free_fall_error", "sai số của Euler hiện khi rơi tự do", check_euler),
]
