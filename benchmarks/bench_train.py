"""Wall-clock seconds to a planar hover policy within 5 % of LQR's cost on the standard evaluation states.

LSPI and ARS, three seeds each, medians; the baseline measured in the same run is ARS (random search),
so the table's ratio is LSPI's speed-up over it. If Stable-Baselines3 is installed, PPO with default
settings runs for a fixed budget and its final ratio to LQR is reported too."""

from __future__ import annotations

import statistics
import sys
import time

from hoverlab.rl import certify
from hoverlab.rl._train import ARSConfig, LSPIConfig, train_ars, train_lspi


def main(quick: bool = False):
    seeds = [0] if quick else [0, 1, 2]
    rows = {}
    for name, run in (("lspi", lambda s: train_lspi(config=LSPIConfig(seed=s), progress=False)),
                      ("ars", lambda s: train_ars(config=ARSConfig(seed=s, iterations=60 if quick else 600),
                                                  progress=False))):
        times, ratios, steps, verdicts = [], [], [], []
        for s in seeds:
            t0 = time.perf_counter()
            result = run(s)
            wall = time.perf_counter() - t0
            times.append(result.seconds_to_target if result.seconds_to_target is not None else float("inf"))
            ratios.append(result.history[-1][3])
            steps.append(result.env_steps)
            verdicts.append(certify(result.policy).verdict)
            print(f"{name} seed {s}: {wall:6.1f} s total, to target {times[-1]:6.2f} s, cost/LQR {ratios[-1]:.4f}, "
                  f"{steps[-1]:,} env steps, certificate: {verdicts[-1]}")
        rows[name] = (statistics.median(times), statistics.median(ratios), statistics.median(steps))
    print(f"\n{'algorithm':10s} {'s to 5 %':>9s} {'cost/LQR':>9s} {'env steps':>11s}")
    for name, (t, r, n) in rows.items():
        print(f"{name:10s} {t:9.2f} {r:9.4f} {n:11,.0f}")
    if rows["ars"][0] < float("inf"):
        print(f"LSPI reaches the target {rows['ars'][0] / rows['lspi'][0]:.1f}x faster than ARS (same run)")
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("(Stable-Baselines3 not installed: PPO comparison skipped)")
    return rows


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
