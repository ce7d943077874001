"""PNG plots of a dual-arm run: the QP paper's Figs. 12-13 for two palms, the
box's velocity and the grasp force."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

from impact_drake.dual_arm.summary import controller_state  # noqa: E402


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
        ax.plot(t, speeds, label="palm velocity along its normal")
        ax.axhline(result.scenario.dual_arm.reference_velocity, color="k", ls="--", lw=0.8,
                   label="reference")
        impact = summary["contacts"][i]["impact_time"]
        if impact is not None:
            ax.axvline(impact, color="tab:red", lw=0.8, label="contact")
        ax.set_ylabel(f"{arms[i].name} (m/s)")
        ax.legend(loc="lower right", fontsize=7)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("Contact velocities (cf. QP paper Fig. 13)")
    paths.append(directory / f"{name}_contact_velocity.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    # Fig. 12: each impulse and its polyhedron, in (tangential z, normal) axes.
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    for i, ax in enumerate(axes):
        contact = summary["contacts"][i]
        ax.set_title(arms[i].name)
        if contact["polyhedron_vertices_W"] is None:
            ax.text(0.5, 0.5, "no contact", ha="center", transform=ax.transAxes)
            continue
        V, iota = np.asarray(contact["polyhedron_vertices_W"]), np.asarray(contact["impulse_W"])
        # The polyhedron's projection onto the (world z, normal) plane: the
        # convex hull of its projected vertices (a linear image of a polytope).
        points = np.column_stack([V[:, 2], V @ normals[i]])
        hull = ConvexHull(points)
        ax.fill(*points[hull.vertices].T, color="tab:green", alpha=0.3,
                label="polyhedron (projection)")
        ax.scatter(*points.T, s=8, color="tab:green")
        ax.plot([iota[2]], [iota @ normals[i]], "rx", ms=10, mew=2,
                label=f"measured (inside in 3-D: {contact['impulse_inside_polyhedron']})")
        ax.set_xlabel("tangential impulse, world z (N s)")
        ax.set_ylabel("normal impulse (N s)")
        ax.legend(fontsize=7)
    fig.suptitle("Impulses and impulse polyhedra (cf. QP paper Fig. 12)")
    fig.tight_layout()
    paths.append(directory / f"{name}_impulse_polyhedra.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    # Box velocity and grasp force.
    _, v_box, _ = result.box_pose_and_velocity()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for axis, label in enumerate("xyz"):
        axes[0].plot(result.times, v_box[axis], label=f"v_{label}")
    axes[0].set_ylabel("box velocity (m/s)")
    axes[0].legend(fontsize=7)
    for i in range(2):
        axes[1].plot(result.times, normals[i] @ result.contact_force_W[i],
                     label=f"{arms[i].name} palm normal force")
    axes[1].axhline(result.scenario.grasp.squeeze_force, color="k", ls="--", lw=0.8,
                    label="squeeze target")
    axes[1].set_ylabel("force (N)")
    axes[1].set_xlabel("time (s)")
    axes[1].legend(fontsize=7)
    paths.append(directory / f"{name}_box_and_grasp.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
