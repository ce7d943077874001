"""The measured figures of one two-palm grab (Experiment 2's H-2.1, H-2.2,
Fig. 12's impulses against their polyhedra, and the balance), from a
GrabDiagram's logs, with the controller's nominal model for the impact
model (eqs. 12, 22, 24) at the last state before contact.

Per palm: the impulse over the contact's force transient
(analysis.impact_transient, the other kinds' rule) and over IMPULSE_WINDOW
from first contact (each also per unit approach speed, `measured_mass`),
and the normal impulse up to the end of compression per unit speed
(`compression_mass`), against the effective
masses 1 / (n^T W n) of the chain CRB (eq. 24), the whole robot's CRB and
the generalized-momentum W_gm (jump paper eq. 22)."""

import dataclasses

import numpy as np

from impact_drake.analysis import (
    first_impact_interval, impact_transient, impact_window_impulse)
from impact_drake.humanoid.floating_base import GRAVITY, support_polygon
from impact_drake.humanoid.grab import DETECTION_FORCE
from impact_drake.humanoid.kinematics import ArmChain
from impact_drake.humanoid.model import MODEL_NAME, MakeG1NominalPlant, SoleSpheres
from impact_drake.humanoid.scene import ActuatedIndices
from impact_drake.humanoid.whole_body_qp import SIDES
from impact_drake.humanoid.whole_body_qp_controller import LOG_FIELDS
from impact_drake.impact.inverse_inertia import inverse_inertia_crb, inverse_inertia_gm
from impact_drake.impact.polyhedron import ImpulsePolyhedron
from impact_drake.impact.projections import DEFAULT_IMPACT_DURATION, impulse_to_torque
from impact_drake.verdict import JudgeBounds, JudgePolyhedron

#: Beside the impulse over the force transient (analysis.impact_transient, as
#: the other kinds measure it), the force integrated over this window from
#: first contact: the impact duration eq. 30 assumes (QP paper Sec. 6.1.2).
IMPULSE_WINDOW = DEFAULT_IMPACT_DURATION
#: The approach speed is also averaged over this time before first contact:
#: the palm's speed ripples at the 200 Hz command rate.
APPROACH_MEAN_TIME = 0.05
#: After the impact window, the post-impact joint velocities are checked
#: over this much longer (the jump paper's 20 ms jump window, as the dual arm).
POST_IMPACT_WINDOW = 0.02
#: Fig. 11's sampling rates that a 1 ms plant step can give (the paper's
#: 25 kHz needs a 40 us step).
SAMPLING_RATES = (1000, 500, 200)


def SummarizeGrab(built, root_context, bounds, tracks: "GrabTracks" = None,
                  detection_force: float = DETECTION_FORCE) -> dict:
    """The grab's figures as plain numbers (see the module docstring): one
    `contacts` entry per palm and box (its impact against verdict.JudgeBounds
    and JudgePolyhedron, over the force transient and over IMPULSE_WINDOW,
    in the box's BoxWindows window), and per box (`boxes`) the palms' impact
    time difference and the box's height change over its window;
    `tracks`: the run's CalcGrabTracks, computed here if not given."""
    logs = {name: logger.FindLog(root_context) for name, logger in built.loggers.items()}
    times = logs["state"].sample_times()
    plant = built.plant
    g1_state = _g1_state(built, logs["state"])
    tracks = CalcGrabTracks(built, root_context) if tracks is None else tracks
    nominal = MakeG1NominalPlant()
    context = nominal.CreateDefaultContext()
    summary = {"contacts": [], "boxes": []}
    windows = BoxWindows(built, root_context)
    for box, (start, end) in enumerate(windows):
        contacts = []
        for side in SIDES:
            t_force, force = logs[f"{side}_force"].sample_times(), logs[f"{side}_force"].data()
            inside = (t_force >= start) & (t_force < end)
            name = f"{side} palm" if len(windows) == 1 else f"{side} palm, box {box + 1}"
            contacts.append({"name": name, "side": side, "box": box + 1, "contact": False,
                             **_PalmImpact(nominal, context, side, t_force[inside],
                                           force[:, inside], g1_state, times, tracks, bounds,
                                           detection_force)})
        touched = [c for c in contacts if c["contact"]]
        states = logs["state"].data()[:, [int(np.searchsorted(times, start)),
                                          min(int(np.searchsorted(times, end)), len(times) - 1)]]
        heights = [plant.EvalBodyPoseInWorld(_context(plant, x), built.box_body(box))
                   .translation()[2] for x in states.T]
        summary["boxes"].append({
            "mass": built.box_masses[box], "window": [float(start), float(min(end, times[-1]))],
            "impact_time_difference": abs(touched[0]["impact_time"] - touched[1][
                "impact_time"]) if len(touched) == 2 else None,
            "box_height_change": float(heights[1] - heights[0])})
        summary["contacts"] += contacts
    summary["impact_time_difference"] = summary["boxes"][0]["impact_time_difference"]
    summary["pelvis_tilt_max_deg"] = float(tracks.pelvis_tilt_deg.max())
    summary["pelvis_height_range"] = [float(tracks.pelvis_height.min()),
                                      float(tracks.pelvis_height.max())]
    summary["capture_margin_min"] = float(tracks.capture_margin.min())
    qp = logs["qp"].data()
    summary["qp_failures"] = int(np.sum(qp[LOG_FIELDS.index("success")][1:] == 0.0))
    summary["qp_torque_ratio"] = float(qp[LOG_FIELDS.index("torque_ratio")].max())
    velocity_limits = bounds.joint_velocity
    _, v_index = ActuatedIndices(nominal)
    summary["joint_velocity_ratio"] = float(np.max(np.abs(
        g1_state[nominal.num_positions() + v_index]) / velocity_limits[:, None]))
    summary["joint_position_margin_min"] = _position_margin(nominal, g1_state)
    summary["box_height_change"] = summary["boxes"][0]["box_height_change"]
    return summary


