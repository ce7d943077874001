"""Elastic joints for the simulated plant (`plant_drive_model: elastic`):
each rotor its own coordinate, behind a torsional spring-damper to its link
(Spong's reduced model), the PD on the rotor, for the scenario's
ElasticDrive (scenario/variants.py). Only MakeScene uses it; the controller's
model is never elastic."""

import dataclasses
import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import LoadModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame, JointActuatorIndex, LinearBushingRollPitchYaw, ModelInstanceIndex,
    RevoluteJoint, SpatialInertia)

from impact_drake.paths import PACKAGE_XML
from impact_drake.robot import reflected_inertia
from impact_drake.scenario import (
    ELASTIC, MIN_TIME_STEP, ElasticDrive, ScenarioError, describe_value, resolve_model_path)

#: Joint stiffness has no published Panda value, nor are the Panda's gear sizes
#: published. The scenario gives the stiffness; nothing here defaults it.
#: docs/elastic_joints.md takes its range from the strain-wave gears sized to
#: the Panda's torques (87 N m joints 1-4, 12 N m joints 5-7) by the SHF-2UH
#: torque table (https://en.zd-motor.com/products_detail/435.html): size 17
#: (ratio 100: 54 N m repeated, 108 N m momentary peak; size 20 ratio 120 is
#: rated 87 N m repeated peak) on joints 1-4, size 14 (ratio 80: 23 N m
#: repeated peak, 11 N m average) on joints 5-7. Their torque-torsion curve:
#: T1, T2 from Harmonic Drive LLC's CSF/CSG catalogue, tables 41-42
#: (https://www.yumpu.com/en/document/view/46053898/csf-csg-pdf-harmonic-drive-llc/50);
#: K1-K3 at ratio >= 80 (table 43, not readable there) as a public design note
#: quotes Harmonic Drive's CSF-2UH-LW figures; T_R the SHF-2UH rated torque.
#:   size (T1, T2 N m; K1, K2, K3 N m/rad; T_R N m at the ratio)
_GEAR_TORSION = {
    14: (2.0, 6.9, 4.7e3, 6.1e3, 7.1e3, 7.8),    # ratio 80
    17: (3.9, 12.0, 1.0e4, 1.4e4, 1.6e4, 24.0),  # ratio 100
}
_PANDA_GEAR_SIZES = (17, 17, 17, 17, 14, 14, 14)
#: h, the torque-torsion loop's width at zero torque (Harmonic Drive's
#: "hysteresis loss", the loop cycled to +-T_R, catalogue fig. 10 above), taken
#: as 1.0 arcmin: the SHF-2UH page's figure for ratio >= 80, which it lists as
#: "lost motion". Harmonic Drive's own hysteresis-loss table could not be read,
#: and Harmonic Drive uses "lost motion" for the low-torque (+-4 % T_R) angle
#: (HFUS-2A manual 1019658, p. 52), so this h is an order of magnitude, not an
#: identification (docs/elastic_joints.md: the results move little with it).
_HYSTERESIS_LOSS = np.radians(1.0 / 60.0)


def torsion_angle(size: int, torque: float) -> float:
    """phi(T), rad, of the catalogue's three-segment torque-torsion curve
    (Harmonic Drive CHA manual 1018854, eqs. 68.2-68.4): T/K1 below T1, then
    slope 1/K2 up to T2, then 1/K3."""
    t1, t2, k1, k2, k3, _ = _GEAR_TORSION[size]
    return (min(torque, t1) / k1 + max(min(torque, t2) - t1, 0.0) / k2
            + max(torque - t2, 0.0) / k3)


def hysteresis_damping_ratio(size: int) -> float:
    """zeta = eta / 2, the equivalent viscous damping ratio at resonance of the
    gear's hysteresis loop. Loss factor eta = dW / (2 pi U): the loop, taken as
    a parallelogram of width h and height 2 T_R, dissipates dW = 2 T_R h a
    cycle; the secant spring stores U = T_R phi(T_R) / 2; so
    eta = 2 h / (pi phi(T_R))."""
    rated = _GEAR_TORSION[size][5]
    return _HYSTERESIS_LOSS / (np.pi * torsion_angle(size, rated))


