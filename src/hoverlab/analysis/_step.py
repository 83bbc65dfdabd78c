"""Step-response metrics, and a step response whose horizon grows until the response has settled."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .._validate import HoverlabError, ShapeError, as_array, as_matrix, integer, scalar
from ..sim import c2d
from ._stability import StabilityClass, classify


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of a response from ``y0`` towards ``final``. Times in s, overshoot in %."""

    final: float  #: the value the response settles to
    overshoot: float  #: % of the step size beyond the final value (0 if none)
    rise_time: float  #: 10 % -> 90 % of the step, s (nan if never reached)
    settling_time: float  #: last time outside the +-band around the final value, s (inf if unsettled)
    peak: float
    peak_time: float  #: s
    steady_state_error: float  #: reference - final (nan without a reference)
    settled: bool  #: the response was inside the band at the end of the horizon

    def as_dict(self):
        return asdict(self)


def _crossing(t, y, level, start=0):
    """First time after index ``start`` at which ``y`` reaches ``level`` (linear interpolation)."""
    idx = np.nonzero(y[start:] >= level)[0]
    if idx.size == 0:
        return np.nan
    k = start + idx[0]
    if k == 0:
        return float(t[0])
    y0, y1 = y[k - 1], y[k]
    return float(t[k - 1] + (level - y0) / (y1 - y0) * (t[k] - t[k - 1]))


def step_metrics(t, y, final: float | None = None, reference: float | None = None, band: float = 0.02,
                 y0: float | None = None) -> StepMetrics:
    """Metrics of a sampled response ``y(t)``.

    ``final`` defaults to the last sample (pass the DC gain when known); ``band`` is the settling
    band as a fraction of the step size ``|final - y0|``.
    """
    t = as_array("t", t, what=" (s)")
    y = as_array("y", y)
    if t.ndim != 1 or y.shape != t.shape or t.size < 3:
        raise ShapeError(f"t and y must be 1-D of the same length >= 3, got {t.shape} and {y.shape}", "y")
    if np.any(np.diff(t) <= 0):
        raise HoverlabError("t must be strictly increasing times (s)", "t")
    band = scalar("band", band, low=0.0, high=1.0, low_open=True, high_open=True)
    y0 = float(y[0]) if y0 is None else scalar("y0", y0)
    yf = float(y[-1]) if final is None else scalar("final", final)
    reference = None if reference is None else scalar("reference", reference)
    size = yf - y0
    if size == 0:
        raise HoverlabError(f"y must change over the step: the response has zero step size (final == initial = {yf:g}); "
                            f"metrics are undefined", "y")
    # work with a rising response from 0 to 1
    s = (y - y0) / size
    k_peak = int(np.argmax(s))
    s_peak, t_peak = float(s[k_peak]), float(t[k_peak])
    if 0 < k_peak < len(t) - 1 and np.allclose(np.diff(t[k_peak - 1:k_peak + 2]), t[k_peak] - t[k_peak - 1]):
        # the sampled maximum misses the true peak by up to half a step: fit a parabola through it
        a, b, c = s[k_peak - 1], s[k_peak], s[k_peak + 1]
        curv = a - 2 * b + c
        if curv < 0:
            shift = 0.5 * (a - c) / curv
            s_peak = float(b - 0.25 * (a - c) * shift)
            t_peak = float(t[k_peak] + shift * (t[k_peak] - t[k_peak - 1]))
    overshoot = max(0.0, (s_peak - 1.0) * 100.0)
    t10 = _crossing(t, s, 0.1)
    t90 = _crossing(t, s, 0.9)
    outside = np.nonzero(np.abs(s - 1.0) > band)[0]
    if outside.size == 0:
        settling = float(t[0])
    elif outside[-1] == len(t) - 1:
        settling = np.inf
    else:
        k = outside[-1]
        # interpolate where |s - 1| comes back inside the band
        e0, e1 = abs(s[k] - 1) - band, abs(s[k + 1] - 1) - band
        settling = float(t[k] + e0 / (e0 - e1) * (t[k + 1] - t[k]))
    sse = np.nan if reference is None else float(reference - yf)
    return StepMetrics(yf, float(overshoot), float(t90 - t10), settling, y0 + s_peak * size, t_peak,
                       sse, bool(np.isfinite(settling)))


