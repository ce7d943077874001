"""Runs the benchmark: every impact as a batch on Dask (impact_drake.batch),
then the cells and the summary. Deterministic for a seed, whatever the number
of workers (each job carries its own perturbation)."""

from impact_drake.batch import BatchResults, MakeJobScene, RunBatch, RunInfo, vector
from impact_drake.sweep.aggregate import Aggregate, inside_polyhedron_fraction, SummarizeSweep
from impact_drake.sweep.config import Benchmark
from impact_drake.sweep.jobs import ImpactJob, MakeImpactJobs
from impact_drake.sweep.measure import EXTREMUM_RULE, RunImpact
from impact_drake.sweep.records import ImpactRecord, Models, SweepResults


def RunImpacts(jobs: list[ImpactJob], num_jobs: int | None = None,
               progress: bool = True, scheduler: str | None = None
               ) -> BatchResults:
    """Runs every job: in this process (num_jobs 1), on a LocalCluster of at
    most one worker process per job, or on the Dask cluster at `scheduler`;
    returns the ImpactRecords sorted by impact index and how they ran."""
    records, run = RunBatch(RunImpact, jobs, num_jobs=num_jobs, scheduler=scheduler,
                            progress="sweep" if progress else None)
    return BatchResults(sorted(records, key=lambda r: r.index), run)


def CollectSweepResults(benchmark: Benchmark, records: list[ImpactRecord],
                        run: RunInfo) -> SweepResults:
    """The cells, the summary and the polyhedron fractions of `records`, and
    the models of the base scenario."""
    cells = Aggregate(benchmark, records)
    scene = MakeJobScene(*benchmark.scenario_source())
    return SweepResults(
        benchmark=benchmark, extremum_rule=EXTREMUM_RULE,
        summary=SummarizeSweep(benchmark, cells, records), cells=tuple(cells),
        impacts=tuple(records), run=run,
        inside_polyhedron_fraction=inside_polyhedron_fraction(records),
        models=Models(plant_drive_model=scene.drive_model,
                      reflected_inertia=vector(scene.reflected_inertia),
                      controller_model=scene.controller_model.name,
                      controller_reflected_inertia=vector(
                          scene.controller_model.reflected_inertia)))


def RunSweep(benchmark: Benchmark, num_jobs: int | None = None,
             progress: bool = True, scheduler: str | None = None) -> SweepResults:
    """Runs the benchmark (on the Dask cluster at `scheduler` when given);
    results.json is output.to_json of what it returns."""
    records, run = RunImpacts(MakeImpactJobs(benchmark), num_jobs=num_jobs,
                              progress=progress, scheduler=scheduler)
    return CollectSweepResults(benchmark, records, run)
