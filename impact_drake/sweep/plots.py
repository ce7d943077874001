"""PNG figures of a sweep, after the jump paper's Figs. 4, 5, 8, 9, 10-12.

Each takes the SweepResults of `RunSweep` and an output directory, and
returns the written path.
"""

from pathlib import Path

import numpy as np

from impact_drake.figures import save_figure, legend_below, plt
from impact_drake.sweep.paper import MODELS, PAPER_TABLE_I, PAPER_VELOCITIES
from impact_drake.sweep.records import SweepResults

LABELS = {"crb": "CRB (21)", "classical": r"classical (6), normal $\iota_c$", "gm": "GM (23)",
          "classical_full": r"classical (6), full $\iota_c$"}
SHORT_LABELS = {"crb": "CRB (21)", "classical": "classical (6)", "gm": "GM (23)"}
"""With the measured impulse the classical prediction uses the whole of it."""
COLORS = {"crb": "tab:blue", "classical": "tab:green", "gm": "tab:cyan",
          "classical_full": "tab:olive"}
JOINT_COLORS = plt.cm.tab10(np.arange(7))


def _panels(results):
    """[(title, x label, x values, cells)] per configuration, then tangential."""
    cells = results.cells
    panels = []
    for name in dict.fromkeys(c.configuration for c in cells if c.set == "normal"):
        group = [c for c in cells if c.set == "normal" and c.configuration == name]
        panels.append((f"configuration ({name})", "reference $v_n$ [m/s]",
                       [c.normal_velocity for c in group], group))
    group = [c for c in cells if c.set == "tangential"]
    if group:
        panels.append((f"tangential, ({group[0].configuration}), $v_n$ = "
                       f"{group[0].normal_velocity:g} m/s", "reference $v_y$ [m/s]",
                       [c.tangential_velocity for c in group], group))
    return panels


def _figure(results, height=3.4):
    panels = _panels(results)
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), height),
                             squeeze=False)
    return fig, list(zip(axes[0], panels))


def plot_average_error(results: SweepResults, out: str | Path) -> Path:
    """Fig. 4: the average prediction error (26) per cell for the three models."""
    fig, pairs = _figure(results)
    for ax, (title, xlabel, x, group) in pairs:
        for m in MODELS:
            ax.plot(x, [c.predictions.calculated_impulse[m].average_error
                        for c in group], "o-", color=COLORS[m], label=LABELS[m])
            name = group[0].configuration
            if group[0].set == "normal" and name in PAPER_TABLE_I[m]:
                ax.plot(PAPER_VELOCITIES, PAPER_TABLE_I[m][name], "x:", color=COLORS[m],
                        alpha=0.6, label=f"{LABELS[m]}, paper")
        ax.plot(x, [c.commanded_change_mean.average_error for c in group], "s--",
                color="0.5", ms=3, label="commanded change (diagnostic)")
        ax.set(title=title, xlabel=xlabel, ylabel="average error [rad/s]")
        ax.set_ylim(bottom=0)
    legend_below(fig, pairs[0][0])
    return save_figure(fig, Path(out) / "fig4_average_error.png")


def _per_joint(results, out, filename, values, ylabel, suptitle, empty_note=None):
    """One line per joint in each panel; with `empty_note` no lines (there is
    no data to draw), the note written on each panel instead."""
    fig, pairs = _figure(results, height=3.8)
    for ax, (title, xlabel, x, group) in pairs:
        ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
        if empty_note:
            if min(x) < max(x):  # one cell (one velocity) has no span to show
                ax.set_xlim(min(x), max(x))
            ax.set_yticks([])
            ax.text(0.5, 0.5, empty_note, ha="center", va="center", transform=ax.transAxes,
                    fontsize=9, bbox=dict(facecolor="white", edgecolor="0.6"))
            continue
        data = np.array([values(c) for c in group])
        for i in range(data.shape[1]):
            ax.plot(x, data[:, i], "o-", ms=3, color=JOINT_COLORS[i], label=f"joint {i + 1}")
        ax.axhline(0.0, color="k", lw=0.5)
    fig.suptitle(suptitle, fontsize=10)
    if not empty_note:
        legend_below(fig, pairs[0][0], ncol=7)
    return save_figure(fig, Path(out) / filename)


def _over_repetitions(results):
    """'over N repetition(s)' of the benchmark, for a title."""
    repetitions = results.benchmark.repetitions
    return f"over {repetitions} repetition{'s' if repetitions != 1 else ''}"


