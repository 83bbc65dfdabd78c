"""Draw a flight: position vs setpoint, attitude, rotor thrusts."""

from __future__ import annotations


from ._loop import FlightLog


def plot_flight(log: FlightLog, path=None, title: str = "", vehicle: int = 0):
    """Figure with position (and waypoints), attitude (and setpoint), and rotor thrusts; saved to
    ``path`` when given. For a batched log, ``vehicle`` picks which one to draw."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    def pick(v):
        return v[:, vehicle] if v.ndim > 2 else v

    t, x = log["x"]
    x = pick(x)
    names = log.series["x"].names
    planar = len(names) == 6
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    pos_names = ("y", "z") if planar else ("px", "py", "pz")
    for n in pos_names:
        axes[0].plot(t, x[:, names.index(n)], label=n)
    if "waypoint" in log.series:
        tw, w = log["waypoint"]
        w = pick(w)
        for i in range(min(w.shape[-1], len(pos_names))):
            axes[0].step(tw, w[:, i], where="post", ls="--", color=f"C{i}", alpha=0.6)
    axes[0].set_ylabel("position [m]")
    axes[0].legend(loc="best", fontsize=8)
    if planar:
        axes[1].plot(t, x[:, 2], label="theta")
    else:
        from ..models import quat_to_euler

        for i, (n, a) in enumerate(zip(("roll", "pitch", "yaw"), quat_to_euler(x[:, 6:10]))):
            axes[1].plot(t, a, label=n)
    if "attitude_sp" in log.series:
        ts, sp = log["attitude_sp"]
        sp = pick(sp)
        for i in range(1, sp.shape[-1]):
            axes[1].step(ts, sp[:, i], where="post", ls="--", color=f"C{i - 1}", alpha=0.6)
    axes[1].set_ylabel("attitude [rad]")
    axes[1].legend(loc="best", fontsize=8)
    if "u" in log.series:
        tu, u = log["u"]
        u = pick(u)
        for i, n in enumerate(log.series["u"].names):
            axes[2].plot(tu, u[:, i], label=n)
    axes[2].set_ylabel("rotor thrust [N]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
