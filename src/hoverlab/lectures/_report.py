"""The tour's outputs: a claims table for the terminal and a self-contained HTML report."""

from __future__ import annotations

import base64
import html
import pathlib

from ._common import LectureResult, Verdict

_MARK = {Verdict.HOLDS: "✔ holds", Verdict.PARTLY: "◐ partly", Verdict.FAILS: "✘ fails"}


def claims_table(results: list[LectureResult], width: int = 150) -> str:
    rows = [("Lec", "seed claim", "hoverlab measured", "verdict")]
    for r in results:
        for c in r.claims:
            rows.append((str(c.lecture), c.seed_says, c.measured, _MARK[c.verdict]))
    w_claim, w_meas = 44, width - 44 - 16

    def cut(s, n):
        return s if len(s) <= n else s[: n - 1] + "…"

    lines = [f"{a:>3s}  {cut(b, w_claim):<{w_claim}s}  {cut(c, w_meas):<{w_meas}s}  {d}" for a, b, c, d in rows]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def write_html(results: list[LectureResult], out: pathlib.Path, embed: bool = True) -> pathlib.Path:
    """``index.html`` with every claim and figure; figures embedded as base64 PNG (self-contained)."""
    parts = ["<!doctype html><html lang='vi'><head><meta charset='utf-8'><title>hoverlab tour</title>",
             "<style>body{font-family:sans-serif;max-width:1150px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;width:100%;font-size:13px}td,th{border:1px solid #ccc;padding:4px;"
             "vertical-align:top}.holds{color:#176317}.partly{color:#a66b00}.fails{color:#b00020;font-weight:bold}"
             "img{max-width:100%;border:1px solid #eee;margin:6px 0}</style></head><body>",
             "<h1>hoverlab tour — Module 1: Dynamics &amp; Feedback Control</h1>",
             "<p>Every claim the course's demos print, re-run with hoverlab. Where one does not hold, the "
             "explanation and the corrected version follow it.</p><h2>Claims</h2><table><tr><th>Lec</th>"
             "<th>seed claim</th><th>hoverlab measured</th><th>verdict</th><th>why / correction</th></tr>"]
    for r in results:
        for c in r.claims:
            parts.append(f"<tr><td>{c.lecture}</td><td>{html.escape(c.seed_says)}</td><td>{html.escape(c.measured)}"
                         f"</td><td class='{c.verdict.value}'>{_MARK[c.verdict]}</td><td>{html.escape(c.why)}</td></tr>")
    parts.append("</table>")
    for r in results:
        parts.append(f"<h2 id='lec{r.number:02d}'>Lecture {r.number} — {html.escape(r.title)}</h2>")
        for fig in r.figures:
            fig = pathlib.Path(fig)
            if embed:
                data = base64.b64encode(fig.read_bytes()).decode()
                src = f"data:image/png;base64,{data}"
            else:
                src = html.escape(str(fig.relative_to(out)))
            parts.append(f"<figure><img src='{src}' alt='{html.escape(fig.name)}' data-file='{html.escape(fig.name)}'>"
                         f"<figcaption>{html.escape(fig.name)}</figcaption></figure>")
    parts.append("</body></html>")
    path = out / "index.html"
    path.write_text("\n".join(parts), encoding="utf-8")
    return path
