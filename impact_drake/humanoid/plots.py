"""PNG plots of one humanoid grab, named after the QP paper's figures: Fig. 10
(snapshots, snapshots.py), Fig. 11
(the 18 ms impulse as a 1000, 500 or 200 Hz controller would sum it), Fig. 12
(each palm's chain-CRB impulse polyhedron with the measured impulse), Fig. 13
(palm approach speeds against the reference, the aware phase shaded), and the
balance: the COM velocity against the capture region before and after the
impacts, the capture point's track in the support polygon, and the pelvis
tilt."""

import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

from impact_drake.figures import (  # noqa: E402
    draw_impulse_projection, inside_outside_text, legend_beside, save_figure, tangent_axes)
from impact_drake.humanoid.grab_summary import BoxWindows, contact_of  # noqa: E402
from impact_drake.humanoid.snapshots import DrawSnapshots  # noqa: E402
from impact_drake.humanoid.whole_body_qp import SIDES  # noqa: E402
from impact_drake.humanoid.whole_body_qp_controller import (  # noqa: E402
    LOG_FIELDS, later_approach_start)

#: After first contact, the COM velocity of the "after" point (s).
AFTER_IMPACT = 0.02


def _polygon(ax, points, **style):
    hull = ConvexHull(points)
    ax.fill(*points[hull.vertices].T, **style)


def WriteGrabPlots(built, root_context, summary: dict, tracks, directory) -> list:
    """Writes the plots into `directory` and returns their paths. `summary`
    and `tracks`: the run's SummarizeGrab and CalcGrabTracks."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return [save_figure(draw(built, root_context, summary, tracks), directory / name)
            for draw, name in ((_Fig13, "fig13_palm_velocities.png"),
                               (_Fig11, "fig11_impulse_sampling.png"),
                               (_Fig12, "fig12_impulse_polyhedra.png"),
                               (_Balance, "balance.png"),
                               (_Fig10, "fig10_snapshots.png"))]


def _Fig10(built, root_context, summary, tracks):
    return DrawSnapshots(built, root_context, summary)


def _Fig13(built, root_context, summary, tracks):
    """Fig. 13: each palm's approach speed against each box's reference, the
    aware phases shaded."""
    qp = built.loggers["qp"].FindLog(root_context)
    times = tracks.times
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    windows = BoxWindows(built, root_context)
    for ax, side in zip(axes, SIDES):
        approach = qp.data()[LOG_FIELDS.index(f"approach_{side}")]
        aware_on = (qp.data()[LOG_FIELDS.index("aware")] == 1.0) & np.isfinite(approach)
        ax.fill_between(qp.sample_times(), 0.0, 1.0, where=aware_on, color="tab:blue",
                        alpha=0.15, transform=ax.get_xaxis_transform(),
                        label="aware rows on (eqs. 29-33)")
        ax.plot(times, tracks.approach_speed[side], label="palm, measured")
        for box, (start, end) in enumerate(windows):
            reference = built.references[box]
            if box:  # a later box's approach: its turn starts with its window
                reference = dataclasses.replace(reference,
                                                start_time=later_approach_start(start))
            inside = times[(times >= start) & (times < end)]
            ax.plot(inside, [reference.direction[side] @ reference.At(t, side)[1]
                             for t in inside], "k--", label=None if box else "reference")
            palm = contact_of(summary, side, box + 1)
            if palm["contact"]:
                ax.axvline(palm["impact_time"], color="tab:red", lw=0.8,
                           label=None if box else "first contact")
        ax.set(title=f"Fig. 13: {side} palm", xlabel="time [s]",
               ylabel="approach speed $-n^\\top v$ [m/s]")
    legend_beside(axes[1])
    return fig


def _judged(summary) -> list:
    """The contacts with an impact to judge (contact while approaching)."""
    return [c for c in summary["contacts"] if c.get("verdict") is not None]


def _Fig11(built, root_context, summary, tracks):
    """Fig. 11: the 18 ms normal impulse as 1000, 500 and 200 Hz sampling
    would sum it (range over the sampling phases), per palm and box."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    judged = _judged(summary)
    for i, palm in enumerate(judged):
        by_rate = palm["window_normal_impulse_by_rate"]
        rates = list(by_rate)
        lo, hi = np.array([by_rate[r] for r in rates]).T
        x = np.arange(len(rates)) + 0.2 * (i - 0.5 * (len(judged) - 1))
        ax.errorbar(x, 0.5 * (lo + hi), yerr=0.5 * (hi - lo), fmt="o", capsize=4,
                    label=palm["name"])
        ax.set_xticks(np.arange(len(rates)), [f"{r} Hz" for r in rates])
    ax.set(ylabel="normal impulse over 18 ms [N s]",
           title="Fig. 11: the impulse as sampled (range over sampling phases)")
    if ax.get_legend_handles_labels()[0]:  # no impact: nothing to label
        legend_beside(ax)
    return fig


