"""PNG plots of a dual-arm run: the QP paper's Figs. 12-13 for two palms, the
box's velocity and the grasp force."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from impact_drake.dual_arm.summary import controller_state  # noqa: E402
from impact_drake.figures import (  # noqa: E402
    save_figure, draw_impulse_projection, inside_outside_text, legend_beside, legend_below)
from impact_drake.verdict import PolyhedronVerdict  # noqa: E402


def _shade(ax, times, mask, label):
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    for start, stop in zip(edges[::2], edges[1::2]):
        ax.axvspan(times[start], times[min(stop, len(times) - 1)], color="tab:blue",
                   alpha=0.15, label=label)
        label = None


def WriteDualArmPlots(result, directory, name, summary) -> list:
    directory = Path(directory)
    paths, built = [], result.built
    normals = built.controller.program.normals_W
    arms = built.scene.controller_model.arms
    stride = max(1, len(result.times) // 2000)
    ks = np.arange(0, len(result.times), stride)
    t = result.times[ks]
    phase = result.controller_logs["arm_phase"]
    # Fig. 13: each palm's contact velocity along its approach direction.
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, ax in enumerate(axes):
        speeds = [-normals[i] @ arms[i].impact_model.Calc(*controller_state(result, k))
                  .contact_velocity_W for k in ks]
        _shade(ax, result.controller_times, phase[i] > 0.5, "aware constraints on")
        ax.plot(t, speeds, label="palm velocity toward the box $-n^\\top v$")
        ax.axhline(result.scenario.dual_arm.reference_velocity, color="k", ls="--", lw=0.8,
                   label="reference")
        impact = summary.contacts[i].impact_time
        if impact is not None:
            ax.axvline(impact, color="tab:red", lw=0.8, label="contact")
        ax.set_ylabel(f"{arms[i].name} palm [m/s]")
    legend_beside(axes[0])
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Palm velocities along their normals ($-n^\\top v$, > 0: approaching; "
                 "cf. QP paper Fig. 13)")
    paths.append(save_figure(fig, directory / f"{name}.contact_velocity.png"))
    # Fig. 12: each impulse and its polyhedron, in (tangential z, normal) axes.
    # Projected onto the (world z, normal) plane; a point inside a projection
    # can be outside the 3-D polyhedron: each panel says which.
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4))
    for i, ax in enumerate(axes):
        contact = summary.contacts[i]
        if contact.polyhedron_vertices_W is None:
            ax.set_title(f"{arms[i].name} palm")
            ax.text(0.5, 0.5, "no contact", ha="center", transform=ax.transAxes)
            continue
        V, iota = np.asarray(contact.polyhedron_vertices_W), np.asarray(contact.impulse_W)
        draw_impulse_projection(ax, V, iota, np.eye(3)[2], normals[i], "world z")
        verdict = (None if contact.polyhedron_verdict is None
                   else PolyhedronVerdict(**contact.polyhedron_verdict))
        ax.set_title(f"{arms[i].name} palm\n" + inside_outside_text(
            V, iota, normals[i], contact.impulse_inside_polyhedron, contact.impact_duration,
            verdict), fontsize=8)
    legend_below(fig, axes[0], ncol=2)
    fig.suptitle("Impulses and impulse polyhedra, projected onto (world z, normal) "
                 "(cf. QP paper Fig. 12)")
    paths.append(save_figure(fig, directory / f"{name}.impulse_polyhedra.png"))
    # Box velocity and grasp force.
    _, v_box, _ = result.box_pose_and_velocity()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for axis, label in enumerate("xyz"):
        axes[0].plot(result.times, v_box[axis], label=f"v_{label}")
    axes[0].set_ylabel("box velocity [m/s]")
    legend_beside(axes[0])
    # The right palm dashed over the left's wider line: equal forces stay visible.
    for i, style in enumerate((dict(lw=2.5), dict(lw=1.0, ls="--"))):
        axes[1].plot(result.times, normals[i] @ result.contact_force_W[i],
                     label=f"{arms[i].name} palm normal force", **style)
    axes[1].axhline(result.scenario.grasp.squeeze_force, color="k", ls=":", lw=0.8,
                    label="squeeze target")
    axes[1].set_ylabel("force [N]")
    axes[1].set_xlabel("time [s]")
    legend_beside(axes[1])
    fig.suptitle("The box's velocity and the grasp force")
    paths.append(save_figure(fig, directory / f"{name}.box_and_grasp.png"))
    return paths
