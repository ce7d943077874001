"""A short closed loop of the humanoid's Experiment 2: the G1 stands, both
palms reach the box at the 0.25 m/s reference under the whole-body
impact-aware QP, the 20 N wrist rule fires and the QP switches to its
unaware form (Remark 5.1); the robot stays up and the bounds hold."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from impact_drake.humanoid.diagram import MakeGrabDiagram
from impact_drake.humanoid.grab import APPROACH_SPEED, DETECTION_FORCE
from impact_drake.humanoid.grasp import GraspConfig
from impact_drake.humanoid.grab_summary import CalcGrabTracks, SummarizeGrab, contact_of
from impact_drake.humanoid.scenario import HumanoidScenario
from impact_drake.humanoid.plots import WriteGrabPlots
from impact_drake.humanoid.whole_body_qp_controller import LOG_FIELDS

DURATION = 0.8  # contact near 0.49 s, then 0.3 s of holding


@pytest.fixture(scope="module")
def grab():
    # No lift: the box must stay on its table (tests/test_humanoid_grasp.py lifts it).
    built = MakeGrabDiagram(HumanoidScenario(grasp=GraspConfig(lift_height=0.0)))
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.SetInitialState(context)
    simulator.Initialize()
    simulator.AdvanceTo(DURATION)
    tracks = CalcGrabTracks(built, context)
    return built, context, SummarizeGrab(built, context, built.bounds, tracks), tracks


@pytest.mark.slow
def test_both_palms_hit_the_box_together_without_slowing_down(grab):
    _, _, summary, _ = grab
    left, right = contact_of(summary, "left"), contact_of(summary, "right")
    assert left["contact"] and right["contact"]
    assert summary["impact_time_difference"] <= 0.002  # H-2.2: within two plant steps
    for palm in (left, right):
        assert palm["approach_speed_at_impact"] > 0.9 * APPROACH_SPEED  # H-2.1, 10 % tolerance
        assert palm["approach_speed_mean"] > 0.95 * APPROACH_SPEED
        assert palm["peak_contact_force"] >= DETECTION_FORCE
        assert palm["detection_time"] - palm["impact_time"] <= 0.005


@pytest.mark.slow
def test_detection_switches_the_qp_to_its_unaware_form_for_good(grab):
    built, context, summary, _ = grab
    log = built.loggers["qp"].FindLog(context)
    aware = log.data()[LOG_FIELDS.index("aware")]
    times = log.sample_times()
    detection = min(p["detection_time"] for p in summary["contacts"])
    assert np.all(aware[(times > 0.01) & (times < detection)] == 1.0)
    # The switch takes effect at the first 200 Hz tick after detection.
    assert np.all(aware[times > detection + 0.0051] == 0.0)


@pytest.mark.slow
def test_the_robot_stays_up_and_every_bound_holds(grab):
    built, _, summary, _ = grab
    assert summary["pelvis_tilt_max_deg"] < 3.0
    low, high = summary["pelvis_height_range"]
    assert abs(low - built.q0[6]) < 0.02 and abs(high - built.q0[6]) < 0.02
    assert summary["capture_margin_min"] > 0.0  # the LIP capture point stays in the feet
    assert summary["qp_failures"] == 0
    assert summary["qp_torque_ratio"] <= 1.0 + 1e-3  # eq. 2 with the URDF efforts
    assert summary["joint_velocity_ratio"] < 1.0  # the URDF velocity limits
    assert abs(summary["box_height_change"]) < 0.01  # held on the table, not knocked off


@pytest.mark.slow
def test_the_figures_are_written(grab, tmp_path):
    built, context, summary, tracks = grab
    paths = WriteGrabPlots(built, context, summary, tracks, tmp_path)
    assert [p.name for p in paths] == ["fig13_palm_velocities.png", "fig11_impulse_sampling.png",
                                       "fig12_impulse_polyhedra.png", "balance.png",
                                       "fig10_snapshots.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
