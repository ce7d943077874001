"""sweep/plots.py's Figs. 9-12 on hand-made cells: Fig. 9 with one
repetition draws no zero lines and says why; Figs. 10-12 say that the error
(25) they plot is signed, and plot it with its sign."""

import types

import numpy as np
import pytest

from impact_drake.sweep import plots


def _cell(configuration, set_, normal_velocity, tangential_velocity, k):
    error = np.array([0.1, -0.2, 0.0, 0.3, -0.4, 1.0, 0.5]) * (1 + k)
    predictions = types.SimpleNamespace(calculated_impulse={
        m: types.SimpleNamespace(absolute_error=error * scale)
        for m, scale in (("classical", 1.0), ("crb", 0.5), ("gm", 0.7))})
    return types.SimpleNamespace(
        configuration=configuration, set=set_, normal_velocity=normal_velocity,
        tangential_velocity=tangential_velocity, predictions=predictions,
        dq_measured_mean=np.full(7, 0.1 * k), dq_measured_std=np.zeros(7))


def _results(repetitions):
    cells = [_cell(name, "normal", v, 0.0, k) for name in ("a", "c")
             for k, v in enumerate((0.08, 0.12))]
    cells += [_cell("a", "tangential", 0.12, vy, k) for k, vy in enumerate((0.03, 0.06))]
    return types.SimpleNamespace(cells=cells,
                                 benchmark=types.SimpleNamespace(repetitions=repetitions))


@pytest.fixture
def figures(monkeypatch):
    caught = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: caught.append(fig) or path)
    yield caught
    for fig in caught:
        plots.plt.close(fig)


def test_fig9_with_one_repetition_says_why_it_has_no_lines(figures):
    plots.plot_measured_std(_results(1), "unused")
    fig, = figures
    for ax in fig.axes:
        assert not ax.get_lines()
        assert any("run --repetitions 2" in t.get_text() for t in ax.texts)
    assert not fig.legends


def test_fig9_with_repetitions_draws_every_joint(figures):
    plots.plot_measured_std(_results(3), "unused")
    fig, = figures
    assert all(len(ax.get_lines()) == 7 + 1 for ax in fig.axes)   # joints and the zero line
    assert "over 3 repetitions" in fig._suptitle.get_text()


def test_figs_10_to_12_are_titled_signed_and_plot_signed_errors(figures):
    results = _results(1)
    plots.plot_prediction_errors(results, "unused")
    assert len(figures) == 3
    for fig in figures:
        title = fig._suptitle.get_text()
        assert "signed" in title and "Absolute" not in title
        assert "Δq̇* - Δq̇°" in fig.axes[0].get_ylabel()
    # Joint 5 of the classical model is negative in every cell, and drawn so.
    joint5 = figures[0].axes[0].get_lines()[4]
    assert np.all(np.asarray(joint5.get_ydata()) < 0)


def test_fig8_says_how_many_repetitions_its_mean_is_over(figures):
    plots.plot_measured_jumps(_results(1), "unused")
    assert "over 1 repetition" in figures[0]._suptitle.get_text()
