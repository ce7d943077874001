"""feasible_speed/plots.py's feasible_speed.png on a hand-made study: the
title says how to read a form against the simulated safe speed."""

from impact_drake.feasible_speed import plots
from impact_drake.form_limits import FORMS


def _study(safe):
    return {"postures": {"per_posture": [
        {"limits": {form: {"speed": 0.03 * (k + 1) * (1 + i)} for i, form in enumerate(FORMS)},
         "simulated_safe_speed": {"speed": safe} if safe else None} for k in range(3)]}}


def test_the_title_says_a_form_above_the_safe_speed_is_unsafe(monkeypatch):
    caught = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: caught.append(fig) or path)
    plots.PlotFeasibleSpeeds(_study(0.1), "unused.png")
    plots.PlotFeasibleSpeeds(_study(None), "unused.png")
    with_line, without = (fig.axes[0].get_title() for fig in caught)
    assert "above the black line is unsafe" in with_line
    assert "black line" not in without      # no simulated safe speed drawn, none named
    for fig in caught:
        plots.plt.close(fig)