def default_joint_damping(stiffness: np.ndarray, reflected: np.ndarray,
                          link_inertia: np.ndarray) -> np.ndarray:
    """D_i = 2 zeta_i sqrt(K_i B_eff_i), N m s/rad: the gear's hysteresis as an
    equivalent viscous damper, its ratio zeta_i (hysteresis_damping_ratio of the
    joint's gear size) on joint i's two-inertia mode, rotor B_i against the
    link-side J_i, B_eff_i = B_i J_i / (B_i + J_i)."""
    if len(stiffness) != len(_PANDA_GEAR_SIZES):
        raise ScenarioError(f"'plant_joint_damping' is needed: the default is the Panda's "
                            f"{len(_PANDA_GEAR_SIZES)} gears, the arm has {len(stiffness)} "
                            "joints")
    zeta = np.array([hysteresis_damping_ratio(size) for size in _PANDA_GEAR_SIZES])
    return 2.0 * zeta * np.sqrt(stiffness * reflected * link_inertia
                                / (reflected + link_inertia))


def _drive_inertias(scenario):
    """(B, J) per joint at initial_q: each actuator's reflected inertia and the
    diagonal of the links' M (without B) of the scenario's directives on a
    scratch rigid plant, nominal inertials."""
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    ProcessModelDirectives(LoadModelDirectives(str(resolve_model_path(scenario.directives))),
                           plant, parser)
    plant.Finalize()
    robot = plant.GetModelInstanceByName(scenario.robot_model)
    reflected = reflected_inertia(plant, robot)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, robot, scenario.initial_q)
    rows = [plant.get_joint_actuator(i).joint().velocity_start()
            for i in plant.GetJointActuatorIndices(robot)]
    return reflected, np.diag(plant.CalcMassMatrix(context))[rows] - reflected


@dataclasses.dataclass(frozen=True)
class ElasticDrives:
    """The rotors of an elastic-joint plant and the springs to their links."""
    instance: ModelInstanceIndex   # rotor bodies, rotor joints, the actuators
    stiffness: np.ndarray          # K_i, N m/rad, in joint order
    damping: np.ndarray            # D_i, N m s/rad
    deflection_map: np.ndarray     # (2n, nx): plant state x -> [theta - q; theta_dot - q_dot]


def _add_rotors(plant, robot):
    """Splits each actuated joint of `robot` for Spong's elastic-joint model,

        B theta_dd + tau_J = u,   M(q) q_dd + h(q, q_d) = tau_J + J^T f,
        tau_J = K (theta - q) + D (theta_d - q_d),

    before Finalize. The actuator moves to a new revolute joint on the link
    joint's parent frame and axis, carrying a massless rotor body; it keeps
    its gear ratio and rotor inertia (so Drake adds B = gear_ratio^2 *
    rotor_inertia on the rotor coordinate, as it does on the joint of a rigid
    drive), its PD gains and its effort limit. The link joints keep their
    coordinates, limits and model instance: the robot's state stays the
    link-side q, v. Returns the rotors' instance and the (link joint, rotor
    joint) pairs; _connect_springs adds the springs."""
    rotors = plant.AddModelInstance(f"{plant.GetModelInstanceName(robot)}_rotors")
    actuators = [plant.get_joint_actuator(JointActuatorIndex(i))
                 for i in range(plant.num_actuators())]
    pairs = []
    for actuator in [a for a in actuators if a.model_instance() == robot]:
        link = actuator.joint()
        name, effort = actuator.name(), actuator.effort_limit()
        ratio, inertia = actuator.default_gear_ratio(), actuator.default_rotor_inertia()
        gains = actuator.get_controller_gains()
        plant.RemoveJointActuator(actuator)
        body = plant.AddRigidBody(f"{link.name()}_rotor", rotors, SpatialInertia.Zero())
        rotor = plant.AddJoint(RevoluteJoint(f"{link.name()}_rotor", link.frame_on_parent(),
                                             body.body_frame(), link.revolute_axis()))
        moved = plant.AddJointActuator(name, rotor, effort)
        moved.set_default_gear_ratio(ratio)
        moved.set_default_rotor_inertia(inertia)
        moved.set_controller_gains(gains)
        pairs.append((link, rotor))
    return rotors, pairs


