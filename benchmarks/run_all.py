"""Run every benchmark in this folder and print its table (``make bench``)."""

import importlib.util
import pathlib
import sys

here = pathlib.Path(__file__).parent
for path in sorted(here.glob("bench_*.py")):
    print(f"\n== {path.stem} ==")
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(quick="--quick" in sys.argv)
