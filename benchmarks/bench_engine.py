"""The engine against a C kernel of the same work, written and compiled here in the same run.

Work: N planar quadrotors, each with its own parameters (structure-of-arrays, vehicle index innermost),
``u = clip(u_hover - K x, 0, f_max)`` then one RK4 or Euler step, f64, one thread. The C kernel is one fused
loop per integrator (written so that gcc vectorizes it, sine and cosine through glibc's libmvec), compiled
with ``cc -O3 -march=native -ffast-math`` (no compiler: that column is skipped with the reason). Also: one
vehicle (N = 1, the per-step cost inside the compiled loop and per Python call), single Gymnasium envs
against CartPole-v1 through ``gym.make``, and the 3D vector env at the attitude level. Medians of repeats;
``OPENBLAS_NUM_THREADS=1``. ``python benchmarks/bench_engine.py [--quick]``.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

C_SOURCE = r"""
#include <math.h>
/* One physics step of every vehicle; restrict pointers per row so gcc vectorizes the loop (with glibc's
   libmvec for sin). cos(x) is written sin(x + pi/2): gcc would otherwise fuse sin and cos into sincos,
   which it cannot vectorize. COS_SIN(th) gives both. */
#define PIO2 1.5707963267948966
#define PARAMS long n, double dt, const double *restrict K, \
  double *restrict Y, double *restrict Z, double *restrict TH, double *restrict VY, double *restrict VZ, \
  double *restrict OM, const double *restrict M, const double *restrict I, const double *restrict D, \
  const double *restrict G, const double *restrict H, const double *restrict FM
#define LOAD \
  double y = Y[i], z = Z[i], th = TH[i], vy = VY[i], vz = VZ[i], om = OM[i]; \
  double f1 = fmin(fmax(H[i] - (K[0]*y + K[1]*z + K[2]*th + K[3]*vy + K[4]*vz + K[5]*om), 0.0), FM[i]); \
  double f2 = fmin(fmax(H[i] - (K[6]*y + K[7]*z + K[8]*th + K[9]*vy + K[10]*vz + K[11]*om), 0.0), FM[i]); \
  double T = (f1 + f2) / M[i], al = (f2 - f1) * D[i] / I[i], g = G[i];

static void euler_step(PARAMS) {
  for (long i = 0; i < n; i++) {
    LOAD
    double s = sin(th), c = sin(th + PIO2);
    Y[i] = y + dt*vy; Z[i] = z + dt*vz; TH[i] = th + dt*om;
    VY[i] = vy - dt*T*s; VZ[i] = vz + dt*(T*c - g); OM[i] = om + dt*al;
  }
}

static void rk4_step(PARAMS) {
  for (long i = 0; i < n; i++) {
    LOAD
    double h2 = 0.5*dt;
    double a1y = -T*sin(th), a1z = T*sin(th + PIO2) - g;
    double th2 = th + h2*om, vy2 = vy + h2*a1y, vz2 = vz + h2*a1z, om2 = om + h2*al;
    double a2y = -T*sin(th2), a2z = T*sin(th2 + PIO2) - g;
    double th3 = th + h2*om2, vy3 = vy + h2*a2y, vz3 = vz + h2*a2z, om3 = om + h2*al;
    double a3y = -T*sin(th3), a3z = T*sin(th3 + PIO2) - g;
    double th4 = th + dt*om3, vy4 = vy + dt*a3y, vz4 = vz + dt*a3z, om4 = om + dt*al;
    double a4y = -T*sin(th4), a4z = T*sin(th4 + PIO2) - g;
    double s6 = dt/6.0;
    Y[i] = y + s6*(vy + 2*(vy2 + vy3) + vy4); Z[i] = z + s6*(vz + 2*(vz2 + vz3) + vz4);
    TH[i] = th + s6*(om + 2*(om2 + om3) + om4);
    VY[i] = vy + s6*(a1y + 2*(a2y + a3y) + a4y); VZ[i] = vz + s6*(a1z + 2*(a2z + a3z) + a4z);
    OM[i] = om + dt*al;
  }
}

