"""The task after the impacts (grasp.py): the squeeze, the lift, the toss
onto the ramp and the return. With the squeeze the palms lift the box by
most of the lift height, still pressing it with about the squeeze force,
swing it onto the ramp on the left and return to their start; without the
squeeze (force 0: the palms only move where the plan says) the box stays on
the table; without the swing there is no toss. Negating the squeeze or the
toss fails this test."""

import dataclasses

import pytest

from impact_drake.humanoid.scenario import LoadHumanoidScenario
from impact_drake.humanoid.simulation import RunHumanoidSimulation, SummarizeHumanoid
from impact_drake.paths import DIAGRAMS_DIR

SCENARIO = DIAGRAMS_DIR / "experiment2_humanoid.yaml"
#: Without the squeeze: the lift is over 1.4 s after detection (near 0.49 s).
NO_SQUEEZE_DURATION = 1.9


def _run(**grasp) -> dict:
    scenario = LoadHumanoidScenario(SCENARIO)
    scenario = dataclasses.replace(scenario, grasp=dataclasses.replace(scenario.grasp, **grasp),
                                   duration=NO_SQUEEZE_DURATION if grasp else scenario.duration)
    return SummarizeHumanoid(RunHumanoidSimulation(scenario, progress=False))


@pytest.fixture(scope="module")
def tossed():
    return _run()


@pytest.mark.slow
def test_the_squeeze_lifts_the_box_and_without_it_the_box_stays(tossed):
    grasp = tossed["grasp"]
    assert grasp["box_held"] and grasp["box_lift_height"] > 0.8 * grasp["lift_height"]
    assert all(abs(f - grasp["squeeze_force"]) < 0.5 * grasp["squeeze_force"]
               for f in grasp["final_normal_force"])
    unsqueezed = _run(squeeze_force=0.0, swing_yaw=0.0)["grasp"]
    assert not unsqueezed["box_held"]
    assert unsqueezed["box_lift_height"] < 0.2 * grasp["lift_height"]


@pytest.mark.slow
def test_the_box_is_tossed_onto_the_ramp_and_the_palms_return_on_their_feet(tossed):
    toss = tossed["toss"]
    assert toss is not None and toss["box_landed_on_ramp"]
    assert toss["box_final_position"][1] > 0.3  # on the robot's left, off the table
    assert max(toss["palm_return_error"]) < 0.01
    assert tossed["capture_margin_min"] > 0.0 and tossed["pelvis_tilt_max_deg"] < 3.0
    assert tossed["qp_failures"] == 0 and tossed["qp_torque_ratio"] <= 1.0 + 1e-3
    assert tossed["joint_velocity_ratio"] < 1.0
    assert tossed["joint_position_margin_min"]["margin"] > 0.0  # inside the URDF's limits
