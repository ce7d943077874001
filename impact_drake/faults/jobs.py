"""The campaign's impacts as plain jobs (picklable, for Dask workers)."""

import dataclasses

from impact_drake.batch import LoadJobScenario
from impact_drake.faults.config import (
    Campaign, CampaignError, CheckCalibratedOnNominal, CheckFormScenario)
from impact_drake.scenario import Scenario, ScenarioError

#: The `fault` of a campaign's fault-free runs.
NOMINAL = "none"


@dataclasses.dataclass(frozen=True)
class FaultRun:
    """Which run of the campaign: impact index, fault (NOMINAL for none),
    its value and unit, the controller form, the repetition."""
    index: int
    fault: str
    value: float
    unit: str
    form: str
    repetition: int


@dataclasses.dataclass(frozen=True)
class FaultJob(FaultRun):
    """One impact to simulate: the form's scenario file with `overrides`
    (dotted key=VALUE, in order) for `duration` seconds."""
    scenario: str             # absolute path
    overrides: tuple[str, ...]
    duration: float


def JobScenario(job: FaultJob) -> Scenario:
    """The scenario `job` simulates (its form's file with the overrides)."""
    return LoadJobScenario(job.scenario, tuple(job.overrides))


def MakeFaultJobs(campaign: Campaign) -> list[FaultJob]:
    """Every impact, in index order: per repetition, the nominal runs (one
    per form), then each fault value x form. Checks every job's scenario
    here, before anything runs (CampaignError naming the fault and value),
    and that a calibrated form's set was taken on the nominal wall."""
    for form in campaign.forms:
        if form.name == "calibrated":
            try:
                CheckCalibratedOnNominal(LoadJobScenario(form.scenario, ()))
            except ScenarioError as error:
                raise CampaignError(f"form 'calibrated': {error}") from None
    runs = [(NOMINAL, 0.0, "", [], {})] if campaign.nominal else []
    runs += [(fault.name, value, fault.unit, [*fault.set, f"{fault.key}={value!r}"],
              fault.durations) for fault in campaign.faults for value in fault.values]
    jobs = []
    for repetition in range(campaign.repetitions):
        for fault, value, unit, overrides, durations in runs:
            for form in campaign.forms:
                index = len(jobs)
                job = FaultJob(
                    index=index, fault=fault, value=float(value), unit=unit, form=form.name,
                    repetition=repetition, scenario=form.scenario,
                    overrides=(*overrides, f"faults.noise_seed={campaign.seed + index}"),
                    duration=durations.get(form.name, form.duration))
                try:
                    CheckFormScenario(form.name, JobScenario(job))
                except ScenarioError as error:
                    raise CampaignError(f"fault '{fault}' value {value} ({form.name}): "
                                        f"{error}") from None
                jobs.append(job)
    return jobs