#define ROWS(X, P) n, dt, K, X, X + n, X + 2*n, X + 3*n, X + 4*n, X + 5*n, P, P + n, P + 2*n, P + 3*n, P + 4*n, P + 5*n
void planar_euler(double *X, const double *P, const double *K, long n, long steps, double dt) {
  for (long s = 0; s < steps; s++) euler_step(ROWS(X, P));
}
void planar_rk4(double *X, const double *P, const double *K, long n, long steps, double dt) {
  for (long s = 0; s < steps; s++) rk4_step(ROWS(X, P));
}
"""


def compile_c():
    """The C kernel as a ctypes library, or ``(None, reason)``."""
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        return None, "no C compiler (cc) on PATH"
    folder = tempfile.mkdtemp(prefix="hoverlab-bench-")
    src, lib = os.path.join(folder, "kernel.c"), os.path.join(folder, "kernel.so")
    with open(src, "w") as f:
        f.write(C_SOURCE)
    res = subprocess.run([cc, "-O3", "-march=native", "-ffast-math", "-shared", "-fPIC", "-o", lib, src, "-lm"],
                         capture_output=True, text=True)
    if res.returncode != 0:
        return None, f"cc failed: {res.stderr.strip()[:200]}"
    dll = ctypes.CDLL(lib)
    for name in ("planar_euler", "planar_rk4"):
        fn = getattr(dll, name)
        fn.argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_long, ctypes.c_long, ctypes.c_double]
    return dll, f"{cc} -O3 -march=native -ffast-math"


def problem(n, seed=0):
    from hoverlab.models import PlanarQuadrotorParams

    rng = np.random.default_rng(seed)
    p = PlanarQuadrotorParams.crazyflie()
    X = rng.normal(size=(6, n)) * 0.01
    P = np.empty((6, n))
    P[0] = p.mass * rng.uniform(0.9, 1.1, n)
    P[1] = p.inertia * rng.uniform(0.9, 1.1, n)
    P[2], P[3] = p.arm, p.gravity
    P[4] = P[0] * p.gravity / 2
    P[5] = p.rotor_thrust_max
    K = np.array([[-0.3, 0.5, 0.4, -0.1, 0.2, 0.01], [0.3, 0.5, -0.4, 0.1, 0.2, -0.01]])
    return X, P, K


def median_rate(fn, work, repeats):
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(work / (time.perf_counter() - t0))
    return statistics.median(samples)


def kernel_table(quick):
    from hoverlab.engine import planar_feedback_rollout

    dll, how = compile_c()
    n, steps, repeats = 65536, (10 if quick else 40), (3 if quick else 7)
    rows = []
    for method, code, cname in (("rk4", 2, "planar_rk4"), ("euler", 0, "planar_euler")):
        X0, P, K = problem(n)
        X = X0.copy()
        planar_feedback_rollout(X, P, K, 1, code, 1e-3)  # compile (or load the cache)
        ours = median_rate(lambda: planar_feedback_rollout(X, P, K, steps, code, 1e-3), n * steps, repeats)
        theirs = None
        if dll is not None:
            Xc = X0.copy()
            f = getattr(dll, cname)
            theirs = median_rate(lambda: f(Xc.ctypes.data, P.ctypes.data, K.ctypes.data, n, steps, 1e-3), n * steps,
                                 repeats)
            # same numbers: run both from the same start
            Xa, Xb = X0.copy(), X0.copy()
            planar_feedback_rollout(Xa, P, K, 10, code, 1e-3)
            f(Xb.ctypes.data, P.ctypes.data, K.ctypes.data, n, 10, 1e-3)
            assert np.max(np.abs(Xa - Xb)) < 1e-12, "the C kernel and the engine disagree"
        rows.append((method, ours, theirs))
    print(f"planar feedback + clip, f64, N = {n}, 1 thread, {steps} steps x {repeats} repeats (median); C: {how}")
    print(f"{'method':8s} {'hoverlab M/s':>14s} {'C kernel M/s':>14s} {'hoverlab / C':>13s}")
    for method, ours, theirs in rows:
        c = f"{theirs / 1e6:14.1f}" if theirs else f"{'skipped':>14s}"
        r = f"{ours / theirs:13.2f}" if theirs else f"{'-':>13s}"
        print(f"{method:8s} {ours / 1e6:14.1f} {c} {r}")
    return rows


def single_vehicle(quick):
    from hoverlab.engine import VehicleBatch, planar_feedback_rollout
    from hoverlab.models import PlanarQuadrotorParams

    X, P, K = problem(1)
    steps = 20000 if quick else 100000
    planar_feedback_rollout(X, P, K, 10, 2, 1e-3)
    inner = median_rate(lambda: planar_feedback_rollout(X, P, K, steps, 2, 1e-3), steps, 5)
    calls = 2000 if quick else 20000
    per_call = median_rate(lambda: [planar_feedback_rollout(X, P, K, 1, 2, 1e-3) for _ in range(calls)], calls, 5)
    b = VehicleBatch("planar", 1, PlanarQuadrotorParams.crazyflie(), "motors", physics_hz=200.0, control_hz=100.0)
    a = np.zeros((1, 2))
    b.step(a)
    batch_call = median_rate(lambda: [b.step(a) for _ in range(calls)], calls, 5)
    print(f"N = 1: RK4 step inside the compiled loop {1e6 / inner:.3f} us; one Python call of one step "
          f"{1e6 / per_call:.2f} us; VehicleBatch.step (2 RK4 substeps + cost) {1e6 / batch_call:.2f} us")
    return 1e6 / inner, 1e6 / per_call


def env_table(quick):
    import gymnasium as gym

    import hoverlab  # noqa: F401  (registers the ids)

    steps = 3000 if quick else 20000

    def us_per_step(env_id):
        env = gym.make(env_id)
        a = 1 if env_id.startswith("CartPole") else np.zeros(env.action_space.shape, np.float32)
        env.reset(seed=0)
        for _ in range(200):
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()

        def run():
            for _ in range(steps):
                _, _, te, tr, _ = env.step(a)
                if te or tr:
                    env.reset()
        return 1e6 / median_rate(run, steps, 5)

    ids = ["CartPole-v1", "hoverlab/PlanarHover-v0", "hoverlab/PlanarHoverAttitude-v0", "hoverlab/QuadHover-v0",
           "hoverlab/QuadHoverAttitude-v0"]
    t = {k: us_per_step(k) for k in ids}
    print("single env via gym.make (median of 5), us/step:")
    for k in ids:
        print(f"  {k:34s} {t[k]:7.2f}")
    print(f"  planar motors / CartPole = {t[ids[1]] / t[ids[0]]:.2f} (goal <= 0.5); attitude / motors = "
          f"{t[ids[2]] / t[ids[1]]:.2f} (goal <= 2); 3D motors / CartPole = {t[ids[3]] / t[ids[0]]:.2f} (goal <= 1)")
    return t


def vector_table(quick):
    import gymnasium as gym

    import hoverlab  # noqa: F401

    n = 4096
    print(f"vector env N = {n} (Numba threads: {_threads()}):")
    for env_id in ("hoverlab/QuadHoverAttitude-v0", "hoverlab/QuadHover-v0"):
        env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
        env.reset(seed=0)
        a = np.zeros((n,) + env.single_action_space.shape)
        env.step(a)
        steps = 10 if quick else 40
        rate = median_rate(lambda: [env.step(a) for _ in range(steps)], n * steps, 3 if quick else 5)
        hz = env.unwrapped.task.control_hz
        print(f"  {env_id:32s} {rate / 1e6:6.3f} M steps/s at {hz:g} Hz = {rate / hz:8.0f} simulated s per wall s")


def _threads():
    try:
        import numba

        return numba.get_num_threads()
    except ImportError:
        return "no numba"


def main(quick: bool = False):
    from hoverlab.engine import JIT_ENABLED

    print(f"engine compiled: {JIT_ENABLED}")
    kernel_table(quick)
    single_vehicle(quick)
    env_table(quick)
    vector_table(quick)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
