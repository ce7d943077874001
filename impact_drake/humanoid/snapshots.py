"""Fig. 10 of the QP paper (snapshots of the experiment) without a browser:
the G1 drawn as its kinematic tree (a segment from each body to its parent,
from the logged state of the simulated plant), the box as its edges, the
ramp and the table as their top faces, at the run's key instants."""

import itertools

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from pydrake.math import RigidTransform  # noqa: E402

from impact_drake.humanoid.diagram import TABLE_LENGTH  # noqa: E402

#: The box's and the surfaces' half sizes (m): models/humanoid/grab_box.sdf,
#: ramp.sdf (top face) and table.sdf (top face).
BOX_HALF_SIZE = np.array([0.075, 0.06, 0.075])
RAMP_HALF_SIZE = np.array([0.20, 0.15])
TABLE_HALF_SIZE = np.array([0.15, 0.15])
#: Fig. 10's panels per row (a two-box run has eight instants).
SNAPSHOTS_PER_ROW = 5


def key_instants(summary: dict, end: float) -> list:
    """(label, time) of the run's key instants: the start, then per box its
    first impact, the lift's end and the release, and the end, those the run
    reached."""
    found = [("start", 0.0)]
    boxes = summary.get("boxes", [])
    for box, figures in enumerate(boxes):
        impacts = [c["impact_time"] for c in summary["contacts"]
                   if c.get("verdict") is not None and c["box"] == box + 1]
        grasp, toss = figures.get("grasp"), figures.get("toss")
        tag = "" if len(boxes) == 1 else f" {box + 1}"
        found += [(f"impact{tag}", min(impacts) if impacts else None),
                  (f"lifted{tag}", grasp["evaluated_at"] if grasp and grasp["box_held"]
                   else None),
                  (f"release{tag}", toss["release_time"] if toss else None)]
    found.append(("end", end))
    return [(label, t) for label, t in found if t is not None and t <= end]


def _edges(corners):
    """The 12 edges of a box's 8 corners (index bits x, y, z)."""
    return [(corners[i], corners[j]) for i, j in itertools.combinations(range(8), 2)
            if bin(i ^ j).count("1") == 1]


def _face(X, half):
    """The closed outline (5 x 3) of the top face of half sizes `half` at pose X."""
    x, y = half
    return np.array([X @ np.array([sx * x, sy * y, 0.0])
                     for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1), (1, 1))])


def DrawSnapshots(built, root_context, summary: dict):
    """Fig. 10's figure: one 3-D panel per key instant."""
    plant = built.plant
    log = built.loggers["state"].FindLog(root_context)
    context = plant.CreateDefaultContext()
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(built.g1)]
    links = [(j.parent_body(), j.child_body()) for j in
             (plant.get_joint(i) for i in plant.GetJointIndices(built.g1))
             if j.parent_body().model_instance() == built.g1]
    instants = key_instants(summary, float(log.sample_times()[-1]))
    columns = min(len(instants), SNAPSHOTS_PER_ROW)
    rows = -(-len(instants) // columns)
    fig = plt.figure(figsize=(3.2 * columns, 4.0 * rows))
    tables = [built.box_poses[0].translation() + [box * TABLE_LENGTH, 0.0, -BOX_HALF_SIZE[2]]
              for box in range(len(built.box_poses))]
    for panel, (label, t) in enumerate(instants):
        k = min(int(np.searchsorted(log.sample_times(), t)), log.data().shape[1] - 1)
        plant.SetPositionsAndVelocities(context, log.data()[:, k])
        ax = fig.add_subplot(rows, columns, panel + 1, projection="3d")
        origin = {b.index(): b.EvalPoseInWorld(context).translation() for b in bodies}
        for parent, child in links:
            ax.plot(*np.array([origin[parent.index()], origin[child.index()]]).T, "k-", lw=1.2)
        for box, table in enumerate(tables):
            X_box = built.box_body(box).EvalPoseInWorld(context)
            corners = [X_box @ (BOX_HALF_SIZE * np.array(signs))
                       for signs in itertools.product((-1, 1), repeat=3)]
            for a, b in _edges(corners):
                ax.plot(*np.array([a, b]).T, color="tab:brown", lw=1.5)
            ax.plot(*_face(RigidTransform(table), TABLE_HALF_SIZE).T, color="tab:gray")
        if built.ramp_pose is not None:
            ax.plot(*_face(built.ramp_pose, RAMP_HALF_SIZE).T, color="tab:blue")
        ax.set(xlim=(-0.4, 0.8), ylim=(-0.6, 0.9), zlim=(0.0, 1.4), title=f"{label}, {t:.2f} s")
        ax.set_box_aspect((1.2, 1.5, 1.4))
        ax.view_init(elev=25, azim=35)
        ax.tick_params(labelsize=6)
    fig.suptitle("Fig. 10: snapshots of the run (kinematic tree from the logged state)")
    return fig
