"""PNG plots of a simulation run (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from impact_drake.figures import (  # noqa: E402
    draw_impulse_projection, inside_outside_text, legend_beside, save_figure,
    tangent_axes)
from impact_drake.single_arm.impact_report import ImpactReport  # noqa: E402
from impact_drake.single_arm.run_warnings import IMPACT_PLOTS  # noqa: E402
from impact_drake.single_arm.simulation_result import SimulationResult  # noqa: E402
from impact_drake.verdict import PolyhedronVerdict  # noqa: E402


#: The one sign convention of the velocity plots: the approach velocity -n^T v
#: along the wall's outward normal n, positive toward the wall (the QP paper's
#: contact velocity, Fig. 5b).
APPROACH_LABEL = "velocity toward the wall $-n^\\top v$ [m/s]"
APPROACH_SIGN = "$-n^\\top v$, > 0: approaching"
#: Which set a form's predicted impulsive-torque bound is the maximum over
#: (control/aware_forms.py: the form's extremes); the robust and lambda
#: forms', the polyhedron.
_SET_OF_FORM = {"predicted": "the predicted set", "calibrated": "the calibrated set"}


def _mark_impact(ax, result):
    """The detection time as a dashed line; on a run without an impact, a
    note on the plot that says so."""
    if result.impact_time is not None:
        ax.axvline(result.impact_time, color="k", ls="--", lw=1, label="impact detected")
        return
    touched = bool(np.any(np.linalg.norm(result.contact_force_W, axis=0) > 0.0))
    note = ("contact, but no impact detected" if touched else
            f"no contact: the tool never touched the wall\nin this run's "
            f"{result.times[-1] - result.times[0]:.2g} s")
    ax.text(0.5, 0.5, note, ha="center", va="center", transform=ax.transAxes,
            fontsize=10, bbox=dict(facecolor="white", edgecolor="0.6"))


def plot_contact_force(result: SimulationResult, path: str | Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    f = result.contact_force_W
    for i, axis in enumerate("xyz"):
        ax.plot(result.times, f[i], label=f"$f_{axis}$")
    ax.plot(result.times, np.linalg.norm(f, axis=0), "k", lw=1.5, label=r"$\|f\|$")
    _mark_impact(ax, result)
    ax.set(xlabel="time [s]", ylabel="force on the tool [N]",
           title="Contact force (world)")
    legend_beside(ax)
    _zoom_on_impact(ax, result)
    return save_figure(fig, path)


def _zoom_on_impact(ax, result, before=0.05, after=0.15, values=None):
    """The time axis from `before` the detection to `after` it; with
    `values` (samples at result.times, rows stacked) the value axis fitted to
    the samples shown, zero included."""
    if result.impact_time is None:
        return
    start = max(result.times[0], result.impact_time - before)
    stop = min(result.times[-1], result.impact_time + after)
    ax.set_xlim(start, stop)
    if values is not None:
        shown = np.atleast_2d(values)[:, (result.times >= start) & (result.times <= stop)]
        lo, hi = min(shown.min(), 0.0), max(shown.max(), 0.0)
        pad = 0.08 * max(hi - lo, 1e-9)
        ax.set_ylim(lo - pad, hi + pad)


def plot_tool_normal_velocity(result: SimulationResult, path: str | Path) -> Path:
    """The tool tip's velocity along the wall normal around the impact (the
    whole run is contact_velocity.png), in APPROACH_SIGN's convention."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.times, -result.tool_normal_velocity, label="tool tip $-n^\\top v$")
    _mark_impact(ax, result)
    ax.axhline(0.0, color="gray", lw=0.8)
    ax.set(xlabel="time [s]", ylabel=APPROACH_LABEL,
           title=f"Tool-tip velocity along the wall normal ({APPROACH_SIGN})")
    legend_beside(ax)
    _zoom_on_impact(ax, result, values=-result.tool_normal_velocity)
    return save_figure(fig, path)


