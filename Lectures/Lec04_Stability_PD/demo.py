"""Lecture 4 demo — Ổn định & PD.

Run from anywhere: ``python Lectures/Lec04_Stability_PD/demo.py``. It prints the course's claims next to what
hoverlab measures and (re)writes the figures in ``figures/`` that README.md embeds.
"""

import pathlib

from hoverlab.lectures import lec04
from hoverlab.lectures import claims_table

FIGURES = pathlib.Path(__file__).resolve().parent / "figures"


def main(out_dir=FIGURES):
    result = lec04.main(out_dir)
    print(f"Lecture 4 — {result.title}")
    print(claims_table([result]))
    return result


if __name__ == "__main__":
    main()
