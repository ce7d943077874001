"""The registry of scenario kinds: the single-arm, the dual-arm and the
humanoid one, each registered once (single_arm/kind.py, dual_arm/kind.py,
humanoid/kind.py). Every command that
takes a scenario finds its kind here, or refuses the kind it cannot serve."""

from impact_drake.dual_arm.kind import DUAL_ARM
from impact_drake.dual_arm.scenario import IsDualArmScenarioFile
from impact_drake.errors import ImpactDrakeError
from impact_drake.humanoid.kind import HUMANOID
from impact_drake.humanoid.scenario import IsHumanoidScenarioFile
from impact_drake.kinds import ScenarioKind
from impact_drake.single_arm.kind import SINGLE_ARM


class UnsupportedScenarioKind(ImpactDrakeError):
    """A command given a kind of scenario it cannot run; the message says why."""


def ScenarioKindOf(path) -> ScenarioKind:
    """The kind of scenario file `path`: humanoid when it or one of its
    `base:` files has a top-level `humanoid` key, dual-arm when one has a
    `dual_arm` key, else single-arm."""
    if IsHumanoidScenarioFile(path):
        return HUMANOID
    return DUAL_ARM if IsDualArmScenarioFile(path) else SINGLE_ARM


def RequireSingleArm(path, command: str, lacks: str) -> None:
    """UnsupportedScenarioKind when `path` is not a single-arm scenario:
    `command` needs what its kind lacks (the kind's own `lacks`, else the
    command's `lacks`, a sentence fragment)."""
    kind = ScenarioKindOf(path)
    if kind is not SINGLE_ARM:
        raise UnsupportedScenarioKind(
            f"{command}: '{path}' is a {kind.name} scenario, and the {kind.name} kind has "
            f"{kind.lacks or lacks}")
