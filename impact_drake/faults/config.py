"""The fault campaign's YAML schema (diagrams/faults.yaml), loaded with
`yaml_load_typed` (scenario.LoadTypedYamlFile), and the checks the schema
cannot make."""

import dataclasses
import math
import typing
from pathlib import Path

from impact_drake.errors import ImpactDrakeError
from impact_drake.registry import RequireSingleArm
from impact_drake.scenario import (
    MAX_DURATION, controller_form, ImpactAwareQpConfig, LoadTypedYamlFile, ResolvePlantDrive,
    ScenarioError)

#: The controller forms a campaign compares: the robust vertex form, the QP
#: paper's lambda form (one chosen impulse), the predicted-set form, the
#: calibrated form (a set measured in its own loop, docs/calibration.md) and
#: the impact-unaware QP.
FORMS = ("robust", "lambda", "predicted", "calibrated", "unaware")


class CampaignError(ImpactDrakeError):
    """A campaign file or value that cannot be used; the message names it."""


@dataclasses.dataclass
class FormConfig:
    """One controller form: its scenario (relative to the campaign file) and
    the simulated duration (s) of a run, which must contain the impact and
    the post-impact window."""
    name: str = ""
    scenario: str = ""
    duration: float = 1.0


@dataclasses.dataclass
class FaultSweepConfig:
    """One fault swept over `values`: each value v runs the scenario with
    `key=v` (a dotted scenario key, as `simulate --set`) after the fixed
    overrides `set`. `durations` replaces a form's duration for this fault
    (e.g. a farther wall is reached later)."""
    name: str = ""
    key: str = ""
    values: typing.List[float] = dataclasses.field(default_factory=list)
    unit: str = ""
    set: typing.List[str] = dataclasses.field(default_factory=list)
    durations: typing.Dict[str, float] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Campaign:
    """The campaign: every fault value x every form x `repetitions`, plus
    one fault-free run per form and repetition (`nominal`). Run k's noise
    seed (faults.noise_seed) is seed + k."""
    forms: typing.List[FormConfig] = dataclasses.field(default_factory=list)
    faults: typing.List[FaultSweepConfig] = dataclasses.field(default_factory=list)
    nominal: bool = True
    repetitions: int = 1
    seed: int = 0


def _duration(name: str, value: float) -> None:
    """A run's simulated duration: finite, > 0 and at most a scenario's
    MAX_DURATION; CampaignError naming `name`."""
    if not (math.isfinite(value) and 0 < value <= MAX_DURATION):
        raise CampaignError(f"'{name}' must be in (0, {MAX_DURATION:g}] s, got {value:.6g}")


def ValidateCampaign(campaign: Campaign, directory: Path) -> Campaign:
    """Checks the campaign and resolves each form's scenario against
    `directory`; the scenario overrides themselves are checked when the jobs
    are made. CampaignError naming the key."""
    names = [form.name for form in campaign.forms]
    if not campaign.forms:
        raise CampaignError(f"'forms' must list at least one of {list(FORMS)}")
    if len(set(names)) != len(names) or not set(names) <= set(FORMS):
        raise CampaignError(f"'forms' names must be distinct, from {list(FORMS)}, got {names}")
    for i, form in enumerate(campaign.forms):
        _duration(f"forms[{i}].duration", form.duration)
        path = Path(form.scenario)
        path = path if path.is_absolute() else directory / path
        if not path.is_file():
            raise CampaignError(f"'forms[{i}].scenario': file '{form.scenario}' not found "
                                f"(looked at {path})")
        form.scenario = str(path.resolve())
        RequireSingleArm(form.scenario, f"'forms[{i}].scenario'",
                         "no fault injection (the campaign's faults act on one arm's scene)")
    if not campaign.faults:
        raise CampaignError("'faults' must list at least one fault")
    fault_names = [fault.name for fault in campaign.faults]
    if len(set(fault_names)) != len(fault_names) or not all(fault_names):
        raise CampaignError(f"'faults' names must be distinct and non-empty, got {fault_names}")
    for fault in campaign.faults:
        where = f"faults '{fault.name}'"
        if not fault.key or not fault.values:
            raise CampaignError(f"{where}: 'key' and 'values' are required")
        for value in fault.values:
            if not math.isfinite(value):
                raise CampaignError(f"{where}: 'values' must be finite, got {value}")
        for form, duration in fault.durations.items():
            if form not in names:
                raise CampaignError(f"{where}: 'durations' names form '{form}', not one of "
                                    f"{names}")
            _duration(f"{where}.durations.{form}", duration)
    if campaign.repetitions < 1:
        raise CampaignError(f"'repetitions' must be >= 1, got {campaign.repetitions}")
    if campaign.seed < 0:
        raise CampaignError(f"'seed' must be >= 0, got {campaign.seed}")
    return campaign


def LoadCampaign(filename: str | Path) -> Campaign:
    """Loads and validates a campaign YAML file; CampaignError names the problem."""
    path = Path(filename)
    if not path.is_file():
        raise CampaignError(f"campaign file '{filename}' not found"
                            + (" (it is a directory)" if path.is_dir() else ""))
    try:
        campaign = LoadTypedYamlFile(path, Campaign, f"'{filename}'")
    except ScenarioError as error:
        raise CampaignError(str(error)) from None
    return ValidateCampaign(campaign, path.resolve().parent)


def CheckFormScenario(form: str, scenario) -> None:
    """The scenario of form `form` must be the QP controller in that form;
    CampaignError otherwise (a campaign that compares mislabelled forms)."""
    config = scenario.controller
    if not isinstance(config, ImpactAwareQpConfig):
        raise CampaignError(f"form '{form}': the scenario must use the impact-aware QP "
                            "(!ImpactAwareQpConfig)")
    actual = "unaware" if not config.impact_aware else controller_form(config)
    if actual != form:
        raise CampaignError(f"form '{form}': the scenario's controller is the {actual} form "
                            f"(impact_aware {config.impact_aware}, form {actual})")


def CheckCalibratedOnNominal(scenario) -> None:
    """A calibrated form's set must have been taken where the campaign's
    fault-free run is: the same wall and simulated drives as `scenario` (the
    form's scenario without a fault). CampaignError naming the difference."""
    calibrated_set = getattr(scenario.controller, "calibrated_set", None)
    if calibrated_set is None:
        return  # CheckFormScenario refuses the scenario when the jobs are made
    taken, nominal = dataclasses.asdict(calibrated_set.wall), dataclasses.asdict(scenario.wall)
    if taken != nominal:
        raise CampaignError(f"form 'calibrated': its set was taken on the wall {taken}, not "
                            f"the campaign's nominal wall {nominal}: calibrate on it")
    drive = ResolvePlantDrive(scenario)
    if calibrated_set.plant_drive_model != drive.name:
        raise CampaignError(f"form 'calibrated': its set was taken on the "
                            f"{calibrated_set.plant_drive_model} drives, not the campaign's "
                            f"{drive.name}: calibrate on them")

