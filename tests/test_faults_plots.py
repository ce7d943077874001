"""faults/plots.py's violation_margin.png on hand-made records: ratios on a
log axis labelled at 1, 2 and 5 per decade, a legend of the markers as drawn,
and a ring on every run whose impulse lies outside its polyhedron."""

import types

import numpy as np
import pytest

from impact_drake.faults import plots
from impact_drake.faults.jobs import NOMINAL
from impact_drake.faults.records import FaultImpactRecord


def _record(index, fault, value, form, torque_margin, velocity_margin, inside, precondition):
    return FaultImpactRecord(
        index=index, fault=fault, value=value, unit="m", form=form, repetition=0,
        precondition_holds=precondition, violations=(), wall_error=value, aware_distance=0.05,
        normal_velocity_slack=0.0, impact_detected=True, contact_start_time=1.0,
        detection_time=1.001, contact_velocity=0.03, impulse_W=(0.0, 0.0, 0.1),
        compression_normal_impulse=0.1, predicted_normal_impulse_crb=0.1,
        impulse_inside_polyhedron=inside, peak_contact_force=30.0, impulsive_torque=(1.0,),
        impulsive_torque_bounds=(87.0,), torque_ratio=(torque_margin + 1.0,),
        torque_margin=torque_margin, post_impact_velocity_ratio=(velocity_margin + 1.0,),
        velocity_margin=velocity_margin, qp_failures=0)


RECORDS = (
    _record(0, NOMINAL, 0.0, "robust", -0.35, -0.95, False, True),
    _record(1, NOMINAL, 0.0, "unaware", 39.6, -0.14, False, False),
    _record(2, "wall_position", 0.01, "robust", -0.3, -0.9, True, True),
    _record(3, "wall_position", 0.02, "robust", 13.8, -0.61, False, False),
    _record(4, "wall_position", 0.01, "unaware", 40.0, -0.15, False, False),
    _record(5, "wall_position", 0.02, "unaware", 42.6, -0.18, False, False),
)


@pytest.fixture
def figure(monkeypatch):
    caught = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: caught.append(fig) or path)
    plots.WriteMarginPlot(types.SimpleNamespace(impacts=RECORDS), "unused.png")
    fig, = caught
    yield fig
    plots.plt.close(fig)


def test_the_ratios_are_on_a_log_axis_with_readable_ticks(figure):
    ax = next(ax for ax in figure.axes if ax.get_visible())
    assert ax.get_yscale() == "log"
    lo, hi = ax.get_ylim()
    # Every drawn ratio is in view: q_dot 0.05 to torque 43.6.
    assert lo < 0.05 and hi > 43.6
    ticks = [t for t in ax.get_yticks() if lo <= t <= hi]
    assert len(ticks) >= 8 and 1.0 in ticks
    labels = {t.get_text() for t in ax.get_yticklabels()}
    assert {"0.1", "1", "10"} <= labels


def test_the_legend_shows_the_markers_and_the_polyhedron(figure):
    legend, = figure.legends
    handles = dict(zip([t.get_text() for t in legend.get_texts()], legend.legend_handles))
    for form in ("robust", "unaware"):
        assert handles[form].get_marker() not in ("None", "", None)
    assert "lambda" not in handles          # only the forms the campaign ran
    assert handles["hollow: precondition does not hold"].get_markerfacecolor() == "none"
    assert "ringed: impulse outside its polyhedron" in handles


def test_every_run_outside_its_polyhedron_is_ringed(figure):
    ax = next(ax for ax in figure.axes if ax.get_visible())
    rings = [line for line in ax.get_lines() if line.get_gid() == "outside_polyhedron"]
    outside = [r for r in RECORDS if r.fault == "wall_position"
               and r.impulse_inside_polyhedron is False]
    assert len(rings) == len(outside) == 3
    # Each ring sits on its run's torque ratio.
    assert sorted(float(np.ravel(line.get_ydata())[0]) for line in rings) == pytest.approx(
        sorted(r.torque_margin + 1.0 for r in outside))


def test_a_calibrated_run_outside_its_set_is_crossed_and_the_legend_says_so(monkeypatch):
    """The calibrated form's mismatch fallbacks: a black cross on the torque
    ratio of each run whose impulse left the calibrated set, none on a run
    inside it, and a legend entry only when the campaign ran that form."""
    import dataclasses
    calibrated = (
        dataclasses.replace(_record(6, "wall_position", 0.01, "calibrated", -0.4, -0.9, False,
                                    True), calibration_inside=True),
        dataclasses.replace(_record(7, "wall_position", 0.02, "calibrated", 12.0, -0.6, False,
                                    False), calibration_inside=False))
    caught = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: caught.append(fig) or path)
    plots.WriteMarginPlot(types.SimpleNamespace(impacts=RECORDS + calibrated), "unused.png")
    fig, = caught
    ax = next(ax for ax in fig.axes if ax.get_visible())
    crosses = [line for line in ax.get_lines() if line.get_gid() == "calibration_mismatch"]
    assert [float(np.ravel(line.get_ydata())[0]) for line in crosses] == pytest.approx([13.0])
    legend, = fig.legends
    assert "crossed: outside the calibrated set (fallback)" in [t.get_text()
                                                                for t in legend.get_texts()]
    plots.plt.close(fig)


def test_without_the_calibrated_form_the_legend_has_no_cross(figure):
    legend, = figure.legends
    assert not any("calibrated" in t.get_text() for t in legend.get_texts())
