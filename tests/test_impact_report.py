"""The impact analysis behind the summary JSON (issue 5 keys): a short
closed-loop Experiment 1, aware and unaware, checked against the papers'
equations on the logged data."""

import numpy as np
import pytest

from impact_drake.impact.polyhedron import impulse_to_torque
from impact_drake.impact_report import AnalyzeImpact
from impact_drake.simulation import RunSimulation, Summarize

from conftest import short_experiment

QP_KEYS = {"controller", "reference_velocity", "contact_velocity_at_impact",
           "impulse_inside_polyhedron", "predicted_dq_crb", "measured_dq",
           "max_abs_post_impact_joint_velocity", "predicted_impulsive_torque_bound",
           "measured_impulsive_torque", "impulsive_torque_bounds", "qp_failures",
           "controller_step_ms_median", "controller_step_ms_p99"}


@pytest.fixture(scope="module")
def aware(experiment):
    result = RunSimulation(short_experiment(experiment), progress=False)
    report = AnalyzeImpact(result)
    return result, report, Summarize(result, report)


@pytest.fixture(scope="module")
def unaware(experiment):
    result = RunSimulation(short_experiment(experiment, impact_aware=False), progress=False)
    report = AnalyzeImpact(result)
    return result, report, Summarize(result, report)


def test_summary_has_the_issue_keys(aware):
    _, _, summary = aware
    assert QP_KEYS <= summary.keys()
    assert summary["controller"] == "impact_aware_qp"
    assert summary["reference_velocity"] == 0.5
    assert summary["qp_failures"] == 0
    assert len(summary["measured_dq"]) == 7 and len(summary["predicted_dq_crb"]) == 7


def test_aware_run_stays_within_every_bound(aware):
    result, report, summary = aware
    bounds = np.asarray(summary["impulsive_torque_bounds"])
    assert np.all(np.abs(summary["measured_impulsive_torque"]) <= bounds)
    assert np.all(np.asarray(summary["predicted_impulsive_torque_bound"]) <= bounds + 1e-6)
    limits = np.asarray(summary["joint_velocity_limits"])
    assert np.all(np.asarray(summary["max_abs_post_impact_joint_velocity"]) < limits)
    # The QP slowed the tool far below the 0.5 m/s reference.
    assert 0.0 < summary["contact_velocity_at_impact"] < 0.25


def test_unaware_run_hits_faster_and_exceeds_the_impulsive_torque_bound(aware, unaware):
    _, _, aware_summary = aware
    _, _, summary = unaware
    assert summary["controller"] == "impact_unaware_qp"
    assert summary["contact_velocity_at_impact"] > 2 * aware_summary["contact_velocity_at_impact"]
    assert np.any(np.abs(summary["measured_impulsive_torque"]) >
                  np.asarray(summary["impulsive_torque_bounds"]))


def test_report_follows_the_equations(aware):
    result, report, summary = aware
    k = report.kinematics
    # Eq. 16 with the impact-window impulse, actuated joints.
    torque = impulse_to_torque(k.J, report.peak_factor, report.impact_duration) @ \
        report.impact_impulse_W
    np.testing.assert_allclose(summary["measured_impulsive_torque"], torque[report.actuated])
    # The contact velocity is the pre-impact tip speed along -n.
    assert summary["contact_velocity_at_impact"] == pytest.approx(
        -report.normal_W @ k.contact_velocity_W)
    assert report.pre_impact_time < report.contact_start
    # The window impulse is part of the whole first contact's, along +n.
    n = report.normal_W
    assert 0 < n @ report.impact_impulse_W <= n @ np.asarray(summary["impulse_W"]) + 1e-9
    # The inside flag is the polyhedron's own test of that impulse.
    assert summary["impulse_inside_polyhedron"] == report.snapshot.polyhedron.contains(
        report.impact_impulse_W)


def test_reference_run_has_no_qp_figures(reference_scenario):
    import dataclasses
    result = RunSimulation(dataclasses.replace(reference_scenario, duration=0.6),
                           progress=False)
    summary = Summarize(result)
    assert summary["controller"] == "reference"
    assert summary["qp_failures"] is None and summary["predicted_impulsive_torque_bound"] is None
    assert summary["contact_velocity_at_impact"] == pytest.approx(0.15, rel=0.05)
