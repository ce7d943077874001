"""A sphere model of the Panda's links and the impact tool, for the impact
postures' clearance and self-collision checks (the shipped URDF has visual
meshes only, no collision geometry).

Each Panda link holds SPHERES_PER_LINK spheres fitted to its visual mesh
(models/meshes/link*.obj, Franka's panda_description from example-robot-data,
in the link frame): k-means clusters of the mesh vertices, then each cluster's
minimum enclosing ball (Badoiu-Clarkson iteration), centre rounded to 1 mm and
radius rounded up to 1 mm. Every vertex of a link's mesh lies inside one of its
spheres (tests/test_posture_optimizer.py checks it on the shipped meshes), so
the model is conservative wherever the mesh's faces are (a face is within
about its own edge length of its vertices: under 1 cm here). The radii, 24-76
mm, are somewhat larger than cuRobo's published Panda spheres (NVlabs/curobo,
content/configs/robot/spheres/franka_mesh.yml: 20-60 mm), so the checks err
on the safe side. `python -m impact_drake.link_spheres` prints the fit again.

The tool's spheres cover models/impact_tool.sdf's mount cylinder (r 45 mm,
length 20 mm) and its shaft (r 20 mm) up to the hemispherical tip, which is
the striking body and is not checked against the wall.

SELF_COLLISION_PAIRS: the pairs checked for self-collision, cuRobo's Panda
(NVlabs/curobo, content/configs/robot/franka.yml, `self_collision_ignore`)
with the tool in the place of the hand: links that share a joint, or whose
shapes overlap at every posture through it, are not checked.
"""

import sys
from dataclasses import dataclass

import numpy as np

SPHERES_PER_LINK = 12

#: (x, y, z, radius) per sphere in the body frame, m (see the module docstring).
PANDA_LINK_SPHERES = {
    "panda_link0": [(0.019, -0.027, 0.11, 0.063), (-0.121, -0.032, 0.004, 0.051),
        (-0.001, -0.059, 0.021, 0.046), (-0.012, 0.06, 0.034, 0.061),
        (-0.057, 0.007, 0.104, 0.065), (-0.116, 0.035, 0.029, 0.055),
        (0.046, 0.001, 0.025, 0.063), (-0.013, -0.051, 0.086, 0.049),
        (-0.061, 0.002, 0.002, 0.05), (0.014, 0.042, 0.1, 0.06),
        (-0.075, -0.054, 0.049, 0.054), (-0.105, -0.017, 0.062, 0.044)],
    "panda_link1": [(-0.015, 0.012, -0.177, 0.058), (0.012, -0.085, 0.015, 0.052),
        (-0.004, -0.004, -0.071, 0.034), (0.019, -0.027, -0.007, 0.073),
        (0.044, -0.022, -0.103, 0.047), (-0.024, -0.054, -0.134, 0.061),
        (-0.03, -0.021, -0.017, 0.076), (0.01, -0.086, -0.045, 0.051),
        (0.014, 0.032, -0.133, 0.049), (-0.02, -0.087, 0.005, 0.052),
        (-0.041, 0.006, -0.109, 0.046), (0.019, -0.009, -0.174, 0.059)],
    "panda_link2": [(0.023, -0.18, -0.007, 0.055), (0.002, 0.029, 0.064, 0.071),
        (0.038, -0.105, 0.007, 0.049), (-0.027, -0.012, 0.021, 0.07),
        (-0.041, -0.101, 0.01, 0.046), (0.032, -0.014, 0.027, 0.071),
        (-0, -0.148, 0.048, 0.057), (-0.005, -0.065, 0.065, 0.051),
        (-0.001, -0.125, -0.03, 0.049), (0.024, -0.014, 0.087, 0.049),
        (-0.025, -0.174, -0.008, 0.055), (-0.024, -0, 0.088, 0.05)],
    "panda_link3": [(-0.012, -0.027, -0.1, 0.053), (0.109, 0.08, 0.011, 0.042),
        (0.017, -0, -0.004, 0.054), (0.119, 0.029, -0.021, 0.049),
        (0.047, 0.041, -0.085, 0.053), (0.019, 0.054, -0.018, 0.046),
        (-0.025, 0.028, -0.082, 0.057), (0.092, 0.026, 0.034, 0.053),
        (0.052, -0.01, -0.082, 0.054), (0.08, 0.085, -0.029, 0.041),
        (-0.009, -0.012, -0.045, 0.046), (0.06, 0.072, 0.018, 0.047)],
    "panda_link4": [(-0.095, 0.098, -0.032, 0.055), (0.024, -0.014, 0.079, 0.042),
        (-0.061, 0.014, -0.022, 0.054), (-0.034, 0.076, 0.052, 0.052),
        (0.037, 0.018, 0.028, 0.05), (-0.062, 0.015, 0.042, 0.052),
        (-0.11, 0.048, 0.002, 0.044), (0.004, -0.032, 0.024, 0.054),
        (-0.025, 0.092, -0.002, 0.057), (-0.001, 0.029, 0.085, 0.042),
        (-0.024, -0.015, 0.075, 0.045), (-0.099, 0.103, 0.026, 0.055)],
    "panda_link5": [(-0.01, -0.029, -0.231, 0.052), (-0.001, 0.092, 0.025, 0.042),
        (-0.006, 0.088, -0.115, 0.041), (-0.021, 0.094, -0.044, 0.04),
        (0.005, 0.06, -0.166, 0.05), (0.025, 0.097, -0.05, 0.044),
        (-0.03, 0.006, -0.213, 0.056), (-0, 0.018, 0, 0.048), (0.005, 0.042, -0.23, 0.055),
        (0.03, -0.007, -0.218, 0.057), (-0.019, 0.098, 0.004, 0.044),
        (0.018, 0.098, 0.007, 0.044)],
    "panda_link6": [(-0.029, 0.002, 0.012, 0.044), (0.104, 0.04, -0.003, 0.042),
        (0.059, -0.032, 0.035, 0.041), (0.023, 0.037, -0.014, 0.052),
        (0.102, -0.014, -0.03, 0.048), (-0.005, -0.027, 0.021, 0.047),
        (0.116, -0.018, 0.017, 0.047), (0.072, 0.054, -0.018, 0.04),
        (0.065, 0.023, 0.039, 0.044), (0.04, -0.018, -0.028, 0.05),
        (-0.001, 0.024, 0.029, 0.04), (0.078, 0.056, 0.023, 0.038)],
    "panda_link7": [(-0.024, -0.027, 0.079, 0.03), (0.038, 0.062, 0.086, 0.025),
        (0.048, 0.002, 0.06, 0.027), (-0.001, 0.048, 0.076, 0.03), (0.016, 0.026, 0.1, 0.028),
        (0.063, 0.039, 0.085, 0.024), (0.013, -0.023, 0.102, 0.028),
        (-0.02, 0.008, 0.102, 0.031), (0.039, 0.047, 0.063, 0.028),
        (0.006, -0.031, 0.055, 0.032), (-0.029, 0.008, 0.055, 0.033),
        (0.044, 0.005, 0.094, 0.025)],
}