def plot_joint_velocities(result: SimulationResult, path: str | Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    for i in range(result.v.shape[0]):
        ax.plot(result.times, result.v[i], label=f"joint {i + 1}")
    _mark_impact(ax, result)
    ax.set(xlabel="time [s]", ylabel="joint velocity [rad/s]", title="Joint velocities")
    legend_beside(ax)
    return save_figure(fig, path)


def plot_contact_velocity(result: SimulationResult, path: str | Path) -> Path:
    """The QP paper's Fig. 5b: contact velocity -n . v over time, the aware
    phase shaded, with the reference and the QP's commanded velocity."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.times, -result.tool_normal_velocity, label="measured $-n^\\top v$")
    logs, t = result.controller_logs, result.controller_log_times
    if "commanded_normal_velocity" in logs:
        ax.plot(t, -logs["commanded_normal_velocity"][0], "--", lw=1,
                label="QP command $-v_n^-(t_{k+1})$")
        aware = logs["qp_status"][2] > 0.5
        ax.fill_between(t, 0, 1, where=aware, transform=ax.get_xaxis_transform(),
                        color="tab:green", alpha=0.15, label="impact-aware\nconstraints on")
    reference = getattr(result.scenario.controller, "reference_velocity", None)
    if reference is not None:
        ax.axhline(reference, color="tab:red", lw=1, ls=":", label="reference")
    _mark_impact(ax, result)
    ax.set(xlabel="time [s]", ylabel=APPROACH_LABEL,
           title=f"Contact velocity along the wall normal ({APPROACH_SIGN})")
    legend_beside(ax)
    return save_figure(fig, path)


def _polyhedron_faces(V, N):
    """The polyhedron's faces as vertex loops, in the order of its rows A iota
    <= b: the N cone faces (rays i, i+1), then the c_lo and c_hi planes."""
    faces = [[V[i], V[(i + 1) % N], V[N + (i + 1) % N], V[N + i]] for i in range(N)]
    return faces + [V[:N], V[N:]]


def _verdict_row(verdict, N):
    """The row of A iota <= b that `verdict` (PolyhedronVerdict) names; None inside."""
    if verdict.inside:
        return None
    return verdict.index - 1 if verdict.face == "cone" else N + (verdict.face == "upper_plane")


def _draw_polyhedron_3d(ax, poly, iota, row):
    """The polyhedron in world axes, the face `row` (the one the impulse lies
    beyond, None: inside) in red, and the measured impulse."""
    V, N = poly.vertices, poly.num_generators
    faces = _polyhedron_faces(V, N)
    ax.add_collection3d(Poly3DCollection([f for k, f in enumerate(faces) if k != row],
                                         facecolor="tab:green", alpha=0.25,
                                         edgecolor="darkgreen", lw=0.6))
    if row is not None:
        ax.add_collection3d(Poly3DCollection([faces[row]], facecolor="tab:red", alpha=0.6,
                                             edgecolor="darkred", lw=1.2))
    ax.scatter(*iota, color="red", marker="x", s=80, depthshade=False)
    points = np.vstack([V, iota])
    lo, hi = points.min(axis=0), points.max(axis=0)
    margin = 0.05 * np.maximum(hi - lo, 1e-6)
    ax.set(xlim=(lo[0] - margin[0], hi[0] + margin[0]),
           ylim=(lo[1] - margin[1], hi[1] + margin[1]),
           zlim=(lo[2] - margin[2], hi[2] + margin[2]))
    for axis, name in zip((ax.xaxis, ax.yaxis, ax.zaxis), "xyz"):
        axis.set_major_locator(MaxNLocator(4))
        axis.set_label_text(f"$\\iota_{name}$ [N s]")
        axis.labelpad = 8 if name != "z" else 2
    ax.tick_params(labelsize=8)
    ax.set_box_aspect(None, zoom=1.1)
    ax.set_title("3-D, world axes" + ("" if row is None else
                                      "; red: the face the impulse lies beyond"), fontsize=10)


def _draw_face_distances(ax, poly, iota, row):
    """How far the impulse lies past each face: the signed distance A iota - b
    of every unit row (> 0: outside), the violated `row` red and labelled."""
    N = poly.num_generators
    distance = poly.A @ iota - poly.b
    names = [f"cone {i + 1}" for i in range(N)] + [
        f"$c_r$ = {poly.restitution[0]:g}\nplane", f"$c_r$ = {poly.restitution[1]:g}\nplane"]
    colors = ["tab:red" if d > 0 else "0.6" for d in distance]
    ax.bar(np.arange(len(distance)), distance, color=colors)
    ax.margins(y=0.15)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(distance)), names, fontsize=8)
    ax.set_ylabel("distance past the face [N s]\n(> 0: outside it)")
    if row is not None:
        ax.annotate(f"{distance[row]:+.3f} N s", (row, distance[row]), ha="center",
                    va="bottom", xytext=(0, 3), textcoords="offset points", fontsize=9,
                    color="tab:red")
    ax.set_title("The measured impulse against each face of the polyhedron "
                 "($A\\iota - b$ per unit face normal)", fontsize=10)


def plot_impulse_polyhedron(report: ImpactReport, summary, path: str | Path) -> Path:
    """The QP paper's Fig. 5c: the impulse polyhedron at the pre-impact state
    and the measured impulse, in 3-D (world axes, each scaled to the data),
    projected onto the two (tangential, normal) planes, and its distance past
    every face (the polyhedron's rows, eq. 12): the figure shows why the
    impulse is outside, with `summary`'s (RunSummary) polyhedron verdict."""
    poly = report.snapshot.polyhedron
    V = poly.vertices
    iota, n = report.impact_impulse_W, report.normal_W
    verdict = PolyhedronVerdict(**summary.polyhedron_verdict)
    row = _verdict_row(verdict, poly.num_generators)
    fig = plt.figure(figsize=(16, 9.5))
    grid = fig.add_gridspec(2, 3, width_ratios=(1.7, 1, 1))  # spaced by tight_layout
    _draw_polyhedron_3d(fig.add_subplot(grid[:, 0], projection="3d"), poly, iota, row)
    for k, (tangent, name) in enumerate(tangent_axes(n)):
        panel = fig.add_subplot(grid[0, k + 1])
        draw_impulse_projection(panel, V, iota, tangent, n, f"world {name}")
        panel.set_title(f"projected onto (world {name}, normal)", fontsize=10)
    # The legend in the free corner above the 3-D panel, off every panel's data.
    fig.legend(*panel.get_legend_handles_labels(), loc="upper left",
               bbox_to_anchor=(0.02, 0.9), fontsize=9)
    _draw_face_distances(fig.add_subplot(grid[1, 1:]), poly, iota, row)
    fig.suptitle(f"Impulse polyhedron at the pre-impact state (mu = {poly.friction:g}, "
                 f"c_r in [{poly.restitution[0]:g}, {poly.restitution[1]:g}])\n"
                 + inside_outside_text(V, iota, n, report.inside_polyhedron,
                                       report.impact_impulse_duration, verdict))
    return save_figure(fig, path)


def plot_joint_velocity_jumps(report: ImpactReport, path: str | Path) -> Path:
    """The QP paper's Fig. 7: measured against predicted joint-velocity jumps,
    with the range over the polyhedron's dq vertices (eq. 15). The measured
    jump of the jump paper's window (5 ms before to 20 ms after detection)
    holds the retract command too; the compression phase's jump is beside it."""
    joints = np.arange(1, len(report.measured_dq) + 1)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    dq_vertices = report.snapshot.projections.dq_vertices[:, report.actuated]
    lo, hi = dq_vertices.min(axis=0), dq_vertices.max(axis=0)
    ax.bar(joints, hi - lo, bottom=lo, width=0.8, color="tab:green", alpha=0.25,
           label="polyhedron range (eq. 15)")
    width = 0.22
    ax.bar(joints - width, report.measured_dq, width,
           label="measured $\\Delta\\dot q^\\circ$,\n-5 to +20 ms of detection")
    ax.bar(joints, report.measured_dq_compression, width, color="tab:purple",
           label="measured, compression\nphase only")
    ax.bar(joints + width, report.predictions.dq_crb[report.actuated], width,
           label="CRB prediction (eq. 21)")
    ax.axhline(0, color="gray", lw=0.8)
    ax.set(xlabel="joint", ylabel="joint-velocity jump [rad/s]", xticks=joints,
           title="Joint-velocity jumps: measured and predicted")
    legend_beside(ax)
    return save_figure(fig, path)


def plot_impulsive_torques(report: ImpactReport, summary, path: str | Path) -> Path:
    """The QP paper's Fig. 8: impulsive joint torques J^T a iota / dt (eq. 16)
    from the measured impulse and the QP's bound over the polyhedron (the
    predicted set in the predicted form; `summary` the run's RunSummary), as
    fractions of the hardware bounds (absolute values when there are none)."""
    joints = np.arange(1, len(report.measured_impulsive_torque) + 1)
    bounds = summary.impulsive_torque_bounds
    scale = np.asarray(bounds, float) if bounds is not None else np.ones(len(joints))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.bar(joints - 0.2, np.abs(report.measured_impulsive_torque) / scale, 0.4,
           label="measured $|J^\\top a \\iota^\\circ / \\delta t|$,\n$\\iota^\\circ$ over the "
                 f"force transient\n({report.impact_impulse_duration * 1e3:.1f} ms)")
    if summary.predicted_impulsive_torque_bound is not None:
        ax.bar(joints + 0.2, np.asarray(summary.predicted_impulsive_torque_bound) / scale,
               0.4, label="QP: max over\n" + _SET_OF_FORM.get(summary.form, "the polyhedron"))
    ax.set(xlabel="joint", xticks=joints,
           ylabel="torque / bound" if bounds is not None else "impulsive torque [N m]",
           title=f"Impulsive joint torques (a = {report.peak_factor:g}, "
                 f"dt = {report.impact_duration * 1e3:.0f} ms)")
    if bounds is not None:
        ax.axhline(1.0, color="tab:red", label="bound")
        ax.set(xlabel="joint (its bound [N m])",
               xticklabels=[f"{j}\n({b:g})" for j, b in zip(joints, bounds)])
    legend_beside(ax)
    return save_figure(fig, path)


def WriteSimulationPlots(result: SimulationResult, out_dir: str | Path, name: str,
                         report: ImpactReport | None, summary) -> list[Path]:
    """Writes the run's plots (the impact plots when `report` has the
    pre-impact polyhedron), `summary` its summary.RunSummary; returns their
    paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [
        plot_contact_force(result, out_dir / f"{name}.contact_force.png"),
        plot_tool_normal_velocity(result, out_dir / f"{name}.tool_normal_velocity.png"),
        plot_joint_velocities(result, out_dir / f"{name}.joint_velocities.png"),
        plot_contact_velocity(result, out_dir / f"{name}.contact_velocity.png"),
    ]
    if report is not None and report.snapshot is not None:
        polyhedron, jumps, torques = (out_dir / f"{name}.{plot}.png" for plot in IMPACT_PLOTS)
        paths += [
            plot_impulse_polyhedron(report, summary, polyhedron),
            plot_joint_velocity_jumps(report, jumps),
            plot_impulsive_torques(report, summary, torques),
        ]
    return paths
