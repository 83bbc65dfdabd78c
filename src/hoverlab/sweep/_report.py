"""A sweep's summary (success rate, cost quantiles against the baseline, worst scenarios) and its
self-contained HTML page (figures as base64 PNG)."""

from __future__ import annotations

import base64
import html
import io
import pathlib

import numpy as np

from ._spec import SCENARIO_PARAMS

QUANTILES = (0.05, 0.5, 0.95)


def _wilson(k: int, n: int) -> tuple[float, float]:
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    return float(ci.low), float(ci.high)


def _rows(table, v):
    sel = table["variant"] == v
    order = np.argsort(table["episode"][sel], kind="stable")
    return {k: col[sel][order] for k, col in table.items()}


def summarize(result, worst: int = 5, table=None) -> dict:
    """Per policy: episodes, success rate (95 % Wilson interval), crash rate, cost quantiles, the
    per-scenario cost ratio to the baseline, and the ``worst`` scenarios (highest ratio, or cost)."""
    table = result.table() if table is None else table
    swept = result.spec.swept
    base = _rows(table, result.baseline) if result.baseline is not None else None
    out = []
    for v, policy in enumerate(result.policies):
        r = _rows(table, v)
        n = len(r["episode"])
        if n == 0:
            continue
        k = int(r["success"].sum())
        row = {"variant": v, "policy": policy.label(), "baseline": v == result.baseline, "episodes": n,
               "success_rate": k / n, "success_ci95": _wilson(k, n), "crash_rate": float(r["crashed"].mean()),
               "cost_quantiles": {f"p{round(q * 100)}": float(np.quantile(r["cost"], q)) for q in QUANTILES}}
        score = r["cost"]
        if base is not None and v != result.baseline:
            _, i, j = np.intersect1d(r["episode"], base["episode"], assume_unique=True, return_indices=True)
            ratio = r["cost"][i] / base["cost"][j]
            row["ratio_to_baseline"] = {f"p{round(q * 100)}": float(np.quantile(ratio, q)) for q in QUANTILES}
            row["baseline_success_rate"] = float(base["success"][j].mean())
            score = np.full(n, -np.inf)
            score[i] = ratio
        idx = np.argsort(-score, kind="stable")[:worst]
        row["worst"] = [{"episode": int(r["episode"][e]), "cost": float(r["cost"][e]),
                         "ratio": float(score[e]) if "ratio_to_baseline" in row else None,
                         "crashed": bool(r["crashed"][e]), "final_error": float(r["final_error"][e]),
                         **{p: float(r[p][e]) for p in swept}} for e in idx]
        out.append(row)
    return {"spec_digest": result.spec.digest(), "episodes_per_policy": result.spec.episodes,
            "swept": swept, "baseline": result.policies[result.baseline].label() if result.baseline is not None
            else None, "policies": out}


def summary_table(summary: dict) -> str:
    """The summary as a fixed-width text table for the terminal."""
    head = f"{'policy':<28s} {'episodes':>9s} {'success':>17s} {'crash':>6s} {'cost p50':>9s} {'cost p95':>9s} " \
           f"{'ratio p50':>9s} {'ratio p95':>9s}"
    lines = [head, "-" * len(head)]
    for p in summary["policies"]:
        lo, hi = p["success_ci95"]
        ratio = p.get("ratio_to_baseline")
        name = p["policy"] + (" *" if p["baseline"] else "")
        lines.append(f"{name[:28]:<28s} {p['episodes']:>9d} {p['success_rate']:>6.1%} [{lo:.2f},{hi:.2f}] "
                     f"{p['crash_rate']:>6.1%} {p['cost_quantiles']['p50']:>9.3g} {p['cost_quantiles']['p95']:>9.3g} "
                     + (f"{ratio['p50']:>9.3g} {ratio['p95']:>9.3g}" if ratio else f"{'-':>9s} {'-':>9s}"))
    if summary["baseline"]:
        lines.append(f"* baseline ({summary['baseline']}); ratio = cost / baseline cost on the same scenario")
    return "\n".join(lines)


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def _bins(x: np.ndarray, nbins: int = 10):
    values = np.unique(x)
    if values.size <= nbins:
        return values, [x == u for u in values]
    edges = np.unique(np.quantile(x, np.linspace(0, 1, nbins + 1)))
    which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
    centers = 0.5 * (edges[:-1] + edges[1:])
    return centers, [which == b for b in range(edges.size - 1)]


