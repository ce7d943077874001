"""The 250-impact benchmark of the jump paper (Sec. V-VI), run in simulation,
by stage:

  config      the `Benchmark` protocol, loaded from YAML and validated
  paper       the paper's Table I figures
  jobs        `MakeImpactJobs`: one `ImpactJob` per impact
  base_scene  the base scenario and its plant, once per process
  measure     `RunImpact`: simulate one impact, measure it, evaluate the models
  records     the frozen records (`ImpactRecord`, `CellRecord`, ...) and `to_json`
  runner      `RunImpacts` on Dask (impact_drake.distributed), `RunSweep` (results.json)
  aggregate   the per-cell comparison (Sec. V) and the summary
  report      table.md
  plots       the figures (imported on its own: it loads matplotlib)
"""

from impact_drake.sweep.base_scene import base_scenario
from impact_drake.sweep.config import Benchmark, BenchmarkError, LoadBenchmark
from impact_drake.sweep.jobs import ImpactJob, MakeImpactJobs
from impact_drake.sweep.records import ImpactRecord, RunInfo, SweepResults, to_json
from impact_drake.sweep.report import FormatTable
from impact_drake.sweep.runner import CollectSweepResults, RunImpacts, RunSweep

__all__ = ["Benchmark", "BenchmarkError", "CollectSweepResults", "FormatTable", "ImpactJob",
           "ImpactRecord", "LoadBenchmark", "MakeImpactJobs", "RunImpacts", "RunInfo",
           "RunSweep", "SweepResults", "base_scenario", "to_json"]