def _Fig12(built, root_context, summary, tracks):
    """Fig. 12: each palm's chain-CRB polyhedron at each box, projected,
    with the measured impulses."""
    boxes = len(summary["boxes"])
    fig, axes = plt.subplots(2, 2 * boxes, figsize=(9 * boxes, 7), squeeze=False)
    for column, palm in enumerate(summary["contacts"]):
        if palm.get("verdict") is None:  # no contact, or not an approach
            continue
        poly = palm["polyhedron"]
        vertices, normal = np.array(poly["vertices"]), np.array(poly["normal"])
        impulse = np.array(palm["impulse_W"])
        for row, (tangent, name) in enumerate(tangent_axes(normal)):
            ax = axes[row, column]
            draw_impulse_projection(ax, vertices, impulse, tangent, normal, name)
            window = np.array(palm["impact_window_impulse_W"])
            ax.plot([window @ tangent], [window @ normal], "m+", ms=10, mew=2,
                    label="impulse over 18 ms")
            ax.set_title(f"Fig. 12: {palm['name']}", fontsize=9)
        axes[1, column].text(0.02, -0.35, inside_outside_text(
            vertices, impulse, normal, palm["polyhedron_verdict"]["inside"]),
            transform=axes[1, column].transAxes, fontsize=7, va="top")
    if axes[0, -1].get_legend_handles_labels()[0]:
        legend_beside(axes[0, -1])
    return fig


def _Balance(built, root_context, summary, tracks):
    """The COM velocity against the capture region before and after the
    impacts, the capture point in the feet, the pelvis tilt."""
    times = tracks.times
    touched = [p["impact_time"] for p in _judged(summary)]
    # Without an impact, both points are the last sample.
    first = min(touched) if touched else times[-1]
    before = max(int(np.searchsorted(times, first)) - 1, 0)
    after = min(int(np.searchsorted(times, first + AFTER_IMPACT)), len(times) - 1)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    # Eq. 3's region: c_dot in omega (S - c), S the support polygon.
    _polygon(axes[0], tracks.omega[before] * (tracks.support_xy - tracks.com_xy[before]),
             color="tab:green", alpha=0.3,
             label="capture region (LIP, before the impacts)")
    axes[0].plot(*tracks.com_velocity_xy[before], "ko", label="COM velocity before")
    axes[0].plot(*tracks.com_velocity_xy[after], "rx", ms=9, mew=2,
                 label=f"COM velocity {AFTER_IMPACT * 1e3:.0f} ms after")
    axes[0].set(xlabel="$\\dot c_x$ [m/s]", ylabel="$\\dot c_y$ [m/s]",
                title="COM velocity jump vs the capture region")
    axes[0].legend(fontsize=7)
    _polygon(axes[1], tracks.support_xy, color="tab:gray", alpha=0.3, label="support polygon")
    axes[1].plot(*tracks.capture_point_xy.T, lw=1, label="capture point")
    axes[1].set(xlabel="x [m]", ylabel="y [m]", aspect="equal",
                title="capture point in the feet")
    axes[1].legend(fontsize=7)
    axes[2].plot(times, tracks.pelvis_tilt_deg)
    axes[2].set(xlabel="time [s]", ylabel="pelvis tilt [deg]", title="pelvis tilt")
    return fig
