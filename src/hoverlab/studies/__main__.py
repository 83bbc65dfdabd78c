"""``python -m hoverlab.studies [lec05_dir] [lec01_dir]``: run every study at its full size, write the
figures and one JSON of numbers per study into the lectures' ``figures/`` folders (what their texts quote)."""

from __future__ import annotations

import json
import pathlib
import sys


def main(lec05="Lectures/Lec05_LQR/figures", lec01="Lectures/Lec01_Robotics/figures") -> dict:
    from . import plugin_levels, reality_gap, region_of_attraction

    lec05, lec01 = pathlib.Path(lec05), pathlib.Path(lec01)
    out = {}
    for vehicle in ("planar", "3d"):
        res = region_of_attraction(vehicle, seed=0)
        res.figure(lec05 / f"lec05_roa_{vehicle}.png")
        out[f"roa_{vehicle}"] = (res, lec05 / f"lec05_roa_{vehicle}.json")
    res = reality_gap(seed=0)
    res.figure(lec05 / "lec05_reality_gap.png")
    out["reality_gap"] = (res, lec05 / "lec05_reality_gap.json")
    res = plugin_levels(seed=0)
    res.figure(lec01 / "lec01_plugin_levels.png")
    out["plugin_levels"] = (res, lec01 / "lec01_plugin_levels.json")
    for res, path in out.values():
        path.write_text(json.dumps({**res.as_dict(), "claims": res.claims()}, indent=1, ensure_ascii=False))
    write_lectures(lec05, lec01)
    return {k: v[0] for k, v in out.items()}


def write_lectures(lec05="Lectures/Lec05_LQR/figures", lec01="Lectures/Lec01_Robotics/figures"):
    """(Re)write the lectures' sections from the stored JSON (see :mod:`hoverlab.studies._lecture_text`)."""
    from ._lecture_text import LEC01, LEC05, write_section

    lec05, lec01 = pathlib.Path(lec05), pathlib.Path(lec01)
    docs5 = {n: json.loads((lec05 / n).read_text(encoding="utf-8"))
             for n in ("lec05_roa_planar.json", "lec05_roa_3d.json", "lec05_reality_gap.json")}
    write_section(lec05.parent / "README.md", LEC05, docs5)
    docs1 = {"lec01_plugin_levels.json": json.loads((lec01 / "lec01_plugin_levels.json").read_text(encoding="utf-8"))}
    write_section(lec01.parent / "README.md", LEC01, docs1)


if __name__ == "__main__":
    main(*sys.argv[1:3])
