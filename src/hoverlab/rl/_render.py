"""A small side view of the planar quadrotor as an RGB array (for ``render_mode="rgb_array"``)."""

from __future__ import annotations

import numpy as np


def render_planar(x, task, size: int = 240) -> np.ndarray:
    """An ``(size, size, 3)`` uint8 image: the vehicle (for the 3D task, its x-z projection) and the target."""
    img = np.full((size, size, 3), 255, np.uint8)
    span = 2 * task.position_limit

    def pixel(y, z):
        return (int(np.clip((0.5 - z / span) * size, 0, size - 1)), int(np.clip((0.5 + y / span) * size, 0, size - 1)))

    ref = task.target(getattr(task, "t", 0.0))[0]
    r, c = pixel(ref[0], ref[1] if ref.size == 6 else ref[2])
    img[max(r - 2, 0):r + 3, max(c - 2, 0):c + 3] = (220, 40, 40)
    if x.size == 6:
        y, z, th = x[0], x[1], x[2]
    else:
        y, z = x[0], x[2]
        th = 2 * np.arctan2(x[8], x[6])  # pitch-like angle of the x-z projection
    half = 0.15 * span / 2
    for s in np.linspace(-1, 1, 41):
        rr, cc = pixel(y + s * half * np.cos(th), z + s * half * np.sin(th))
        img[max(rr - 1, 0):rr + 2, max(cc - 1, 0):cc + 2] = (30, 60, 160)
    return img