def _connect_springs(plant, pairs, stiffness, damping):
    """Joins each rotor to its link by a LinearBushingRollPitchYaw that has
    only a torque stiffness K_i and damping D_i about the joint axis (frames A
    on the rotor, C on the link, z along the axis, coincident at theta = q):
    its yaw is q - theta, its torque on the link K_i (theta - q) + D_i
    (theta_d - q_d). Drake applies force elements explicitly in a discrete
    step (checked by _check_explicit_spring_step). Before Finalize. Returns
    the bushings, in `pairs` order."""
    bushings = []
    for (link, rotor), k, d in zip(pairs, stiffness, damping):
        X = RigidTransform(RotationMatrix.MakeFromOneVector(link.revolute_axis(), 2))
        frame_a = plant.AddFrame(FixedOffsetFrame(f"{link.name()}_spring_a",
                                                  rotor.frame_on_child(), X))
        frame_c = plant.AddFrame(FixedOffsetFrame(f"{link.name()}_spring_c",
                                                  link.frame_on_child(), X))
        bushings.append(plant.AddForceElement(LinearBushingRollPitchYaw(
            frame_a, frame_c, [0.0, 0.0, k], [0.0, 0.0, d], np.zeros(3), np.zeros(3))))
    return bushings


def _deflection_map(plant, pairs) -> np.ndarray:
    """The (2n, nx) matrix taking the plant's state to the spring deflections
    [theta - q; theta_d - q_d], joint by joint in `pairs` order."""
    n, nq = len(pairs), plant.num_positions()
    deflection = np.zeros((2 * n, plant.num_multibody_states()))
    for i, (link, rotor) in enumerate(pairs):
        deflection[i, [rotor.position_start(), link.position_start()]] = [1.0, -1.0]
        deflection[n + i, [nq + rotor.velocity_start(), nq + link.velocity_start()]] = [1.0, -1.0]
    return deflection


def _check_explicit_spring_step(plant, context, deflection, stiffness, damping, time_step):
    """ScenarioError naming the stiffness or the damping when the explicit
    spring step would diverge at `context`'s posture. Each mode i of
    M v_d = -S^T (K S q + D S v) (S: the velocity rows of the deflection map;
    modal damping c_i from the mass-normalized modes) is stepped as
    symplectic Euler, stable iff (omega_i h)^2 < 4 - 2 c_i h (Jury's
    criterion, h the time step). The stiffness is to blame when a mode fails
    undamped (omega_i h >= 2); else the damping, whose largest stable scale is
    min_i (4 - (omega_i h)^2) / (2 c_i h). Either way the time step that
    holds both is min_i h_i, the positive root of omega_i^2 h^2 + 2 c_i h = 4,
    h_i = 4 / (c_i + sqrt(c_i^2 + 4 omega_i^2)) (no cancellation; the
    spring-free modes, omega_i = c_i = 0 to rounding, bound nothing)."""
    n = len(stiffness)
    S = deflection[n:, plant.num_positions():]
    L = np.linalg.cholesky(plant.CalcMassMatrix(context))
    stiff, damp = S.T @ np.diag(stiffness) @ S, S.T @ np.diag(damping) @ S
    omega2, modes = np.linalg.eigh(np.linalg.solve(L, np.linalg.solve(L, stiff).T))
    omega2 = np.maximum(omega2, 0.0)  # rounding below 0 in a spring-free mode
    modes = np.linalg.solve(L.T, modes)  # mass-normalized: modes^T M modes = I
    c = np.maximum(np.einsum("ji,jk,ki->i", modes, damp, modes), 0.0)
    h = time_step
    if not np.any(omega2 * h**2 >= 4.0 - 2.0 * c * h):
        return
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        h_max = float(np.min(4.0 / (c + np.sqrt(c**2 + 4.0 * omega2))))
        scale = float(np.min(np.where(c > 0.0, (4.0 - omega2 * h**2) / (2.0 * c * h), np.inf)))
    omega = float(np.sqrt(omega2.max()))
    springs = (f"'plant_joint_stiffness' {describe_value(stiffness)} N m/rad with "
               f"'plant_joint_damping' {describe_value(damping)} N m s/rad")
    step = (f"Drake's explicit spring step at 'plant_config.time_step' {h:g} s; "
            + (f"the time step these take is below {h_max:.3g} s" if h_max >= MIN_TIME_STEP
               else f"no time step from the smallest, {MIN_TIME_STEP:g} s, holds these"))
    if omega * h >= 2.0:
        raise ScenarioError(
            f"{springs}: the fastest rotor-link mode ({omega / (2 * np.pi):.3g} Hz at "
            f"initial_q, omega h = {omega * h:.3g}, stable below 2) diverges with {step}; "
            "lower the stiffness" + (" or the time step" if h_max >= MIN_TIME_STEP else ""))
    raise ScenarioError(
        f"{springs}: the damping is too large, not the stiffness: the rotor-link modes at "
        f"initial_q are stable undamped (omega h up to {omega * h:.3g} < 2), yet one diverges "
        f"with its damping under {step}; "
        f"lower the damping below {describe_value(np.asarray(damping) * scale)} N m s/rad "
        f"(the given x {scale:.3g})" + (" or the time step" if h_max >= MIN_TIME_STEP else ""))


