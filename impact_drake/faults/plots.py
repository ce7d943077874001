"""The campaign's figure: each run's largest impulsive torque and post-impact
joint velocity against its bound, per fault against the fault's value, one
colour per form (imported on its own: it loads matplotlib)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator  # noqa: E402
from matplotlib.transforms import offset_copy  # noqa: E402

from impact_drake.faults.jobs import NOMINAL  # noqa: E402
from impact_drake.faults.records import CampaignResults  # noqa: E402
from impact_drake.figures import save_figure  # noqa: E402

FORM_COLORS = {"robust": "tab:blue", "lambda": "tab:orange", "predicted": "tab:green",
               "calibrated": "tab:purple", "unaware": "tab:red"}
#: (margin field, marker, line style, legend label) per bounded quantity.
QUANTITIES = (("torque_margin", "o", "-", "impulsive torque (eq. 30)"),
              ("velocity_margin", "s", "--", "post-impact joint velocity (eq. 29)"))
#: The smallest ratio drawn (a ratio of 0 has no place on a log axis).
SMALLEST_RATIO = 1e-3
#: Horizontal spacing of the forms at one fault value, in points, so that
#: equal results of two forms stay visible side by side.
FORM_DODGE = 7.0


def _ratio(margin):
    """max |x| / bound from a margin (max |x| / bound - 1), clipped for a log axis."""
    return max(margin + 1.0, SMALLEST_RATIO)


def _draw_form(ax, runs, color, transform):
    """One form's runs of one fault: per quantity a line and a marker per run,
    hollow where the precondition does not hold, ringed where the impulse lies
    outside its polyhedron, crossed where it lies outside the calibrated set
    (a mismatch fallback). Drawn through the form's dodged `transform`, which
    autoscaling ignores: the data limits are updated by hand."""
    values = [r.value for r in runs]
    for field, marker, style, _ in QUANTITIES:
        ratios = [_ratio(getattr(r, field)) for r in runs]
        ax.update_datalim(list(zip(values, ratios)))
        ax.plot(values, ratios, color=color, lw=1.0, ls=style, transform=transform)
        for r, ratio in zip(runs, ratios):
            ax.plot(r.value, ratio, ls="none", marker=marker, ms=5, color=color,
                    mfc=color if r.precondition_holds else "none", transform=transform)
    for r in runs:
        if r.impulse_inside_polyhedron is False:
            ax.plot(r.value, _ratio(r.torque_margin), ls="none", marker="o", ms=10,
                    mfc="none", mec="k", mew=0.8, transform=transform,
                    gid="outside_polyhedron")
        if r.calibration_inside is False:
            ax.plot(r.value, _ratio(r.torque_margin), ls="none", marker="x", ms=9, color="k",
                    mew=1.0, transform=transform, gid="calibration_mismatch")


def _legend_handles(forms):
    """Markers as drawn: a colour per form, a marker and line per quantity,
    hollow, ring, cross (with the calibrated form), the fault-free run and
    the bound."""
    handles = [Line2D([], [], color=FORM_COLORS[f], marker="o", ls="-", label=f)
               for f in forms]
    handles += [Line2D([], [], color="0.3", marker=marker, ls=style, label=label)
                for _, marker, style, label in QUANTITIES]
    handles += [
        Line2D([], [], color="0.3", marker="o", mfc="none", ls="none",
               label="hollow: precondition does not hold"),
        Line2D([], [], color="k", marker="o", ms=10, mfc="none", mew=0.8, ls="none",
               label="ringed: impulse outside its polyhedron")]
    if "calibrated" in forms:
        handles.append(Line2D([], [], color="k", marker="x", ms=9, ls="none",
                              label="crossed: outside the calibrated set (fallback)"))
    handles += [
        Line2D([], [], color="0.3", lw=0.8, ls=":", label="dotted: the form's fault-free "
               "run (torque)"),
        Line2D([], [], color="k", lw=1.2, label="the bound (ratio 1)")]
    return handles


def _log_ratio_axis(ax):
    """A log y axis labelled in plain numbers at 1, 2 and 5 per decade."""
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    ax.yaxis.set_minor_locator(NullLocator())


def WriteMarginPlot(results: CampaignResults, path: Path) -> Path:
    """violation_margin.png: per fault, each form's largest |impulsive torque|
    and |post-impact q_dot| over its bound (max over the joints) against the
    fault's value, on a log axis where 1 is the bound; hollow markers where the
    precondition does not hold, a ring where the impulse lies outside its
    polyhedron, a cross where it lies outside the calibrated set, the
    fault-free run's torque ratio as a dotted line."""
    faults = list(dict.fromkeys(r.fault for r in results.impacts if r.fault != NOMINAL))
    forms = [f for f in FORM_COLORS if any(r.form == f for r in results.impacts)]
    columns = min(3, len(faults))
    rows = (len(faults) + columns - 1) // columns
    figure, axes = plt.subplots(rows, columns, figsize=(5 * columns, 3.8 * rows),
                                squeeze=False)
    for ax in axes.flat[len(faults):]:
        ax.set_visible(False)
    for ax, fault in zip(axes.flat, faults):
        for k, form in enumerate(forms):
            color = FORM_COLORS[form]
            nominal = [r for r in results.impacts if r.fault == NOMINAL and r.form == form
                       and r.torque_margin is not None]
            if nominal:
                ax.axhline(_ratio(nominal[0].torque_margin), color=color, lw=0.8, ls=":")
            runs = sorted((r for r in results.impacts if r.fault == fault and r.form == form
                           and r.torque_margin is not None), key=lambda r: r.value)
            if runs:
                dodge = offset_copy(ax.transData, fig=figure, units="points",
                                    x=(k - (len(forms) - 1) / 2) * FORM_DODGE)
                _draw_form(ax, runs, color, dodge)
        ax.set_xticks(sorted({r.value for r in results.impacts if r.fault == fault}))
        ax.axhline(1.0, color="k", lw=1.2)
        unit = next((r.unit for r in results.impacts if r.fault == fault), "")
        ax.set_xlabel(f"{fault} [{unit}]" if unit else fault)
        ax.set_ylabel("max over joints |x| / bound")
        _log_ratio_axis(ax)
        ax.margins(x=0.15, y=0.12)
        ax.autoscale_view()
        ax.grid(alpha=0.3)
    figure.legend(handles=_legend_handles(forms), loc="upper center",
                  bbox_to_anchor=(0.5, 0.0), ncol=4, fontsize=8)
    figure.suptitle("Each run's largest impulsive torque and post-impact joint velocity "
                    "against its bound (> 1: over the bound)")
    return save_figure(figure, path)
