"""The scenario's typed choices, resolved once from its strings: the simulated
plant's drive (`plant_drive_model` with `plant_joint_stiffness` and
`plant_joint_damping`) as RigidDrive, ReflectedInertiaDrive or ElasticDrive,
the way Drake's examples/hardware_sim types its drivers, and the QP's aware
form name (`controller.form`, or the deprecated `robust`; control/aware_forms.py
builds each form's rows). The YAML keeps its strings; only these resolvers
read them, and they raise the ScenarioError naming the key. A scenario's
drive keys are checked one by one at load (check_drive_keys) and paired when
its scene is built (MakeScene, MakeDualArmScene and the batch's Diagrams call
ResolvePlantDrive)."""

import dataclasses
import typing

from impact_drake.scenario.checks import require_joint_values
from impact_drake.scenario.schema import (
    CONTROLLER_FORMS, ELASTIC, SINGLE_ARM_DRIVE_MODELS, ImpactAwareQpConfig, ScenarioError)


@dataclasses.dataclass(frozen=True)
class ReflectedInertiaDrive:
    """Each joint's FR3 reflected inertia gear_ratio^2 * rotor_inertia on the
    diagonal of M (models/panda_arm.urdf)."""
    name: typing.ClassVar[str] = "fr3_reflected_inertia"


@dataclasses.dataclass(frozen=True)
class RigidDrive:
    """No drive inertia: the links only."""
    name: typing.ClassVar[str] = "rigid"


@dataclasses.dataclass(frozen=True)
class ElasticDrive:
    """Each rotor behind a torsional spring-damper to its link (Spong's
    reduced model, elastic_drives.py): stiffness K (N m/rad) and damping D
    (N m s/rad), each one entry for every joint or one per joint; no damping:
    the gears' catalogue hysteresis (elastic_drives.default_joint_damping)."""
    stiffness: tuple[float, ...]
    damping: tuple[float, ...] = ()
    name: typing.ClassVar[str] = ELASTIC


PlantDrive = ReflectedInertiaDrive | RigidDrive | ElasticDrive
_DRIVES = {drive.name: drive for drive in (ReflectedInertiaDrive, RigidDrive, ElasticDrive)}


def check_drive_keys(scenario, choices=SINGLE_ARM_DRIVE_MODELS) -> None:
    """Each drive key of `scenario` on its own: `plant_drive_model` one of
    `choices`, each spring value in range (ValidateScenario). Their pairing
    waits for ResolvePlantDrive: `--set`s are checked one at a time, and
    `--set plant_drive_model=elastic --set plant_joint_stiffness=[K]` names
    the drive before its springs."""
    name = scenario.plant_drive_model
    if name not in choices:
        raise ScenarioError(f"'plant_drive_model' must be one of {list(choices)}, got '{name}'")
    for key, minimum, inclusive in (("plant_joint_stiffness", 0.0, False),
                                    ("plant_joint_damping", 0.0, True)):
        require_joint_values(key, getattr(scenario, key, []), minimum, inclusive)


def ResolvePlantDrive(scenario, choices=SINGLE_ARM_DRIVE_MODELS) -> PlantDrive:
    """The PlantDrive of `scenario`'s `plant_drive_model`, one of `choices`,
    with its springs (a scenario without the spring keys, the dual arm's, has
    none): check_drive_keys, then ScenarioError for springs on a drive
    without them or elastic without a stiffness."""
    check_drive_keys(scenario, choices)
    name = scenario.plant_drive_model
    springs = {key: getattr(scenario, key, []) for key in ("plant_joint_stiffness",
                                                           "plant_joint_damping")}
    if name != ELASTIC:
        for key, values in springs.items():
            if values:
                raise ScenarioError(f"'{key}' is set, but 'plant_drive_model' is '{name}': "
                                    f"only the '{ELASTIC}' drive model has joint springs")
        return _DRIVES[name]()
    stiffness, damping = springs.values()
    if not stiffness:
        raise ScenarioError(f"'plant_drive_model' '{ELASTIC}' needs 'plant_joint_stiffness' "
                            "(N m/rad, one entry for every joint or one per joint; no "
                            "Panda value is published, see docs/elastic_joints.md)")
    return ElasticDrive(tuple(map(float, stiffness)), tuple(map(float, damping)))


def controller_form(config: ImpactAwareQpConfig) -> str:
    """The form of `config`: `form`, else the deprecated `robust` (true:
    robust, false: lambda), else lambda. ScenarioError when the two disagree
    or `form` is not one of CONTROLLER_FORMS."""
    form, robust = config.form, config.robust
    if form is not None and form not in CONTROLLER_FORMS:
        raise ScenarioError(f"'controller.form' must be one of {list(CONTROLLER_FORMS)}, "
                            f"got '{form}'")
    if robust is None:
        return "lambda" if form is None else form
    from_robust = "robust" if robust else "lambda"
    if form is not None and form != from_robust:
        raise ScenarioError(f"'controller.robust' {str(robust).lower()} (the deprecated "
                            f"spelling of controller.form: {from_robust}) contradicts "
                            f"'controller.form' {form}; set controller.form only")
    return from_robust
