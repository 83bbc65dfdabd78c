"""The claims table for a terminal: every row fits ``width`` columns (80 by default); the full text of
each claim stays in the HTML report."""

from __future__ import annotations

import unicodedata

_MARK = {"holds": "✔ holds", "partly": "◐ partly", "fails": "✘ fails"}


def _cells(text: str) -> int:
    """Terminal columns of ``text`` (East Asian wide characters take two)."""
    return sum(2 if unicodedata.east_asian_width(ch) in "WF" else (0 if unicodedata.combining(ch) else 1)
               for ch in text)


def _cut(text: str, n: int) -> str:
    """``text`` shortened to ``n`` columns with an ellipsis, padded to exactly ``n``."""
    text = " ".join(str(text).split())
    if _cells(text) > n:
        out = ""
        for ch in text:
            if _cells(out + ch) > n - 1:
                break
            out += ch
        text = out + "…"
    return text + " " * (n - _cells(text))


def claims_table(results, width: int = 80) -> str:
    """Rows ``Lec | seed claim | hoverlab measured | verdict`` cut to fit ``width`` columns (>= 40)."""
    width = max(40, int(width))
    mark_w = max(_cells(m) for m in _MARK.values())
    free = width - 3 - 2 - 2 - 2 - mark_w
    w_claim = free // 2
    w_meas = free - w_claim
    rows = [("Lec", "seed claim", "hoverlab measured", "verdict")]
    for r in results:
        for c in r.claims:
            verdict = getattr(c.verdict, "value", c.verdict)
            rows.append((str(c.lecture), c.seed_says, c.measured, _MARK.get(str(verdict), str(verdict))))
    lines = [f"{a:>3s}  {_cut(b, w_claim)}  {_cut(c, w_meas)}  {_cut(d, mark_w)}".rstrip() for a, b, c, d in rows]
    lines.insert(1, "-" * width)
    return "\n".join(lines)
