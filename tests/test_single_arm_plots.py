"""single_arm/plots.py on hand-made runs: the polyhedron figure says past
which face the impulse lies and by how much, the two velocity plots share
one sign convention, and a run without contact says so on every time plot.
Each figure is caught before it is saved (save_figure replaced)."""

import types
import warnings

import numpy as np
import pytest
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from impact_drake.impact.polyhedron import ImpulsePolyhedron
from impact_drake.single_arm import plots
from impact_drake.verdict import JudgePolyhedron

NORMAL = np.array([0.0, 0.0, 1.0])


@pytest.fixture
def figures(monkeypatch):
    """The figures the plot functions draw, kept open instead of saved."""
    caught = []

    def keep(fig, path):
        caught.append(fig)
        return path
    monkeypatch.setattr(plots, "save_figure", keep)
    yield caught
    for fig in caught:
        plots.plt.close(fig)


def _report(iota):
    # A 5 kg point mass (W = I / 5) hitting a wall of normal +z at 0.1 m/s:
    # the c_r = 0.3 plane is n.iota = 1.3 m v = 0.65 N s (as test_verdict.py).
    polyhedron = ImpulsePolyhedron.build(np.eye(3) / 5.0, NORMAL, np.array([0.0, 0.0, -0.1]),
                                         0.3, (0.0, 0.3))
    iota = np.asarray(iota, float)
    report = types.SimpleNamespace(
        snapshot=types.SimpleNamespace(polyhedron=polyhedron), impact_impulse_W=iota,
        normal_W=NORMAL, inside_polyhedron=bool(polyhedron.contains(iota)),
        impact_impulse_duration=0.037)
    summary = types.SimpleNamespace(
        polyhedron_verdict=JudgePolyhedron(polyhedron, iota).to_json())
    return report, summary, polyhedron


def test_the_polyhedron_plot_shows_past_which_face_and_by_how_much(figures):
    report, summary, polyhedron = _report([0.0, 0.0, 0.8])   # 0.15 N s above c_r = 0.3
    plots.plot_impulse_polyhedron(report, summary, "unused.png")
    fig, = figures
    title = fig._suptitle.get_text()
    assert "outside the polyhedron, 0.15 N s above its c_r = 0.3 plane" in title
    assert "37.0 ms" in title
    three_d, *flat = fig.axes
    # The face-distance panel: one bar per row of A iota <= b, red only past a face.
    distances = next(ax for ax in flat if "each face" in ax.get_title())
    bars = distances.patches
    N = polyhedron.num_generators
    assert len(bars) == N + 2
    assert bars[N + 1].get_height() == pytest.approx(0.15)
    assert [b.get_facecolor()[0] > 0.8 for b in bars] == [False] * (N + 1) + [True]
    # The 3-D panel draws the violated face (the upper plane) in red, on its own.
    red = [c for c in three_d.collections if isinstance(c, Poly3DCollection)
           and c.get_facecolor()[0][0] > 0.8]
    assert len(red) == 1
    # ...and is the figure's largest panel.
    width = three_d.get_position().width
    assert width > max(ax.get_position().width for ax in flat if ax is not distances)


def test_an_impulse_inside_draws_no_red_face(figures):
    report, summary, _ = _report([0.0, 0.0, 0.575])
    plots.plot_impulse_polyhedron(report, summary, "unused.png")
    fig, = figures
    assert "inside the polyhedron" in fig._suptitle.get_text()
    assert not [c for c in fig.axes[0].collections if isinstance(c, Poly3DCollection)
                and c.get_facecolor()[0][0] > 0.8]
    assert all(b.get_height() <= 0 for b in fig.axes[-1].patches)


def _result(force=True):
    times = np.linspace(0.0, 1.0, 1001)
    normal_velocity = np.where(times < 0.5, -0.1, 0.05)     # approaching, then away
    contact = np.zeros((3, times.size))
    if force:
        contact[2, 500:520] = 20.0
    return types.SimpleNamespace(
        times=times, tool_normal_velocity=normal_velocity, contact_force_W=contact,
        impact_time=0.502 if force else None, v=np.zeros((7, times.size)),
        controller_logs={}, controller_log_times=times,
        scenario=types.SimpleNamespace(controller=types.SimpleNamespace()))


def test_both_velocity_plots_share_one_sign_convention(figures):
    result = _result()
    plots.plot_tool_normal_velocity(result, "unused.png")
    plots.plot_contact_velocity(result, "unused.png")
    for fig in figures:
        ax, = fig.axes
        assert "> 0: approaching" in ax.get_title()
        assert "toward the wall" in ax.get_ylabel()
        # What is drawn is -n.v: positive while the tool approaches.
        line = ax.get_lines()[0]
        assert np.allclose(line.get_ydata(), -result.tool_normal_velocity)
    # The tool plot is around the impact, its value axis fitted to what it shows.
    tool = figures[0].axes[0]
    assert tool.get_xlim() == pytest.approx((0.452, 0.652))
    assert tool.get_ylim()[0] < -0.05 and tool.get_ylim()[1] < 0.2


def test_a_run_without_contact_says_so_on_every_time_plot(figures):
    result = _result(force=False)
    for plot in (plots.plot_contact_force, plots.plot_tool_normal_velocity,
                 plots.plot_joint_velocities, plots.plot_contact_velocity):
        plot(result, "unused.png")
    assert len(figures) == 4
    for fig in figures:
        texts = [t.get_text() for t in fig.axes[0].texts]
        assert any("no contact: the tool never touched the wall" in t for t in texts), texts


def test_a_run_with_contact_carries_no_such_note(figures):
    plots.plot_contact_force(_result(), "unused.png")
    assert not figures[0].axes[0].texts


def test_the_polyhedron_figure_is_written_without_a_layout_warning(tmp_path):
    # tight_layout warns (on the user's stderr) for a grid with fixed spacing.
    report, summary, _ = _report([0.0, 0.0, 0.8])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        path = plots.plot_impulse_polyhedron(report, summary, tmp_path / "p.png")
    assert path.stat().st_size > 10_000
