"""Lecture 5 demo — LQR — gain tối ưu từ mô hình.

Run from anywhere: ``python Lectures/Lec05_LQR/demo.py``. It prints the course's claims next to what
hoverlab measures and (re)writes the figures in ``figures/`` that README.md embeds.
"""

import pathlib

from hoverlab.lectures import lec05
from hoverlab.lectures import claims_table

FIGURES = pathlib.Path(__file__).resolve().parent / "figures"


def main(out_dir=FIGURES):
    result = lec05.main(out_dir)
    print(f"Lecture 5 — {result.title}")
    print(claims_table([result]))
    return result


if __name__ == "__main__":
    main()
