"""PNG plots of a simulation run (matplotlib, headless)."""

from __future__ import annotations

import typing
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if typing.TYPE_CHECKING:
    from impact_drake.impact_report import ImpactReport
    from impact_drake.simulation import SimulationResult


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def _mark_impact(ax, impact_time):
    if impact_time is not None:
        ax.axvline(impact_time, color="k", ls="--", lw=1, label="impact detected")


def plot_contact_force(result: SimulationResult, path: str | Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    f = result.contact_force_W
    for i, axis in enumerate("xyz"):
        ax.plot(result.times, f[i], label=f"$f_{axis}$")
    ax.plot(result.times, np.linalg.norm(f, axis=0), "k", lw=1.5, label=r"$\|f\|$")
    _mark_impact(ax, result.impact_time)
    ax.set(xlabel="time [s]", ylabel="force on the tool [N]",
           title="Contact force (world)")
    ax.legend(loc="upper right", fontsize=8)
    _zoom_on_impact(ax, result)
    return _save(fig, path)


def _zoom_on_impact(ax, result, before=0.05, after=0.15):
    if result.impact_time is not None:
        ax.set_xlim(max(result.times[0], result.impact_time - before),
                    min(result.times[-1], result.impact_time + after))


def plot_tool_normal_velocity(result: SimulationResult, path: str | Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.times, result.tool_normal_velocity, label=r"$n^\top v_{tool}$")
    _mark_impact(ax, result.impact_time)
    ax.axhline(0.0, color="gray", lw=0.8)
    ax.set(xlabel="time [s]", ylabel="velocity along wall normal [m/s]",
           title="Tool-tip velocity along the wall normal (negative: approaching)")
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_joint_velocities(result: SimulationResult, path: str | Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    for i in range(result.v.shape[0]):
        ax.plot(result.times, result.v[i], label=f"joint {i + 1}")
    _mark_impact(ax, result.impact_time)
    ax.set(xlabel="time [s]", ylabel="joint velocity [rad/s]", title="Joint velocities")
    ax.legend(fontsize=7, ncol=4)
    return _save(fig, path)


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
                        color="tab:green", alpha=0.15, label="impact-aware constraints on")
    reference = getattr(result.scenario.controller, "reference_velocity", None)
    if reference is not None:
        ax.axhline(reference, color="tab:red", lw=1, ls=":", label="reference")
    _mark_impact(ax, result.impact_time)
    ax.set(xlabel="time [s]", ylabel="contact velocity [m/s]",
           title="Contact velocity along the normal (positive: approaching)")
    ax.legend(fontsize=7, loc="upper left")
    return _save(fig, path)


def plot_impulse_polyhedron(report: ImpactReport, path: str | Path) -> Path:
    """The QP paper's Fig. 5c: the impulse polyhedron at the pre-impact state
    and the measured impulse."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    poly = report.snapshot.polyhedron
    V, N = poly.vertices, poly.num_generators
    faces = [[V[i], V[(i + 1) % N], V[N + (i + 1) % N], V[N + i]] for i in range(N)]
    faces += [V[:N], V[N:]]
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(Poly3DCollection(faces, facecolor="tab:green", alpha=0.25,
                                         edgecolor="darkgreen", lw=0.6))
    iota = report.impact_impulse_W
    ax.scatter(*iota, color="red", marker="x", s=60,
               label=f"measured impulse ({'inside' if report.inside_polyhedron else 'outside'})")
    ax.plot(*np.stack([np.zeros(3), iota], axis=1), color="red", lw=1)
    points = np.vstack([V, iota, np.zeros(3)])
    center, half = points.mean(axis=0), np.ptp(points, axis=0).max() / 2 + 1e-9
    ax.set(xlim=(center[0] - half, center[0] + half), ylim=(center[1] - half, center[1] + half),
           zlim=(center[2] - half, center[2] + half),
           xlabel="$\\iota_x$ [N s]", ylabel="$\\iota_y$ [N s]", zlabel="$\\iota_z$ [N s]",
           title=f"Impulse polyhedron (mu = {poly.friction}, c_r in {list(poly.restitution)})")
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_joint_velocity_jumps(report: ImpactReport, path: str | Path) -> Path:
    """The QP paper's Fig. 7: measured against predicted joint-velocity jumps,
    with the range over the polyhedron's dq vertices (eq. 15)."""
    joints = np.arange(1, len(report.measured_dq) + 1)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    dq_vertices = report.snapshot.projections.dq_vertices[:, report.actuated]
    lo, hi = dq_vertices.min(axis=0), dq_vertices.max(axis=0)
    ax.bar(joints, hi - lo, bottom=lo, width=0.6, color="tab:green", alpha=0.25,
           label="polyhedron range (eq. 15)")
    width = 0.25
    ax.bar(joints - width / 2, report.measured_dq, width, label="measured $\\Delta\\dot q^\\circ$")
    predictions = report.predictions
    ax.bar(joints + width / 2, predictions.dq_crb[report.actuated], width,
           label="CRB prediction (eq. 21)")
    ax.axhline(0, color="gray", lw=0.8)
    ax.set(xlabel="joint", ylabel="joint-velocity jump [rad/s]", xticks=joints,
           title="Joint-velocity jumps: measured and predicted")
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_impulsive_torques(report: ImpactReport, summary: dict, path: str | Path) -> Path:
    """The QP paper's Fig. 8: impulsive joint torques J^T a iota / dt (eq. 16)
    from the measured impulse and the QP's bound over the polyhedron, as
    fractions of the hardware bounds (absolute values when there are none)."""
    joints = np.arange(1, len(report.measured_impulsive_torque) + 1)
    bounds = summary.get("impulsive_torque_bounds")
    scale = np.asarray(bounds, float) if bounds is not None else np.ones(len(joints))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.bar(joints - 0.2, np.abs(report.measured_impulsive_torque) / scale, 0.4,
           label="measured $|J^\\top a \\iota^\\circ / \\delta t|$")
    if summary.get("predicted_impulsive_torque_bound") is not None:
        ax.bar(joints + 0.2, np.asarray(summary["predicted_impulsive_torque_bound"]) / scale,
               0.4, label="QP: max over the polyhedron")
    if bounds is not None:
        ax.axhline(1.0, color="tab:red", label="bound")
        for j, b in zip(joints, bounds):
            ax.annotate(f"{b:g} N m", (j, 1.0), textcoords="offset points", xytext=(0, 3),
                        ha="center", fontsize=7, color="tab:red")
    ax.set(xlabel="joint", xticks=joints,
           ylabel="torque / bound" if bounds is not None else "impulsive torque [N m]",
           title=f"Impulsive joint torques (a = {report.peak_factor}, "
                 f"dt = {report.impact_duration * 1e3:.0f} ms)")
    ax.legend(fontsize=8)
    return _save(fig, path)


def WriteSimulationPlots(result: SimulationResult, out_dir: str | Path, name: str,
                         report: ImpactReport | None = None,
                         summary: dict | None = None) -> list[Path]:
    """Writes the run's plots (the impact plots when `report` is given);
    returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [
        plot_contact_force(result, out_dir / f"{name}.contact_force.png"),
        plot_tool_normal_velocity(result, out_dir / f"{name}.tool_normal_velocity.png"),
        plot_joint_velocities(result, out_dir / f"{name}.joint_velocities.png"),
        plot_contact_velocity(result, out_dir / f"{name}.contact_velocity.png"),
    ]
    if report is not None and report.snapshot is not None:
        paths += [
            plot_impulse_polyhedron(report, out_dir / f"{name}.impulse_polyhedron.png"),
            plot_joint_velocity_jumps(report, out_dir / f"{name}.joint_velocity_jumps.png"),
            plot_impulsive_torques(report, summary or {},
                                   out_dir / f"{name}.impulsive_torques.png"),
        ]
    return paths
