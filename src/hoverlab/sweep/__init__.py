"""Sweeps and Monte Carlo: a controller or policy (or a grid of them) over a declared scenario space, in
deterministic, resumable chunks, on this machine's cores or on a Ray cluster.

>>> from hoverlab.sweep import SweepSpec, run_sweep, write_report
>>> spec = SweepSpec(policy="pid", scenarios={"mass": {"uniform": [0.7, 1.3]}}, episodes=2000)
>>> result = run_sweep(spec, "runs/sweep")          # doctest: +SKIP
>>> write_report(result)                             # doctest: +SKIP

Chunk ``c`` draws its scenarios from ``SeedSequence([seed, c])`` alone, so the results are bitwise the
same on 1, 2 or 64 workers; each finished chunk is one Parquet file, so an interrupted sweep reruns only
the chunks it lacks.
"""

from ._evaluate import Chunk as Chunk, compute_chunk as compute_chunk, draw_scenarios as draw_scenarios
from ._executors import LocalExecutor as LocalExecutor, RayExecutor as RayExecutor
from ._policies import POLICIES as POLICIES
from ._report import summarize as summarize, write_report as write_report
from ._run import SweepResult as SweepResult, expected_chunks as expected_chunks, run_sweep as run_sweep
from ._spec import SCENARIO_PARAMS as SCENARIO_PARAMS, Dist as Dist, Law as Law, PolicySpec as PolicySpec
from ._spec import SweepSpec as SweepSpec, load_spec as load_spec, spec_from_dict as spec_from_dict
from ._store import SweepStore as SweepStore

sweep = run_sweep  #: ``hoverlab.sweep.sweep(spec, out)``, the same as :func:`run_sweep`
