"""A sphere model of the Panda's links and the impact tool, for the impact
postures' clearance and self-collision checks (the shipped URDF has visual
meshes only, no collision geometry).

Each Panda link holds SPHERES_PER_LINK spheres fitted to its visual mesh
(models/meshes/link*.obj, Franka's panda_description from example-robot-data,
in the link frame): k-means clusters of the mesh's vertices and of points
sampled on its faces (face_points: no sub-triangle edge over FACE_SPACING),
then each cluster's minimum enclosing ball (Badoiu-Clarkson iteration), its
radius plus FACE_SPACING / sqrt(3) (every point of a face is that close to a
sample), centre rounded to 1 mm and radius rounded up to 1 mm. So every point
of every face of a link's mesh lies inside one of its spheres
(tests/test_posture_optimizer.py checks the samples with that margin on the
shipped meshes). The radii, 28-64 mm, are somewhat larger than cuRobo's
published Panda spheres (NVlabs/curobo,
content/configs/robot/spheres/franka_mesh.yml: 20-60 mm), so the checks err
on the safe side. `python -m impact_drake.link_spheres` prints the fit again.

The tool's spheres cover models/impact_tool.sdf's mount cylinder (r 45 mm,
length 20 mm), its shaft (r 20 mm, each sphere r 23 mm covering 22.8 mm of
it) and its hemispherical tip (r 20 mm); only the mount is checked against the
wall, the shaft ending in the striking tip.

SELF_COLLISION_PAIRS: the pairs checked for self-collision, cuRobo's Panda
(NVlabs/curobo, content/configs/robot/franka.yml, `self_collision_ignore`)
with the tool in the place of the hand: links that share a joint, or whose
shapes overlap at every posture through it, are not checked.
"""

import sys
from dataclasses import dataclass

import numpy as np
from impact_drake.paths import MODELS_DIR

SPHERES_PER_LINK = 12

#: (x, y, z, radius) per sphere in the body frame, m (see the module docstring).
PANDA_LINK_SPHERES = {
    "panda_link0": [(0.005, -0.007, 0.132, 0.06), (-0.124, -0.023, 0.026, 0.061),
        (-0.017, 0.064, 0.028, 0.063), (-0.001, -0.067, 0.017, 0.054),
        (-0.06, 0.007, 0.103, 0.064), (0.04, 0.004, 0.013, 0.064),
        (-0.105, 0.044, 0.027, 0.063), (-0.04, 0.002, 0.002, 0.053),
        (-0.021, -0.05, 0.069, 0.061), (0.001, 0.048, 0.099, 0.064),
        (-0.074, -0.061, 0.037, 0.056), (0.045, -0.008, 0.083, 0.061)],
    "panda_link1": [(0.024, 0.019, -0.177, 0.057), (0.017, -0.085, 0.006, 0.056),
        (-0.041, -0.026, -0.081, 0.059), (0.032, -0.02, -0.04, 0.057),
        (0.037, -0.017, -0.112, 0.055), (0.003, -0.038, -0.164, 0.057),
        (-0.034, -0.022, 0.007, 0.056), (0.008, -0.081, -0.064, 0.061),
        (-0.004, 0.026, -0.127, 0.054), (-0.023, -0.081, 0.001, 0.058),
        (-0.029, 0.01, -0.165, 0.058), (0.019, -0.033, 0.029, 0.058)],
    "panda_link2": [(-0.004, 0.022, 0.083, 0.057), (-0.021, -0.176, -0.025, 0.057),
        (0.037, -0.086, 0.034, 0.06), (-0.014, -0.044, 0.015, 0.055),
        (-0.035, -0.105, 0.019, 0.06), (0.03, 0.009, 0.019, 0.057),
        (-0.01, -0.168, 0.033, 0.058), (-0.023, -0.038, 0.083, 0.061),
        (0.006, -0.127, -0.023, 0.055), (0.026, -0.009, 0.086, 0.057),
        (0.03, -0.168, -0.005, 0.057), (-0.024, 0.019, 0.023, 0.056)],
    "panda_link3": [(-0.024, -0.029, -0.099, 0.051), (0.101, 0.067, 0.014, 0.052),
        (0.031, -0.01, -0.001, 0.061), (0.028, 0.026, -0.103, 0.048),
        (0.085, 0.008, -0.041, 0.053), (0.023, 0.063, -0.036, 0.052),
        (-0.029, 0.029, -0.094, 0.051), (0.095, 0.015, 0.012, 0.059),
        (0.031, -0.029, -0.087, 0.051), (0.091, 0.068, -0.025, 0.054),
        (-0.012, -0.004, -0.051, 0.052), (0.062, 0.065, 0.019, 0.057)],
    "panda_link4": [(-0.113, 0.102, -0, 0.054), (0.025, -0.01, 0.074, 0.049),
        (-0.051, 0.008, -0.011, 0.062), (-0.024, 0.068, -0.002, 0.055),
        (0.03, 0.018, 0.017, 0.047), (-0.069, 0.031, 0.056, 0.056),
        (-0.094, 0.06, -0.004, 0.054), (0.008, -0.028, 0.016, 0.053),
        (-0.067, 0.104, -0.028, 0.057), (0.001, 0.034, 0.078, 0.049),
        (-0.019, -0.018, 0.069, 0.054), (-0.07, 0.101, 0.024, 0.057)],
    "panda_link5": [(-0.012, -0.024, -0.235, 0.057), (0.02, 0.102, 0.009, 0.05),
        (-0.003, 0.085, -0.118, 0.05), (-0.026, 0.038, -0.014, 0.054),
        (0.006, 0.061, -0.179, 0.056), (0.002, 0.095, -0.054, 0.049),
        (-0.015, 0.011, -0.183, 0.057), (-0.001, 0.05, 0.039, 0.055),
        (-0.015, 0.026, -0.242, 0.057), (0.028, 0.042, -0.011, 0.055),
        (0.035, -0.001, -0.228, 0.058), (-0.024, 0.102, 0.007, 0.05)],
    "panda_link6": [(-0.02, -0.004, -0.003, 0.05), (0.088, 0.055, -0.014, 0.046),
        (0.097, -0.031, -0.028, 0.046), (0.059, 0.005, 0.041, 0.048),
        (0.019, 0.044, -0.004, 0.049), (0.102, -0.036, 0.021, 0.047),
        (-0.006, 0.025, 0.03, 0.044), (0.055, 0.003, -0.022, 0.052),
        (0.035, -0.045, 0.003, 0.048), (0.11, 0.02, -0.001, 0.049),
        (0.082, 0.059, 0.014, 0.045), (-0.004, -0.024, 0.032, 0.044)],
    "panda_link7": [(-0.023, -0.029, 0.079, 0.035), (0.062, 0.04, 0.082, 0.028),
        (0.002, 0.039, 0.068, 0.034), (0.03, -0.004, 0.063, 0.034),
        (0.044, 0.01, 0.087, 0.031), (0.037, 0.062, 0.087, 0.028),
        (-0.026, 0.008, 0.065, 0.037), (-0.001, -0.033, 0.062, 0.035),
        (0.014, -0.016, 0.099, 0.036), (0.033, 0.037, 0.067, 0.035),
        (0.005, 0.037, 0.092, 0.036), (-0.02, 0.007, 0.097, 0.035)],
}

