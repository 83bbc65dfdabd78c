"""Run every benchmark in this folder but the anchors and print its table (``make bench``)."""

import importlib.util
import pathlib
import sys

here = pathlib.Path(__file__).parent
# bench_anchors installs a second venv (crazyflow, JAX) and runs for minutes: it has its own `make bench-anchors`
for path in sorted(p for p in here.glob("bench_*.py") if p.stem != "bench_anchors"):
    print(f"\n== {path.stem} ==")
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(quick="--quick" in sys.argv)