#: The impact tool's spheres (its body frame: the flange, +z along the shaft).
TOOL_SPHERES = [(0.0, 0.0, 0.01, 0.047)] + [(0.0, 0.0, z, 0.023) for z in (0.03, 0.05, 0.07, 0.09)]

#: The tool's spheres checked against the wall: the mount only (the shaft
#: ends in the striking tip).
TOOL_WALL_SPHERES = 1

TOOL = "tool"
_CHAIN = (*PANDA_LINK_SPHERES, TOOL)
_NOT_CHECKED = {
    "panda_link0": {"panda_link1", "panda_link2"},
    "panda_link1": {"panda_link2", "panda_link3", "panda_link4"},
    "panda_link2": {"panda_link3", "panda_link4"},
    "panda_link3": {"panda_link4", "panda_link6"},
    "panda_link4": {"panda_link5", "panda_link6", "panda_link7"},
    "panda_link5": {"panda_link6", "panda_link7", TOOL},
    "panda_link6": {"panda_link7", TOOL},
    "panda_link7": {TOOL},
}
#: The (body, body) pairs whose spheres must stay apart.
SELF_COLLISION_PAIRS = tuple((a, b) for i, a in enumerate(_CHAIN) for b in _CHAIN[i + 1:]
                             if b not in _NOT_CHECKED.get(a, set()))


@dataclass(frozen=True)
class SphereClearances:
    """The smallest gap (m) between a checked sphere and the wall plane, and
    between the spheres of a self-collision pair; which body and pair."""
    wall: float
    wall_body: str
    self: float
    self_pair: tuple


@dataclass(frozen=True)
class WallBox:
    """The wall's collision boxes: per box its rotation R_WG (3 x 3), centre
    p_WG (3,) and half extents (3,), world frame."""
    rotations: tuple
    centres: tuple
    half_sizes: tuple

    def signed_distance(self, points_W: np.ndarray) -> np.ndarray:
        """Each point's signed distance (m, negative inside) to the nearest box."""
        out = np.full(len(points_W), np.inf)
        for R, p, h in zip(self.rotations, self.centres, self.half_sizes):
            local = np.abs((np.asarray(points_W) - p) @ R) - h
            outside = np.linalg.norm(np.maximum(local, 0.0), axis=1)
            out = np.minimum(out, outside + np.minimum(local.max(axis=1), 0.0))
        return out


