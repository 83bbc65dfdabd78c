"""Lecture 2 demo — Dynamics — viết f(x, u).

Run from anywhere: ``python Lectures/Lec02_Dynamics/demo.py``. It prints the course's claims next to what
hoverlab measures and (re)writes the figures in ``figures/`` that README.md embeds.
"""

import pathlib

from hoverlab.lectures import lec02
from hoverlab.lectures import claims_table

FIGURES = pathlib.Path(__file__).resolve().parent / "figures"


def main(out_dir=FIGURES):
    result = lec02.main(out_dir)
    print(f"Lecture 2 — {result.title}")
    print(claims_table([result]))
    return result


if __name__ == "__main__":
    main()