def plot_measured_jumps(results: SweepResults, out: str | Path) -> Path:
    """Fig. 8 (and Fig. 6 for the tangential set): mean measured dq° per joint."""
    return _per_joint(results, out, "fig8_measured_dq.png",
                      lambda c: c.dq_measured_mean, "mean measured Δq̇° [rad/s]",
                      f"Mean measured joint velocity jump {_over_repetitions(results)}")


def plot_measured_std(results: SweepResults, out: str | Path) -> Path:
    """Fig. 9: the standard deviation of dq° across the repetitions; with one
    repetition there is none, and the figure says so instead of drawing zeros."""
    return _per_joint(results, out, "fig9_dq_std.png",
                      lambda c: c.dq_measured_std, "std of Δq̇° [rad/s]",
                      "Standard deviation of the measured joint velocity jump "
                      + _over_repetitions(results),
                      empty_note="one repetition per cell: no spread\nto measure; "
                                 "run --repetitions 2\nor more for this figure"
                      if results.benchmark.repetitions == 1 else None)


def plot_prediction_errors(results: SweepResults, out: str | Path) -> list[Path]:
    """Figs. 10-12: the prediction error (25) per joint, per model: signed,
    e = dq* - dq°, which the paper calls "absolute" (per joint, not relative)."""
    paths = []
    for number, m in ((10, "classical"), (11, "crb"), (12, "gm")):
        paths.append(_per_joint(
            results, out, f"fig{number}_error_{m}.png",
            lambda c, m=m: c.predictions.calculated_impulse[m].absolute_error,
            "e = Δq̇* - Δq̇° [rad/s]",
            f"Prediction error (25) of {LABELS[m]}, signed: e = Δq̇* - Δq̇° "
            "(> 0: predicted above measured; the paper's \"absolute\" error)"))
    return paths


def plot_impulse_robustness(results: SweepResults, out: str | Path) -> Path:
    """Fig. 5: predictions with the calculated and the measured impulse (Sec.
    VI-A), for the second configuration (the paper's (c)): per joint at the
    highest velocity (left), average error per velocity (right)."""
    cells = [c for c in results.cells if c.set == "normal"]
    names = list(dict.fromkeys(c.configuration for c in cells))
    name = names[1] if len(names) > 1 else names[0]
    group = [c for c in cells if c.configuration == name]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.8))
    top = group[-1]
    joints = np.arange(1, 8)
    width = 0.12
    left.bar(joints - 3 * width, top.dq_measured_mean, width, color="tab:red",
             label="measured Δq̇°")
    for k, m in enumerate(MODELS):
        for j, source in enumerate(("calculated_impulse", "measured_impulse")):
            offset = (-2 + 2 * k + j) * width
            left.bar(joints + offset, getattr(top.predictions, source)[m].dq, width,
                     color=COLORS[m], alpha=1.0 if j == 0 else 0.5,
                     label=(f"{LABELS[m]}, ι calculated" if j == 0 else
                            f"{SHORT_LABELS[m]}, ι° measured"))
    left.axhline(0.0, color="k", lw=0.5)
    left.set(title=f"configuration ({name}), $v_n$ = {top.normal_velocity:g} m/s",
             xlabel="joint", ylabel="Δq̇ [rad/s]", xticks=joints)
    legend_below(fig, left, ncol=4)
    x = [c.normal_velocity for c in group]
    for m in MODELS:
        for source, style, label in (
                ("calculated_impulse", "o-", f"{LABELS[m]}, ι calculated"),
                ("measured_impulse", "s--", f"{SHORT_LABELS[m]}, ι° measured")):
            right.plot(x, [getattr(c.predictions, source)[m].average_error for c in group],
                       style, color=COLORS[m], label=label)
    right.set(title=f"configuration ({name}): average error (26)\n"
                    "solid: ι calculated, dashed: ι° measured; colours as left",
              xlabel="reference $v_n$ [m/s]", ylabel="average error [rad/s]")
    right.set_ylim(bottom=0)
    return save_figure(fig, Path(out) / "fig5_impulse_robustness.png")


def WriteSweepPlots(results: SweepResults, out: str | Path) -> list[Path]:
    """All the sweep's figures into `out`; returns their paths."""
    Path(out).mkdir(parents=True, exist_ok=True)
    return [plot_average_error(results, out), plot_measured_jumps(results, out),
            plot_measured_std(results, out), *plot_prediction_errors(results, out),
            plot_impulse_robustness(results, out)]
