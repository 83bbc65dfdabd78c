"""Training UX shared by every trainer: a tqdm progress bar, periodic evaluation rows to CSV (and TensorBoard
when installed), and the learning-curve figure (cost / baseline against env steps and wall time)."""

from __future__ import annotations

import csv
import pathlib
import sys

COLUMNS = ("env_steps", "wall_s", "env_s", "eval_cost", "ratio_to_baseline", "crash_rate")


class TrainingLog:
    """Collects evaluation rows; writes ``progress.csv``, TensorBoard scalars and ``curve.png`` into ``out_dir``."""

    def __init__(self, out_dir, baseline_name: str, baseline_cost: float, total: int, progress=True, stream=None):
        self.out = pathlib.Path(out_dir) if out_dir else None
        self.baseline_name, self.baseline_cost = baseline_name, baseline_cost
        self.history = []
        self._csv = self._tb = self._bar = None
        if self.out:
            self.out.mkdir(parents=True, exist_ok=True)
            self._file = open(self.out / "progress.csv", "w", newline="")
            self._csv = csv.writer(self._file)
            self._csv.writerow(COLUMNS)
            try:
                from torch.utils.tensorboard import SummaryWriter

                self._tb = SummaryWriter(str(self.out / "tensorboard"))
            except ImportError:  # TensorBoard is optional
                self._tb = None
        if progress:
            try:
                from tqdm import tqdm

                self._bar = tqdm(total=total, unit="step", file=stream or sys.stderr, dynamic_ncols=True)
            except ImportError:
                self._bar = None
        self._done = 0

    def advance(self, steps: int):
        if self._bar is not None and steps > self._done:
            self._bar.update(min(steps, self._bar.total) - self._done)
            self._done = min(steps, self._bar.total)

    def row(self, steps, wall, env_s, cost, crash_rate=0.0) -> float:
        ratio = cost / self.baseline_cost
        r = (int(steps), float(wall), float(env_s), float(cost), float(ratio), float(crash_rate))
        self.history.append(r)
        if self._csv:
            self._csv.writerow(r)
            self._file.flush()
        if self._tb is not None:
            self._tb.add_scalar("eval/cost_over_baseline", ratio, steps)
            self._tb.add_scalar("eval/crash_rate", crash_rate, steps)
        if self._bar is not None:
            self._bar.set_postfix_str(f"cost/{self.baseline_name} {ratio:.3f}, crashes {100 * crash_rate:.0f} %")
        return ratio

    def seconds_to(self, target):
        for r in self.history:
            if r[4] <= 1 + target:
                return r[1]
        return None

    def close(self):
        if self._bar is not None:
            self._bar.close()
        if self._csv:
            self._file.close()
        if self._tb is not None:
            self._tb.close()
        if self.out and self.history:
            plot_curve(self.history, self.out / "curve.png", self.baseline_name)


def plot_curve(history, path, baseline_name="LQR"):
    """cost / baseline against env steps and wall time, log scale, headless."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = [h[0] for h in history]
    wall = [h[1] for h in history]
    ratio = [h[4] for h in history]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), sharey=True)
    for ax, x, label in ((axes[0], steps, "env steps"), (axes[1], wall, "wall time (s)")):
        ax.plot(x, ratio, marker="o")
        ax.axhline(1.0, color="k", lw=0.8, ls="--")
        ax.set_xlabel(label)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel(f"cost / {baseline_name} cost (-)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
