"""Runs the campaign: every impact on Dask distributed (impact_drake.distributed),
then the counts. Deterministic for a seed whatever the number of workers:
each job carries its own noise seed and the records come back in job order."""

import time

from impact_drake.distributed import RunJobs, worker_count
from impact_drake.faults.aggregate import CountViolations
from impact_drake.faults.config import Campaign
from impact_drake.faults.jobs import FaultJob, MakeFaultJobs
from impact_drake.faults.measure import RunFaultJob
from impact_drake.faults.records import (
    VIOLATIONS, CampaignResults, CampaignRun, FaultImpactRecord)


def RunFaultJobs(jobs: list[FaultJob], num_jobs: int | None = None,
                 scheduler: str | None = None, progress: bool = True
                 ) -> list[FaultImpactRecord]:
    """The records of `jobs`, in job order (see impact_drake.distributed.RunJobs)."""
    return RunJobs(RunFaultJob, jobs, num_workers=worker_count(num_jobs, len(jobs)),
                   scheduler=scheduler, progress="faults" if progress else None)


def RunCampaign(campaign: Campaign, num_jobs: int | None = None,
                scheduler: str | None = None, progress: bool = True) -> CampaignResults:
    """Makes the jobs (checking every scenario first), runs them, counts."""
    jobs = MakeFaultJobs(campaign)
    start = time.perf_counter()
    records = RunFaultJobs(jobs, num_jobs=num_jobs, scheduler=scheduler, progress=progress)
    workers = None if scheduler else worker_count(num_jobs, len(jobs))
    run = CampaignRun(workers=workers, scheduler=scheduler,
                      num_impacts=len(records), wall_time=time.perf_counter() - start)
    return CampaignResults(campaign=campaign, violation_kinds=VIOLATIONS,
                           counts=tuple(CountViolations(records)), impacts=tuple(records),
                           run=run)