def figures(result, table=None) -> dict[str, str]:
    """Name -> base64 PNG: success rate against each swept parameter; cost distributions."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = result.table() if table is None else table
    swept = result.spec.swept
    rows = [_rows(table, v) for v in range(len(result.policies))]
    figs = {}
    if swept:
        cols = min(3, len(swept))
        nrow = -(-len(swept) // cols)
        fig, axes = plt.subplots(nrow, cols, figsize=(4.2 * cols, 3.2 * nrow), squeeze=False)
        for ax, p in zip(axes.ravel(), swept):
            for v, r in enumerate(rows):
                if not len(r["episode"]):
                    continue
                centers, masks = _bins(r[p])
                rate = [r["success"][m].mean() if m.any() else np.nan for m in masks]
                ax.plot(centers, rate, "o--" if v == result.baseline else "o-", ms=3,
                        label=result.policies[v].label())
            ax.set_xlabel(f"{p} ({SCENARIO_PARAMS[p][0]})")
            ax.set_ylabel("success rate (-)")
            ax.set_ylim(-0.03, 1.03)
            ax.grid(alpha=0.3)
        for ax in axes.ravel()[len(swept):]:
            ax.axis("off")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle("success rate against each swept parameter (binned by quantile)")
        figs["success_vs_parameters"] = _png(fig)

    fig, axes = plt.subplots(1, 2 if result.baseline is not None else 1, figsize=(11, 3.6), squeeze=False)
    ax = axes[0, 0]
    allc = np.concatenate([r["cost"] for r in rows if len(r["cost"])])
    pos = allc[allc > 0]
    edges = np.geomspace(pos.min(), pos.max(), 50) if pos.size and pos.min() < pos.max() else 50
    for v, r in enumerate(rows):
        if len(r["cost"]):
            ax.hist(np.maximum(r["cost"], pos.min() if pos.size else 1e-12), bins=edges, histtype="step",
                    ls="--" if v == result.baseline else "-", label=result.policies[v].label())
    if pos.size:
        ax.set_xscale("log")
    ax.set_xlabel("episode cost (-, quadratic cost integrated over the episode, s)")
    ax.set_ylabel("episodes")
    ax.legend(fontsize=7)
    ax.set_title("cost distribution")
    if result.baseline is not None:
        ax = axes[0, 1]
        b = rows[result.baseline]
        for v, r in enumerate(rows):
            if v == result.baseline or not len(r["cost"]):
                continue
            _, i, j = np.intersect1d(r["episode"], b["episode"], assume_unique=True, return_indices=True)
            ratio = np.sort(r["cost"][i] / b["cost"][j])
            ax.step(ratio, np.arange(1, ratio.size + 1) / ratio.size, where="post", label=result.policies[v].label())
        ax.axvline(1.0, color="k", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel(f"cost / {result.policies[result.baseline].label()} cost on the same scenario (-)")
        ax.set_ylabel("fraction of scenarios (-)")
        ax.set_title("cost ratio to the baseline (CDF)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    figs["cost_distributions"] = _png(fig)
    return figs


def write_report(result, path=None) -> pathlib.Path:
    """``report.html`` in the sweep's folder (or ``path``): summary, worst scenarios, figures; one file."""
    table = result.table()
    summary = summarize(result, table=table)
    path = pathlib.Path(path) if path else result.root / "report.html"
    esc = html.escape
    parts = ["<!doctype html><html lang='en'><head><meta charset='utf-8'><title>hoverlab sweep</title>",
             "<style>body{font-family:sans-serif;max-width:1150px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;font-size:13px;margin:8px 0}td,th{border:1px solid #ccc;padding:4px 6px;"
             "text-align:right}td:first-child{text-align:left}img{max-width:100%;border:1px solid #eee;margin:6px 0}"
             "code{background:#f4f4f4;padding:1px 3px}</style></head><body>",
             f"<h1>hoverlab sweep</h1><p>{summary['episodes_per_policy']} scenarios per policy on "
             f"<code>{esc(result.spec.env)}</code>, spec digest <code>{summary['spec_digest']}</code>, swept: "
             f"{esc(', '.join(summary['swept']) or 'nothing (initial states fixed)')}. An episode succeeds if it does "
             f"not crash and ends within {result.spec.success_tolerance:g} m of the target.</p>",
             "<h2>Summary</h2><table><tr><th>policy</th><th>episodes</th><th>success</th><th>95 % CI</th>"
             "<th>crash</th><th>cost p5</th><th>cost p50</th><th>cost p95</th><th>ratio p50</th><th>ratio p95</th></tr>"]
    for p in summary["policies"]:
        q, r = p["cost_quantiles"], p.get("ratio_to_baseline")
        parts.append(f"<tr><td>{esc(p['policy'])}{' (baseline)' if p['baseline'] else ''}</td><td>{p['episodes']}</td>"
                     f"<td>{p['success_rate']:.1%}</td><td>{p['success_ci95'][0]:.3f}–{p['success_ci95'][1]:.3f}</td>"
                     f"<td>{p['crash_rate']:.1%}</td><td>{q['p5']:.3g}</td><td>{q['p50']:.3g}</td><td>{q['p95']:.3g}</td>"
                     + (f"<td>{r['p50']:.3g}</td><td>{r['p95']:.3g}</td>" if r else "<td>–</td><td>–</td>") + "</tr>")
    parts.append("</table><p>ratio: the policy's cost over the baseline's on the same scenario.</p>")
    parts.append("<h2>Worst scenarios</h2>")
    for p in summary["policies"]:
        keys = ["episode", "cost", "ratio", "crashed", "final_error"] + summary["swept"]
        parts.append(f"<h3>{esc(p['policy'])}</h3><table><tr>" + "".join(f"<th>{esc(k)}</th>" for k in keys) + "</tr>")
        for w in p["worst"]:
            cells = [w[k] if not isinstance(w[k], float) else f"{w[k]:.4g}" for k in keys]
            parts.append("<tr>" + "".join(f"<td>{esc(str(c))}</td>" for c in cells) + "</tr>")
        parts.append("</table>")
    for name, data in figures(result, table).items():
        parts.append(f"<h2>{esc(name.replace('_', ' '))}</h2><img src='data:image/png;base64,{data}' alt='{name}'>")
    parts.append("</body></html>")
    path.write_text("\n".join(parts), encoding="utf-8")
    return path