def BoxWindows(built, root_context) -> list:
    """Per box, [start, end) of its approach and grasp (s): from the start of
    the run or of the box's approach (the controller's `box` log) to the next
    box's (inf for the last)."""
    qp = built.loggers["qp"].FindLog(root_context)
    box = qp.data()[LOG_FIELDS.index("box")]
    starts = [0.0] + [float(qp.sample_times()[np.argmax(box >= k)])
                      for k in range(1, len(built.box_masses)) if np.any(box >= k)]
    return list(zip(starts, starts[1:] + [np.inf]))


@dataclasses.dataclass(frozen=True)
class _ImpactModel:
    """The controller model's impact figures of one palm at the last state
    before contact: its normal n, pre-impact velocity, the inverse inertias
    W (chain CRB, eq. 24; whole robot CRB; generalized momentum, jump paper
    eq. 22), eq. 30's map from impulse to the arm's impulsive torques and
    the arm's actuator indices."""
    normal: np.ndarray
    v_minus: np.ndarray
    W: dict
    torque_map: np.ndarray
    arm_actuators: list


def _CalcImpactModel(nominal, context, chain, bounds) -> _ImpactModel:
    n = chain.PalmNormalWorld(context)
    J = chain.PalmJacobianWorld(context)
    p = chain.palm_frame.CalcPoseInWorld(context).translation()
    crb = chain.CompositeRigidBody(context)
    whole = nominal.CalcSpatialInertia(
        context, nominal.world_frame(),
        nominal.GetBodyIndices(nominal.GetModelInstanceByName(MODEL_NAME)))
    W = {"chain_crb": inverse_inertia_crb(crb.mass, crb.com_W, crb.inertia_com_W, p),
         "whole_crb": inverse_inertia_crb(whole.get_mass(), whole.get_com(), whole.Shift(
             whole.get_com()).CalcRotationalInertia().CopyToFullMatrix3(), p),
         "gm": inverse_inertia_gm(nominal.CalcMassMatrix(context), J)}
    J_chain = (chain.palm_frame.CalcPoseInWorld(context).rotation().matrix()
               @ chain.BodyJacobian(context)[:3])
    _, v_index = ActuatedIndices(nominal)
    return _ImpactModel(
        normal=n, v_minus=J @ nominal.GetVelocities(context), W=W,
        torque_map=impulse_to_torque(J_chain, bounds.peak_factor, bounds.impact_duration)[9:],
        arm_actuators=[int(np.flatnonzero(v_index == v)[0])
                       for v in chain.velocity_indices[3:]])