#: The impact tool's spheres (its body frame: the flange, +z along the shaft).
TOOL_SPHERES = [(0.0, 0.0, 0.01, 0.047)] + [(0.0, 0.0, z, 0.023)
                                            for z in (0.03, 0.05, 0.07, 0.09, 0.11)]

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


#: The spacing (m) of the points sampled on each mesh face for the fit: every
#: point of a face is within FACE_SPACING / sqrt(3) of a sampled point, which
#: every radius adds.
FACE_SPACING = 0.005


def face_points(vertices: np.ndarray, faces: np.ndarray,
                spacing: float = FACE_SPACING) -> np.ndarray:
    """The vertices and, on each triangle, the points of a barycentric grid
    of k divisions (k = its longest edge / spacing, rounded up), so that
    every sub-triangle's edges are at most `spacing`."""
    V, F = np.asarray(vertices, float), np.asarray(faces, int)
    triangles = V[F]
    longest = np.max(np.linalg.norm(triangles - np.roll(triangles, 1, axis=1), axis=2), axis=1)
    divisions = np.maximum(np.ceil(longest / spacing), 1).astype(int)
    out = [V]
    for k in np.unique(divisions):
        grid = np.array([(k - i - j, i, j) for i in range(k + 1) for j in range(k + 1 - i)],
                        float) / k
        out.append(np.einsum("pb,tbd->tpd", grid, triangles[divisions == k]).reshape(-1, 3))
    return np.vstack(out)


def _nearest(points: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """The index of each point's nearest centre."""
    squared = (points**2).sum(axis=1)[:, None] - 2.0 * points @ centres.T \
        + (centres**2).sum(axis=1)[None]
    return np.argmin(squared, axis=1)


def fit_link_spheres(points: np.ndarray, count: int = SPHERES_PER_LINK,
                     iterations: int = 30, margin: float = FACE_SPACING / np.sqrt(3.0)
                     ) -> np.ndarray:
    """(count, 4) spheres covering every row of `points` with `margin` to
    spare: k-means (farthest point seeding from the centroid, Lloyd
    iterations), then each cluster's minimum enclosing ball by
    Badoiu-Clarkson, its radius plus `margin`, rounded outward to 1 mm."""
    P = np.asarray(points, float)
    centres = [P[np.argmax(np.linalg.norm(P - P.mean(axis=0), axis=1))]]
    for _ in range(count - 1):
        nearest = np.min([np.linalg.norm(P - c, axis=1) for c in centres], axis=0)
        centres.append(P[np.argmax(nearest)])
    centres = np.array(centres)
    for _ in range(iterations):
        labels = _nearest(P, centres)
        centres = np.array([P[labels == j].mean(axis=0) for j in range(count)])
    labels = _nearest(P, centres)
    spheres = []
    for j in range(count):
        cluster = P[labels == j]
        c = cluster.mean(axis=0)
        for t in range(1, 301):
            c = c + (cluster[np.argmax(np.linalg.norm(cluster - c, axis=1))] - c) / (t + 1)
        c = np.round(c, 3)
        radius = np.linalg.norm(cluster - c, axis=1).max() + margin
        spheres.append((*c, np.ceil(radius * 1e3) / 1e3))
    return np.array(spheres)


def read_obj(path) -> tuple[np.ndarray, np.ndarray]:
    """The vertices (`v x y z`) and triangles (`f a b c`, 0-based) of an OBJ file."""
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                vertices.append(line.split()[1:4])
            elif line.startswith("f "):
                faces.append([int(entry.split("/")[0]) - 1 for entry in line.split()[1:4]])
    return np.array(vertices, float), np.array(faces, int)


def main() -> int:
    """Prints PANDA_LINK_SPHERES fitted again from models/meshes/."""
    for body in PANDA_LINK_SPHERES:
        mesh = read_obj(MODELS_DIR / "meshes" / f"{body.removeprefix('panda_')}.obj")
        spheres = fit_link_spheres(face_points(*mesh))
        print(f'    "{body}": [' + ", ".join(
            "(" + ", ".join(f"{x:.3g}" for x in s) + ")" for s in spheres) + "],")
    return 0


if __name__ == "__main__":
    sys.exit(main())
