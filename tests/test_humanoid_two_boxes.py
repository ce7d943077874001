"""Experiment 2 as the paper ran it (QP paper Sec. 6.2, Fig. 10): one run,
two boxes, four impacts (diagrams/experiment2_humanoid_two_boxes.yaml). The
G1 grabs the 1.08 kg box at 0.25 m/s, tosses it onto the ramp, returns, moves
its palms beside the 0.38 kg box ahead, grabs it at 0.25 m/s without slowing
down, tosses it and returns to its initial posture, on its own feet, with the
joints held inside their URDF position limits by the QP's rows."""

import dataclasses

import pytest

from impact_drake.cli import main
from impact_drake.humanoid.diagram import MakeGrabDiagram
from impact_drake.humanoid.grab_summary import contact_of
from impact_drake.humanoid.scenario import LoadHumanoidScenario
from impact_drake.humanoid.simulation import RunHumanoidSimulation, SummarizeHumanoid
from impact_drake.humanoid.snapshots import key_instants
from impact_drake.paths import DIAGRAMS_DIR

SCENARIO = DIAGRAMS_DIR / "experiment2_humanoid_two_boxes.yaml"


@pytest.fixture(scope="module")
def two_boxes():
    return SummarizeHumanoid(RunHumanoidSimulation(LoadHumanoidScenario(SCENARIO),
                                                   progress=False))


@pytest.mark.slow
def test_four_synchronised_impacts_at_the_reference_speed(two_boxes):
    assert [c["name"] for c in two_boxes["contacts"]] == [
        "left palm, box 1", "right palm, box 1", "left palm, box 2", "right palm, box 2"]
    assert all(c["verdict"] is not None for c in two_boxes["contacts"])  # all approaching
    assert two_boxes["hypothesis_h2_1"]["holds"] and two_boxes["hypothesis_h2_2"]["holds"]
    assert len(two_boxes["hypothesis_h2_1"]["approach_speed_mean_ratio"]) == 4
    first, second = two_boxes["boxes"]
    assert (first["mass"], second["mass"]) == (1.08, 0.38)
    assert first["window"][1] == second["window"][0]
    # The second box is hit only after the first's toss and the palms' return.
    assert contact_of(two_boxes, "left", 2)["impact_time"] > first["toss"]["release_time"]
    assert all(first["window"][0] <= contact_of(two_boxes, s, 1)["impact_time"]
               < first["window"][1] for s in ("left", "right"))


@pytest.mark.slow
def test_each_box_is_lifted_and_tossed_onto_the_ramp_on_its_feet(two_boxes):
    for box in two_boxes["boxes"]:
        assert box["grasp"]["box_held"], box
        assert box["toss"]["box_landed_on_ramp"], box
        assert max(box["toss"]["palm_return_error"]) < 0.01
    assert two_boxes["capture_margin_min"] > 0.0 and two_boxes["pelvis_tilt_max_deg"] < 3.0
    assert two_boxes["qp_failures"] == 0 and two_boxes["joint_velocity_ratio"] < 1.0
    # The waist pitch leans to its limit in the second swing; the rows hold it there.
    assert two_boxes["joint_position_margin_min"]["margin"] > -1e-3
    labels = [label for label, _ in key_instants(two_boxes, two_boxes["sim_duration"])]
    assert labels == ["start", "impact 1", "lifted 1", "release 1", "impact 2", "lifted 2",
                      "release 2", "end"]


@pytest.mark.parametrize("setting, key", [
    ("second_box_mass=-1", "'second_box_mass'"),
    ("second_box_mass=nan", "'second_box_mass'"),
    ("second_box_mass=6", "'second_box_mass'"),
    ("grasp.swing_yaw=0", "'grasp.swing_yaw'"),  # a second box needs the first one tossed
])
def test_a_bad_second_box_is_one_error_line_naming_the_key(tmp_path, capsys, setting, key):
    assert main(["simulate", str(SCENARIO), "--set", setting, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and key in err, err
    assert not (tmp_path / "o").exists()


def test_the_second_box_stands_ahead_of_the_first_and_none_without_it():
    scenario = dataclasses.replace(LoadHumanoidScenario(SCENARIO), second_box_mass=None)
    built = MakeGrabDiagram(scenario)
    assert len(built.box_poses) == 1 and built.box_masses == (1.08,)
    two = MakeGrabDiagram(LoadHumanoidScenario(SCENARIO))
    offset = two.box_poses[1].translation() - two.box_poses[0].translation()
    assert offset.tolist() == pytest.approx([0.17, 0.0, 0.0])
    assert two.references[1].start["left"] - two.references[0].start["left"] == \
        pytest.approx([0.17, 0.0, 0.0])