def _PalmImpact(nominal, context, side, t_force, force, g1_state, times, tracks, bounds,
                detection_force) -> dict:
    """`side`'s contact entry after its name (see SummarizeGrab), {} without
    a contact; the impact only when the palm was approaching."""
    interval = first_impact_interval(t_force, force, threshold=0.0)
    if interval is None:
        return {}
    first = int(np.searchsorted(t_force, interval.start))
    before = int(np.searchsorted(times, t_force[first])) - 1
    nominal.SetPositionsAndVelocities(context, g1_state[:, before])
    chain = ArmChain(nominal, side)
    model = _CalcImpactModel(nominal, context, chain, bounds)
    n, speed = model.normal, -float(model.normal @ model.v_minus)
    if speed <= 0.0:  # touched while not approaching: no impact to judge
        return {"contact": True, "impact_time": float(t_force[first]),
                "approach_speed_at_impact": speed, "verdict": None}
    transient = impact_transient(t_force, force, interval)
    iota = transient.impulse_W
    window_iota = impact_window_impulse(t_force, force, interval, IMPULSE_WINDOW)
    magnitude = np.linalg.norm(force, axis=0)
    poly = ImpulsePolyhedron.build(model.W["chain_crb"], n, model.v_minus,
                                   bounds.palm_friction, bounds.restitution)
    compression = _compression_end(nominal, context, chain, n, g1_state, times, before)
    in_compression = (t_force >= t_force[max(first - 1, 0)]) & (t_force <= compression)
    iota_compression = float(n @ np.trapezoid(force[:, in_compression],
                                              t_force[in_compression], axis=1))
    arm_bounds = bounds.impulsive_torque[model.arm_actuators]
    arm_limits = bounds.joint_velocity[model.arm_actuators]
    _, v_index = ActuatedIndices(nominal)
    post = (times >= t_force[first]) & (times <= t_force[first] + IMPULSE_WINDOW
                                         + POST_IMPACT_WINDOW)
    post_velocity = np.abs(g1_state[nominal.num_positions() + v_index[model.arm_actuators]][
        :, post]).max(axis=1)
    torque, window_torque = model.torque_map @ iota, model.torque_map @ window_iota
    return {
        "contact": True, "impact_time": float(t_force[first]),
        "detection_time": float(t_force[np.argmax(magnitude >= detection_force)])
        if magnitude.max() >= detection_force else None,
        "approach_speed_at_impact": speed,
        "approach_speed_mean": float(tracks.approach_speed[side][
            (times >= t_force[first] - APPROACH_MEAN_TIME) & (times < t_force[first])].mean()),
        "peak_contact_force": float(magnitude.max()),
        "impulse_W": iota.tolist(), "normal_impulse": float(n @ iota),
        "impact_duration": transient.duration,
        "polyhedron": {"normal": n.tolist(), "tangents": poly.tangents.tolist(),
                       "vertices": poly.vertices.tolist()},
        "measured_mass": float(n @ iota) / speed,
        "impact_window_impulse_W": window_iota.tolist(),
        "impact_window_duration": IMPULSE_WINDOW,
        "window_measured_mass": float(n @ window_iota) / speed,
        "window_normal_impulse_by_rate": _impulse_by_rate(t_force, n @ force, interval.start),
        "compression_time": float(compression - t_force[first]),
        "compression_mass": iota_compression / speed,
        "effective_mass": {key: 1.0 / float(n @ W @ n) for key, W in model.W.items()},
        "measured_impulsive_torque": torque.tolist(),
        "impulsive_torque_bounds": arm_bounds.tolist(),
        "max_abs_post_impact_joint_velocity": post_velocity.tolist(),
        "joint_velocity_limits": arm_limits.tolist(),
        "verdict": JudgeBounds(torque, arm_bounds, post_velocity, arm_limits).to_json(),
        "polyhedron_verdict": JudgePolyhedron(poly, iota, tol=1e-6).to_json(),
        "window_verdict": JudgeBounds(window_torque, arm_bounds, post_velocity,
                                      arm_limits).to_json(),
        "window_polyhedron_verdict": JudgePolyhedron(poly, window_iota, tol=1e-6).to_json(),
    }


def contact_of(summary: dict, side: str, box: int = 1) -> dict:
    """`side`'s palm entry for box `box` (1: the first) of a SummarizeGrab
    summary's `contacts`."""
    (contact,) = [c for c in summary["contacts"] if c["side"] == side and c["box"] == box]
    return contact


def _position_margin(nominal, g1_state) -> dict:
    """The smallest distance of any joint from its URDF position limits over
    the run (rad; negative beyond): {joint, margin}."""
    joints = [nominal.get_joint_actuator(i).joint() for i in nominal.GetJointActuatorIndices()]
    q = g1_state[[j.position_start() for j in joints]]
    lower = np.array([j.position_lower_limits()[0] for j in joints])[:, None]
    upper = np.array([j.position_upper_limits()[0] for j in joints])[:, None]
    margin = np.minimum(q - lower, upper - q).min(axis=1)
    worst = int(np.argmin(margin))
    return {"joint": joints[worst].name(), "margin": float(margin[worst])}


