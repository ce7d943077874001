"""The grasp after the impacts (grasp.py): with the squeeze the palms lift
the box by most of the lift height and still press it with about the
squeeze force; without it (squeeze force 0: the palms only move where the
plan says) the box stays on the table. Negating the squeeze fails this
test."""

import pytest

from impact_drake.humanoid.grasp import GraspConfig
from impact_drake.humanoid.scenario import HumanoidScenario
from impact_drake.humanoid.simulation import RunHumanoidSimulation, SummarizeHumanoid

SQUEEZE, LIFT = 25.0, 0.05
#: Detection near 0.49 s, the lift 0.2 s later, 0.55 s to rise 5 cm at
#: 0.1 m/s with its ramp, then 0.1 s held.
DURATION = 1.35


def _grasp(squeeze_force: float) -> dict:
    scenario = HumanoidScenario(duration=DURATION, grasp=GraspConfig(
        squeeze_force=squeeze_force, lift_height=LIFT))
    return SummarizeHumanoid(RunHumanoidSimulation(scenario, progress=False))


@pytest.mark.slow
def test_the_squeeze_lifts_the_box_and_without_it_the_box_stays():
    squeezed, unsqueezed = _grasp(SQUEEZE), _grasp(0.0)
    assert squeezed["grasp"]["box_held"]
    assert squeezed["grasp"]["box_lift_height"] > 0.8 * LIFT
    assert all(abs(f - SQUEEZE) < 0.5 * SQUEEZE for f in squeezed["grasp"]["final_normal_force"])
    assert not unsqueezed["grasp"]["box_held"]
    assert unsqueezed["grasp"]["box_lift_height"] < 0.2 * LIFT
    for summary in (squeezed, unsqueezed):
        assert summary["capture_margin_min"] > 0.0 and summary["qp_failures"] == 0
