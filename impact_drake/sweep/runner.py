"""Runs the benchmark: every impact over a process pool, then the cells, the
summary and results.json's form. Deterministic for a seed, whatever the
number of processes (each job carries its own perturbation)."""

import concurrent.futures
import multiprocessing
import os
import sys
import time
from typing import Any

from impact_drake.sweep.base_scene import base_scene
from impact_drake.sweep.aggregate import Aggregate, InsidePolyhedronFraction, SummarizeSweep
from impact_drake.sweep.config import Benchmark
from impact_drake.sweep.jobs import ImpactJob, MakeImpactJobs
from impact_drake.sweep.measure import EXTREMUM_RULE, RunImpact, vector
from impact_drake.sweep.records import ImpactRecord, Models, RunInfo, SweepResults, to_json


def _progress(done: int, total: int, start: float) -> None:
    width = 30
    filled = int(width * done / total)
    print(f"\r  sweep [{'#' * filled}{'.' * (width - filled)}] {done}/{total} impacts, "
          f"{time.perf_counter() - start:6.1f} s", end="", file=sys.stderr, flush=True)


def process_count(num_jobs: int | None, num_impacts: int) -> int:
    """The worker processes for `num_impacts` impacts: `num_jobs` (None: all
    cores), never more than the impacts."""
    requested = (os.cpu_count() or 1) if num_jobs is None else int(num_jobs)
    return max(1, min(requested, num_impacts))


def RunImpacts(jobs: list[ImpactJob], num_jobs: int | None = None,
               progress: bool = True) -> list[ImpactRecord]:
    """Runs every job, in this process (num_jobs 1) or over a 'spawn' process
    pool of at most one process per job; returns the records sorted by impact
    index."""
    num_jobs = process_count(num_jobs, len(jobs))
    start = time.perf_counter()
    records = []
    if progress:
        _progress(0, len(jobs), start)
    if num_jobs == 1:
        for job in jobs:
            records.append(RunImpact(job))
            if progress:
                _progress(len(records), len(jobs), start)
    else:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=num_jobs,
                                                    mp_context=context) as pool:
            futures = [pool.submit(RunImpact, job) for job in jobs]
            try:
                for future in concurrent.futures.as_completed(futures):
                    records.append(future.result())
                    if progress:
                        _progress(len(records), len(jobs), start)
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    if progress:
        print(file=sys.stderr)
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
             progress: bool = True) -> dict[str, Any]:
    """Runs the benchmark; returns the results dictionary (results.json)."""
    jobs = MakeImpactJobs(benchmark)
    start = time.perf_counter()
    records = RunImpacts(jobs, num_jobs=num_jobs, progress=progress)
    wall_time = time.perf_counter() - start
    run = RunInfo(jobs=process_count(num_jobs, len(jobs)), num_impacts=len(records),
                  wall_time=wall_time)
    return to_json(CollectSweepResults(benchmark, records, run))
