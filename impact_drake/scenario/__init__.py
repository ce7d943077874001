"""Scenarios: the schema (schema.py), the YAML engine that loads them with
overlays and `--set` (yaml_io.py), the checks every config shares
(validate.py, made of checks.py's primitives) and the typed drive and form
that the strings resolve to (variants.py). The package exports their public
names."""

from impact_drake.scenario.schema import (  # noqa: F401
    CalibratedSetConfig, CONTROLLER_FORMS, CONTROLLER_MODEL_NAMES, DRIVE_MODELS, ELASTIC,
    MAX_YAML_BYTES, NUM_JOINTS, SINGLE_ARM_DRIVE_MODELS, SOLVERS, FaultInjectionConfig,
    ImpactAwareQpConfig, ImpactBoundsConfig, ImpactDetectorConfig, MeshcatConfig,
    ReferenceControllerConfig, Scenario, ScenarioError, WallConfig)
from impact_drake.scenario.calibrated_set import ResolveCalibratedSet  # noqa: F401
from impact_drake.scenario.checks import describe_value, shorten  # noqa: F401
from impact_drake.scenario.variants import (  # noqa: F401
    ElasticDrive, PlantDrive, ReflectedInertiaDrive, ResolvePlantDrive, RigidDrive,
    controller_form)
from impact_drake.scenario.validate import (  # noqa: F401
    CONTACT_MODELS, CONTACT_SURFACE_REPRESENTATIONS, MASS_SCALE_RANGE, MAX_CONTROL_PERIOD,
    MAX_DETECTION_DELAY, MAX_DURATION, MAX_FRICTION, MAX_STEPS, MAX_TIME_STEP,
    MIN_CONTROL_PERIOD, MIN_PUBLISH_PERIOD, MIN_TIME_STEP, check_impact_duration,
    check_period, directive_model_names, resolve_model_path,
    ResolvePolyhedronParameters, require_exact_keys, QP_GAINS, QP_TASKS,
    ValidateDuration,
    ValidatePlantConfig, ValidateQpConfig, ValidateScenario)
from impact_drake.scenario.yaml_io import (  # noqa: F401
    MAP_TAG, MAX_YAML_DEPTH, NULL_TAG, STR_TAG, ApplyOverrides, compose_yaml,
    LoadOverlaidFile, LoadScenario, LoadTypedYamlFile, read_yaml_text, SaveScenario, scenario_name,
    ScenarioFiles, yaml_error_message)