class LinkSphereModel:
    """The spheres of a Panda arm model instance and its tool body, posed by
    a plant context."""

    def __init__(self, plant, robot, tool_body):
        self._bodies = {name: plant.GetBodyByName(name, robot) for name in PANDA_LINK_SPHERES}
        self._bodies[TOOL] = tool_body
        self._local = {name: np.array(PANDA_LINK_SPHERES.get(name, TOOL_SPHERES))
                       for name in self._bodies}

    def Calc(self, plant_context) -> dict:
        """body -> (k, 4) spheres in world: centres and radii."""
        out = {}
        for name, body in self._bodies.items():
            X_WB = body.EvalPoseInWorld(plant_context)
            local = self._local[name]
            out[name] = np.hstack([(X_WB.rotation().matrix() @ local[:, :3].T).T
                                   + X_WB.translation(), local[:, 3:]])
        return out

    def CalcClearances(self, plant_context, normal_W, point_W,
                       wall_box: WallBox | None = None) -> SphereClearances:
        """The clearances at `plant_context` from the wall (every Panda sphere
        and the tool's first TOOL_WALL_SPHERES): from `wall_box`, or without
        one from the wall's plane through `point_W` with outward normal
        `normal_W`; and between SELF_COLLISION_PAIRS."""
        spheres = self.Calc(plant_context)
        n, p = np.asarray(normal_W, float), np.asarray(point_W, float)

        def gap(s):
            distance = ((s[:, :3] - p) @ n if wall_box is None
                        else wall_box.signed_distance(s[:, :3]))
            return float(np.min(distance - s[:, 3]))

        wall = {name: gap(s) for name, s in spheres.items() if name != TOOL}
        wall[TOOL] = gap(spheres[TOOL][:TOOL_WALL_SPHERES])
        gaps = {}
        for a, b in SELF_COLLISION_PAIRS:
            A, B = spheres[a], spheres[b]
            distance = np.linalg.norm(A[:, None, :3] - B[None, :, :3], axis=2)
            gaps[(a, b)] = float(np.min(distance - A[:, None, 3] - B[None, :, 3]))
        wall_body, pair = min(wall, key=wall.get), min(gaps, key=gaps.get)
        return SphereClearances(wall=wall[wall_body], wall_body=wall_body, self=gaps[pair],
                                self_pair=pair)


def fit_link_spheres(vertices: np.ndarray, count: int = SPHERES_PER_LINK,
                     iterations: int = 30) -> np.ndarray:
    """(count, 4) spheres covering every row of `vertices`: k-means (farthest
    point seeding from the centroid, Lloyd iterations), then each cluster's
    minimum enclosing ball by Badoiu-Clarkson, rounded outward to 1 mm."""
    V = np.asarray(vertices, float)
    centres = [V[np.argmax(np.linalg.norm(V - V.mean(axis=0), axis=1))]]
    for _ in range(count - 1):
        nearest = np.min([np.linalg.norm(V - c, axis=1) for c in centres], axis=0)
        centres.append(V[np.argmax(nearest)])
    centres = np.array(centres)
    for _ in range(iterations):
        labels = np.argmin(np.linalg.norm(V[:, None] - centres[None], axis=2), axis=1)
        centres = np.array([V[labels == j].mean(axis=0) for j in range(count)])
    spheres = []
    for j in range(count):
        points = V[labels == j]
        c = points.mean(axis=0)
        for t in range(1, 301):
            c = c + (points[np.argmax(np.linalg.norm(points - c, axis=1))] - c) / (t + 1)
        c = np.round(c, 3)
        spheres.append((*c, np.ceil(np.linalg.norm(points - c, axis=1).max() * 1e3) / 1e3))
    return np.array(spheres)


def read_obj_vertices(path) -> np.ndarray:
    """The `v x y z` rows of an OBJ file."""
    with open(path) as f:
        return np.array([line.split()[1:4] for line in f if line.startswith("v ")], float)


def main() -> int:
    """Prints PANDA_LINK_SPHERES fitted again from models/meshes/."""
    from impact_drake.paths import MODELS_DIR
    for body in PANDA_LINK_SPHERES:
        spheres = fit_link_spheres(read_obj_vertices(MODELS_DIR / "meshes" /
                                                     f"{body.removeprefix('panda_')}.obj"))
        print(f'    "{body}": [' + ", ".join(
            "(" + ", ".join(f"{x:.3g}" for x in s) + ")" for s in spheres) + "],")
    return 0


if __name__ == "__main__":
    sys.exit(main())