def AddElasticDrives(plant, robot, stiffness, damping):
    """The rotors and springs of `robot` (before Finalize): returns the rotors'
    instance and the (link joint, rotor joint, bushing) triples."""
    rotors, pairs = _add_rotors(plant, robot)
    bushings = _connect_springs(plant, pairs, stiffness, damping)
    return rotors, [(link, rotor, bushing) for (link, rotor), bushing in zip(pairs, bushings)]


#: The largest static deflection tau_g / K (rad) an elastic joint may take at
#: initial_q: beyond it the spring is no drive's (the catalogue's softest set,
#: 1e4 N m/rad on joints 1-4, sags joint 2 at Experiment 1's initial_q by 1.2
#: mrad under its 11.5 N m) and the arm would fold under its own weight.
MAX_STATIC_DEFLECTION = 0.1


def RestElasticDrives(plant, robot, rotors, springs, stiffness, damping, scenario) -> ElasticDrives:
    """After Finalize: the ElasticDrives of AddElasticDrives' `springs` (their
    damping read back from the bushings), its rotors resting on their springs
    at initial_q (_rest_rotors_on_springs)."""
    pairs = [(link, rotor) for link, rotor, _ in springs]
    damping = np.array([bushing.torque_damping_constants()[2] for _, _, bushing in springs])
    elastic = ElasticDrives(instance=rotors, stiffness=stiffness, damping=damping,
                            deflection_map=_deflection_map(plant, pairs))
    _rest_rotors_on_springs(plant, robot, pairs, elastic, scenario)
    return elastic


def joint_springs(drive: ElasticDrive, scenario):
    """(K, D) per joint (N m/rad, N m s/rad) of `drive`, a single entry
    applying to every joint, D default_joint_damping (at the scenario's
    directives and initial_q) when the drive gives none."""
    n = len(scenario.initial_q)
    stiffness = np.broadcast_to(np.asarray(drive.stiffness, float), n).copy()
    if drive.damping:
        return stiffness, np.broadcast_to(np.asarray(drive.damping, float), n).copy()
    return stiffness, default_joint_damping(stiffness, *_drive_inertias(scenario))


def _rest_rotors_on_springs(plant, robot, pairs, elastic, scenario):
    """Sets each rotor's default angle to theta = q - tau_g(q) / K at q =
    initial_q, so that every spring holds its link against gravity (tau_g the
    gravity generalized force) when a run starts with the links at initial_q;
    checks the rotor inertias and the explicit spring step there (M does not
    depend on the massless rotors' angles)."""
    reflected = reflected_inertia(plant, elastic.instance)
    if np.any(reflected <= 0.0):
        raise ScenarioError(f"'plant_drive_model' '{ELASTIC}' needs a rotor inertia on every "
                            f"actuator of '{scenario.robot_model}', got B = "
                            f"{describe_value(reflected)} kg m^2")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, robot, scenario.initial_q)
    tau_g = plant.CalcGravityGeneralizedForces(context)
    for i, ((link, rotor), k) in enumerate(zip(pairs, elastic.stiffness)):
        torque = tau_g[link.velocity_start()]
        # |tau_g| <= MAX k, written so that a denormal k cannot overflow.
        if not abs(torque) <= MAX_STATIC_DEFLECTION * k:
            sag = abs(torque) / k if k > abs(torque) / 1e300 else math.inf
            raise ScenarioError(
                f"'plant_joint_stiffness' {describe_value(k)} N m/rad on joint {i + 1} "
                f"deflects it by {describe_value(sag)} rad under its "
                f"{abs(torque):.3g} N m of gravity at initial_q, more "
                f"than {MAX_STATIC_DEFLECTION:g} rad; the catalogue range is 4.7e3 to "
                f"1.6e4 N m/rad (docs/elastic_joints.md)")
        rotor.set_default_angle(link.get_angle(context) - torque / k)
    _check_explicit_spring_step(plant, context, elastic.deflection_map, elastic.stiffness,
                                elastic.damping, scenario.plant_config.time_step)
