"""Lecture 2 demo: ``python Lectures/Lec02_Dynamics/demo.py`` re-runs the course's claims through hoverlab and
rewrites the figures in ``figures/`` that README.md embeds."""

import pathlib

from hoverlab.lectures import demo


def main(out_dir=pathlib.Path(__file__).resolve().parent / "figures"):
    return demo(2, out_dir)


if __name__ == "__main__":
    main()
