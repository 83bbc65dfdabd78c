"""An animation of the planar quadrotor for the lecture notebooks."""

from __future__ import annotations

import numpy as np


def animate_planar(t, x, arm: float = 0.046, frames: int = 40, scale: float = 4.0, interval_ms: float | None = None):
    """A :class:`matplotlib.animation.FuncAnimation` of a planar quadrotor flying ``x``.

    ``t`` (s, shape ``(N,)``) and ``x`` (shape ``(N, 6)``: ``[y, z, theta, vy, vz, omega]`` in m, m, rad,
    m/s, m/s, rad/s) are a trajectory, e.g. ``traj.t, traj.x`` from :func:`hoverlab.sim.simulate`.
    ``frames`` samples are drawn (evenly in time); the body is drawn ``scale`` times its half-span ``arm``
    (m) so that it is visible. In a notebook: ``HTML(animate_planar(...).to_jshtml())``.
    """
    from matplotlib import animation

    from ._common import pyplot

    t = np.asarray(t, float)
    x = np.asarray(x, float)
    if t.ndim != 1 or x.ndim != 2 or x.shape[1] < 3 or x.shape[0] != t.shape[0]:
        raise ValueError(f"t must be (N,) and x (N, 6) with the same N, got t {t.shape}, x {x.shape}")
    if not np.all(np.isfinite(x[:, :3])):
        raise ValueError("x contains NaN or inf: the trajectory diverged; nothing sensible to animate")
    plt = pyplot()
    idx = np.linspace(0, len(t) - 1, max(2, int(frames))).astype(int)
    half = scale * arm
    pad = 2 * half + 0.1
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.set_xlim(x[:, 0].min() - pad, x[:, 0].max() + pad)
    ax.set_ylim(x[:, 1].min() - pad, x[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.plot(x[:, 0], x[:, 1], ":", color="0.6", lw=0.8, label="quỹ đạo")
    body, = ax.plot([], [], "-", color="C0", lw=3, label="thân")
    thrust, = ax.plot([], [], "-", color="C3", lw=1.5, label="trục lực đẩy")
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, va="top", fontsize=8)
    ax.legend(loc="lower right", fontsize=7)

    def draw(i):
        y, z, th = x[idx[i], :3]
        c, s = np.cos(th), np.sin(th)
        body.set_data([y - half * c, y + half * c], [z - half * s, z + half * s])
        thrust.set_data([y, y - 0.5 * half * s], [z, z + 0.5 * half * c])
        label.set_text(f"t = {t[idx[i]]:.2f} s, θ = {th:+.2f} rad")
        return body, thrust, label

    dt_ms = 1000 * (t[-1] - t[0]) / max(1, len(idx) - 1) if interval_ms is None else interval_ms
    anim = animation.FuncAnimation(fig, draw, frames=len(idx), interval=dt_ms, blit=True)
    plt.close(fig)
    return anim
