"""The typed variants the scenario's strings resolve to (scenario/variants.py,
control/aware_forms.py): each drive and each aware form from YAML, and each
refusal with the words the YAML contract has always given."""

import math

import pytest

from impact_drake.control.aware_forms import (
    CalibratedForm, LambdaForm, PredictedForm, ResolveAwareForm, RobustForm)
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.scenario import (
    DRIVE_MODELS, ApplyOverrides, ElasticDrive, LoadScenario, ReflectedInertiaDrive,
    ResolvePlantDrive, RigidDrive, ScenarioError, controller_form)
from impact_drake.scene import MakeScene

REFERENCE = f"base: {DIAGRAMS_DIR / 'reference_impact.yaml'}\n"
EXPERIMENT = f"base: {DIAGRAMS_DIR / 'experiment1.yaml'}\n"


@pytest.mark.parametrize("text, drive", [
    ("", ReflectedInertiaDrive()),
    ("plant_drive_model: fr3_reflected_inertia\n", ReflectedInertiaDrive()),
    ("plant_drive_model: rigid\n", RigidDrive()),
    ("plant_drive_model: elastic\nplant_joint_stiffness: [1.0e4]\n",
     ElasticDrive(stiffness=(1.0e4,))),
    ("plant_drive_model: elastic\nplant_joint_stiffness: [1.6e4, 1.6e4, 1.6e4, 1.6e4, 7.1e3, "
     "7.1e3, 7.1e3]\nplant_joint_damping: [2]\n",
     ElasticDrive(stiffness=(1.6e4,) * 4 + (7.1e3,) * 3, damping=(2.0,))),
])
def test_each_drive_resolves_from_yaml(text, drive):
    resolved = ResolvePlantDrive(LoadScenario(data=REFERENCE + text))
    assert resolved == drive and type(resolved) is type(drive)


@pytest.mark.parametrize("text, message", [
    ("plant_drive_model: springs\n", "'plant_drive_model' must be one of "
     "['fr3_reflected_inertia', 'rigid', 'elastic'], got 'springs'"),
    ("plant_drive_model: elastic\nplant_joint_stiffness: [0.0]\n",
     "'plant_joint_stiffness[0]' must be finite and > 0"),
    ("plant_drive_model: elastic\nplant_joint_stiffness: [1.0e4]\n"
     "plant_joint_damping: [1, 2]\n", "'plant_joint_damping' must have 1 entry"),
])
def test_each_drive_key_is_refused_when_loaded(text, message):
    with pytest.raises(ScenarioError) as error:
        LoadScenario(data=REFERENCE + text)
    assert message in str(error.value)


@pytest.mark.parametrize("text, message", [
    ("plant_drive_model: elastic\n", "'plant_drive_model' 'elastic' needs "
     "'plant_joint_stiffness'"),
    ("plant_joint_stiffness: [1.0e4]\n", "'plant_joint_stiffness' is set, but "
     "'plant_drive_model' is 'fr3_reflected_inertia'"),
    ("plant_drive_model: rigid\nplant_joint_damping: [1.0]\n", "'plant_joint_damping' is "
     "set, but 'plant_drive_model' is 'rigid': only the 'elastic' drive model"),
])
def test_a_drive_and_springs_that_do_not_pair_are_refused_when_resolved(text, message):
    scenario = LoadScenario(data=REFERENCE + text)  # each key is fine on its own
    with pytest.raises(ScenarioError) as error:
        ResolvePlantDrive(scenario)
    assert message in str(error.value)


def test_the_drive_and_its_springs_may_come_in_two_overrides(reference_scenario):
    """`--set plant_drive_model=elastic --set plant_joint_stiffness=[K]`
    (docs/elastic_joints.md): each --set is validated on its own."""
    scenario = ApplyOverrides(reference_scenario, ["plant_drive_model=elastic",
                                                   "plant_joint_stiffness=[1.0e4]"])
    assert ResolvePlantDrive(scenario) == ElasticDrive(stiffness=(1.0e4,))


def test_the_dual_arm_choices_have_no_elastic_drive():
    class DualArm:  # a dual-arm scenario has no spring keys
        plant_drive_model = "elastic"
    with pytest.raises(ScenarioError, match=r"must be one of \['fr3_reflected_inertia', "
                                            r"'rigid'\], got 'elastic'"):
        ResolvePlantDrive(DualArm(), DRIVE_MODELS)
    DualArm.plant_drive_model = "rigid"
    assert ResolvePlantDrive(DualArm(), DRIVE_MODELS) == RigidDrive()


def test_the_scene_carries_the_resolved_drive_and_its_name(reference_scenario):
    scene = MakeScene(LoadScenario(data=REFERENCE + "plant_drive_model: rigid\n"))
    assert isinstance(scene.drive, RigidDrive) and scene.drive_model == "rigid"
    assert MakeScene(reference_scenario).drive_model == "fr3_reflected_inertia"


@pytest.mark.parametrize("text, form_type", [
    ("controller:\n  form: robust\n", RobustForm),
    ("controller:\n  form: lambda\n", LambdaForm),
    ("controller:\n  form: predicted\n", PredictedForm),
    ("controller:\n  form: null\n  robust: true\n", RobustForm),
    ("controller:\n  form: null\n  robust: false\n", LambdaForm),
    ("controller:\n  form: null\n", LambdaForm),
])
def test_each_form_resolves_from_yaml(text, form_type):
    config = LoadScenario(data=EXPERIMENT + text).controller
    form = ResolveAwareForm(controller_form(config), config.calibrated_set,
                            config.max_approach_speed)
    assert type(form) is form_type and form.name == form_type.name
    assert form.vertex == (form_type is not LambdaForm)
    assert form.robust_kernel == (form_type is RobustForm)


def test_the_calibrated_form_resolves_with_its_set_and_speed_cap():
    config = LoadScenario(DIAGRAMS_DIR / "experiment1_calibrated.yaml").controller
    form = ResolveAwareForm(controller_form(config), config.calibrated_set, 10.0)
    assert isinstance(form, CalibratedForm)
    assert form.max_speed == config.calibrated_set.max_speed < 10.0
    capped = ResolveAwareForm("calibrated", config.calibrated_set, 0.01)
    assert capped.max_speed == 0.01


def test_a_vertex_form_holds_its_speed_cap_and_the_lambda_form_has_none():
    assert ResolveAwareForm("robust", None, 0.05).max_speed == 0.05
    assert ResolveAwareForm("predicted").max_speed == math.inf
    assert ResolveAwareForm("lambda", None, 0.05).max_speed == math.inf


@pytest.mark.parametrize("text, message", [
    ("controller:\n  form: fast\n", "'controller.form' must be one of ['robust', 'lambda', "
     "'predicted', 'calibrated'], got 'fast'"),
    ("controller:\n  form: predicted\n  robust: true\n", "'controller.robust' true (the "
     "deprecated spelling of controller.form: robust) contradicts 'controller.form' "
     "predicted; set controller.form only"),
    ("controller:\n  form: lambda\n  max_approach_speed: 0.1\n",
     "'controller.max_approach_speed' needs a vertex form"),
    ("controller:\n  form: calibrated\n", "'controller.form' calibrated needs "
     "'controller.calibrated_set'"),
])
def test_each_form_refusal_names_the_key_when_loaded(text, message):
    with pytest.raises(ScenarioError) as error:
        LoadScenario(data=EXPERIMENT + text)
    assert message in str(error.value)