@dataclass(frozen=True)
class StepResponse:
    t: np.ndarray  #: s
    y: np.ndarray
    metrics: StepMetrics
    horizon_doublings: int  #: how often the horizon was extended before the response settled


def step_response(A, B, C=None, D=None, input_index: int = 0, output_index: int = 0, band: float = 0.02,
                  T: float | None = None, points: int = 4000, max_doublings: int = 20) -> StepResponse:
    """Unit-step response of ``x_dot = A x + B u``, ``y = C x + D u``, simulated exactly (ZOH is exact
    for a step). For a stable system the final value is the DC gain ``D - C A^-1 B`` and the horizon
    doubles until the response has stayed in the band over the last half of it."""
    A = as_matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ShapeError(f"A must be square (n x n, 1/s), got {A.shape[0]}x{A.shape[1]}", "A")
    B = as_array("B", B)
    B = B[:, None] if B.ndim == 1 else B
    if B.ndim != 2 or B.shape[0] != n:
        raise ShapeError(f"B must have {n} rows (A is {n}x{n}), got shape {B.shape}", "B")
    input_index = integer("input_index", input_index, low=0, high=B.shape[1] - 1, what=" (a column of B)")
    B = B[:, [input_index]]
    C_full = np.eye(n) if C is None else as_array("C", C)
    C_full = C_full[None] if C_full.ndim == 1 else C_full
    if C_full.ndim != 2 or C_full.shape[1] != n:
        raise ShapeError(f"C must have {n} columns (A is {n}x{n}), got shape {C_full.shape}", "C")
    output_index = integer("output_index", output_index, low=0, high=C_full.shape[0] - 1,
                           what=" (a row of C, or a state when C is None)")
    C = C_full[[output_index]]
    D = 0.0 if D is None else float(as_array("D", D).ravel()[0])
    band = scalar("band", band, low=0.0, high=1.0, low_open=True, high_open=True)
    points = integer("points", points, low=10, high=10_000_000)
    max_doublings = integer("max_doublings", max_doublings, low=0, high=60)
    if T is not None:
        T = scalar("T", T, unit="s", low=0.0, low_open=True)
    eig = np.linalg.eigvals(A)
    stable = classify(A) is StabilityClass.ASYMPTOTICALLY_STABLE
    if stable:
        final = float(D - (C @ np.linalg.solve(A, B))[0, 0])
        slow = 1.0 / np.min(np.abs(eig.real))
        T = 10.0 * slow if T is None else T
    else:
        final = None
        T = 10.0 / max(np.min(np.abs(eig[np.abs(eig) > 0])), 1e-3) if T is None and np.any(eig != 0) else (T or 10.0)
    doublings = 0
    while True:
        dt = T / points
        Ad, Bd = c2d(A, B, dt)
        x = np.zeros((n, 1))
        ys = np.empty(points + 1)
        ys[0] = D * 0.0 + (C @ x)[0, 0]
        for k in range(points):
            x = Ad @ x + Bd
            ys[k + 1] = (C @ x)[0, 0] + D
        t = dt * np.arange(points + 1)
        if not stable:
            # no final value exists: only the peak is meaningful
            k = int(np.argmax(np.abs(ys)))
            nan = float("nan")
            metrics = StepMetrics(nan, nan, nan, np.inf, float(ys[k]), float(t[k]), nan, False)
            return StepResponse(t, ys, metrics, doublings)
        metrics = step_metrics(t, ys, final=final, band=band, reference=1.0)
        if metrics.settled and metrics.settling_time <= 0.5 * T or doublings >= max_doublings:
            return StepResponse(t, ys, metrics, doublings)
        T *= 2.0
        doublings += 1
