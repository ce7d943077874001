"""Runs the benchmark: every impact on Dask distributed (impact_drake.distributed),
then the cells, the summary and results.json's form. Deterministic for a
seed, whatever the number of workers (each job carries its own perturbation)."""

import time
from typing import Any

from impact_drake.distributed import RunJobs, worker_count
from impact_drake.sweep.base_scene import base_scene
from impact_drake.sweep.aggregate import Aggregate, InsidePolyhedronFraction, SummarizeSweep
from impact_drake.sweep.config import Benchmark
from impact_drake.sweep.jobs import ImpactJob, MakeImpactJobs
from impact_drake.sweep.measure import EXTREMUM_RULE, RunImpact, vector
from impact_drake.sweep.records import ImpactRecord, Models, RunInfo, SweepResults, to_json


def RunImpacts(jobs: list[ImpactJob], num_jobs: int | None = None,
               progress: bool = True, scheduler: str | None = None) -> list[ImpactRecord]:
    """Runs every job: in this process (num_jobs 1), on a LocalCluster of at
    most one worker process per job, or on the Dask cluster at `scheduler`;
    returns the records sorted by impact index."""
    records = RunJobs(RunImpact, jobs, num_workers=worker_count(num_jobs, len(jobs)),
                      scheduler=scheduler, progress="sweep" if progress else None)
    return sorted(records, key=lambda r: r.index)


def CollectSweepResults(benchmark: Benchmark, records: list[ImpactRecord],
                        run: RunInfo) -> SweepResults:
    """The cells, the summary and the polyhedron fractions of `records`, and
    the models of the base scenario."""
    cells = Aggregate(benchmark, records)
    scene = base_scene(*benchmark.scenario_source())
    return SweepResults(
        benchmark=benchmark, extremum_rule=EXTREMUM_RULE,
        summary=SummarizeSweep(benchmark, cells, records), cells=tuple(cells),
        impacts=tuple(records), run=run,
        inside_polyhedron_fraction=InsidePolyhedronFraction(records),
        models=Models(plant_drive_model=scene.drive_model,
                      reflected_inertia=vector(scene.reflected_inertia),
                      controller_model=scene.controller_model.name,
                      controller_reflected_inertia=vector(
                          scene.controller_model.reflected_inertia)))


def RunSweep(benchmark: Benchmark, num_jobs: int | None = None,
             progress: bool = True, scheduler: str | None = None) -> dict[str, Any]:
    """Runs the benchmark (on the Dask cluster at `scheduler` when given);
    returns the results dictionary (results.json)."""
    jobs = MakeImpactJobs(benchmark)
    start = time.perf_counter()
    records = RunImpacts(jobs, num_jobs=num_jobs, progress=progress, scheduler=scheduler)
    wall_time = time.perf_counter() - start
    run = RunInfo(jobs=worker_count(num_jobs, len(jobs)), num_impacts=len(records),
                  wall_time=wall_time)
    return to_json(CollectSweepResults(benchmark, records, run))