def _impulse_by_rate(times, normal_force, start) -> dict:
    """Fig. 11's question: the normal impulse over IMPULSE_WINDOW from `start`
    as a controller sampling the force at 1000, 500 or 200 Hz would sum it
    (rectangle rule, the samples at or after `start`), as [min, max] over the
    sampling phases. `times` is the 1 kHz log of `normal_force`."""
    period = times[1] - times[0]
    found = {}
    for rate in SAMPLING_RATES:
        stride = int(round(1.0 / (rate * period)))
        sums = []
        for phase in range(stride):
            picked = np.arange(phase, len(times), stride)
            inside = picked[(times[picked] >= start - 1e-9)
                            & (times[picked] < start + IMPULSE_WINDOW - 1e-9)]
            sums.append(float(normal_force[inside].sum() * stride * period))
        found[str(rate)] = [min(sums), max(sums)]
    return found


def _compression_end(nominal, context, chain, n, g1_state, times, before) -> float:
    """The first logged time after contact at which the palm no longer
    approaches (n . v_palm >= 0): the end of compression."""
    for k in range(before + 1, len(times)):
        nominal.SetPositionsAndVelocities(context, g1_state[:, k])
        if n @ chain.PalmJacobianWorld(context) @ nominal.GetVelocities(context) >= 0.0:
            return float(times[k])
    return float(times[-1])


_CONTEXTS = {}


def _context(plant, x):
    context = _CONTEXTS.setdefault(id(plant), plant.CreateDefaultContext())
    plant.SetPositionsAndVelocities(context, x)
    return context


@dataclasses.dataclass(frozen=True)
class GrabTracks:
    """Time series of a grab, one row per logged state sample: per side the
    palm's approach speed -n . v (m/s); the pelvis tilt (deg) and height;
    the horizontal COM position and velocity, the LIP's omega = sqrt(g / z_c)
    and capture point xi = c + c_dot / omega (floating_base.capture_region's
    model) and its margin inside the support polygon (m, negative outside);
    the support polygon's corner points (8 x 2, world xy, at the first
    sample)."""
    times: np.ndarray
    approach_speed: dict
    pelvis_tilt_deg: np.ndarray
    pelvis_height: np.ndarray
    com_xy: np.ndarray
    com_velocity_xy: np.ndarray
    omega: np.ndarray
    capture_point_xy: np.ndarray
    capture_margin: np.ndarray
    support_xy: np.ndarray


def CalcGrabTracks(built, root_context) -> GrabTracks:
    """The GrabTracks of a run, from its state log and the nominal model."""
    log = built.loggers["state"].FindLog(root_context)
    g1_state = _g1_state(built, log)
    nominal = MakeG1NominalPlant()
    context = nominal.CreateDefaultContext()
    pelvis = nominal.GetBodyByName("pelvis")
    chains = {side: ArmChain(nominal, side) for side in SIDES}
    soles = [(nominal.GetBodyByName(b).body_frame(), (c - [0, 0, r]).T)
             for b, (c, r) in SoleSpheres().items()]
    rows = []
    for x in g1_state.T:
        nominal.SetPositionsAndVelocities(context, x)
        v = nominal.GetVelocities(context)
        X = nominal.EvalBodyPoseInWorld(context, pelvis)
        points = np.hstack([nominal.CalcPointsPositions(context, f, p, nominal.world_frame())
                            for f, p in soles])
        com = nominal.CalcCenterOfMassPositionInWorld(context)
        com_dot = nominal.CalcCenterOfMassTranslationalVelocityInWorld(context)
        A, b = support_polygon(points[:2].T)
        omega = np.sqrt(GRAVITY / (com[2] - points[2].mean()))
        xi = com[:2] + com_dot[:2] / omega
        rows.append((*[-(c.PalmNormalWorld(context) @ c.PalmJacobianWorld(context) @ v)
                       for c in chains.values()],
                     np.degrees(np.arccos(np.clip(X.rotation().matrix()[2, 2], -1, 1))),
                     X.translation()[2], *com[:2], *com_dot[:2], omega, *xi,
                     float(np.min(b - A @ xi)), points[:2].T))
    columns = list(zip(*rows))
    return GrabTracks(
        times=log.sample_times(),
        approach_speed={side: np.array(columns[i]) for i, side in enumerate(SIDES)},
        pelvis_tilt_deg=np.array(columns[2]), pelvis_height=np.array(columns[3]),
        com_xy=np.array(columns[4:6]).T, com_velocity_xy=np.array(columns[6:8]).T,
        omega=np.array(columns[8]), capture_point_xy=np.array(columns[9:11]).T,
        capture_margin=np.array(columns[11]), support_xy=columns[12][0])


def _g1_state(built, log) -> np.ndarray:
    """The G1's own [q; v] (columns) out of the whole plant's logged state."""
    plant = built.plant
    return np.vstack([plant.GetPositionsAndVelocities(_context(plant, x), built.g1)
                      for x in log.data().T]).T
