"""ImpulsePolyhedronBuilder: the impulse polyhedron (QP paper eq. 12) and its
projections (eqs. 13-18) at the robot's current state."""

from dataclasses import dataclass
from typing import Optional

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from impact_drake.impact.inverse_inertia import inverse_inertia_crb, inverse_inertia_gm
from impact_drake.impact.linalg import unit_vector
from impact_drake.impact.polyhedron import (
    DEFAULT_IMPACT_DURATION, DEFAULT_PEAK_FACTOR, DEFAULT_RESTITUTION, ImpulsePolyhedron,
    PolyhedronProjections, impulse_to_force, project_polyhedron)
from impact_drake.robot import ImpactPointKinematics

INVERSE_INERTIAS = ("crb", "gm")


def CalcInverseInertia(kinematics, kind="crb"):
    """W at the contact point: W_crb (jump paper eq. 20, QP paper eq. 24) or
    W_gm = J M^-1 J^T (jump paper eq. 22)."""
    if kind == "crb":
        return inverse_inertia_crb(kinematics.mass, kinematics.com_W,
                                   kinematics.inertia_com_W, kinematics.contact_point_W)
    if kind == "gm":
        return inverse_inertia_gm(kinematics.M, kinematics.J)
    raise ValueError(f"inverse_inertia={kind!r} must be one of {INVERSE_INERTIAS}")


@dataclass(frozen=True, eq=False)
class PolyhedronSnapshot:
    """What the `impulse_polyhedron` port holds at one instant.

    Fields:
      polyhedron: the ImpulsePolyhedron (eq. 12) for v^- = the current
        contact-point velocity, or None when there is no impact to bound:
        the tool is separating or static (n . v^- >= 0), or the state admits no
        bounded polyhedron (`reason` says which).
      projections: its PolyhedronProjections (eqs. 13-18), or None with it.
      kinematics: the ImpactPointKinematics it was built from (None only in
        the port's model value, before any evaluation).
      reason: None when `polyhedron` is set, else why it is not.
    """

    polyhedron: Optional[ImpulsePolyhedron]
    projections: Optional[PolyhedronProjections]
    kinematics: Optional[ImpactPointKinematics]
    reason: Optional[str] = None


def CalcPolyhedronSnapshot(kinematics, normal_W, v_minus, friction,
                           restitution=DEFAULT_RESTITUTION, num_generators=8,
                           approximation="outer", inverse_inertia="crb",
                           peak_factor=DEFAULT_PEAK_FACTOR,
                           impact_duration=DEFAULT_IMPACT_DURATION):
    """The polyhedron of eq. 12 for the pre-impact contact velocity `v_minus`
    (world) at `kinematics`, with its projections (eqs. 13-18).

    Raises SeparatingVelocityError (a ValueError) when n . v_minus >= 0, and
    ValueError for bad parameters, an unbounded set or a singular J.
    """
    W = CalcInverseInertia(kinematics, inverse_inertia)
    polyhedron = ImpulsePolyhedron.build(
        W, normal_W, v_minus, friction, restitution=restitution,
        num_generators=num_generators, approximation=approximation)
    projections = project_polyhedron(
        polyhedron, kinematics.J, kinematics.mass, kinematics.com_W,
        kinematics.contact_point_W, peak_factor, impact_duration)
    return PolyhedronSnapshot(polyhedron, projections, kinematics)


class ImpulsePolyhedronBuilder(LeafSystem):
    """Builds the impulse polyhedron X_iota (eq. 12) and its projections
    (eqs. 13-18) at the current state, with v^- the current tool-tip velocity
    (the papers' one-step preview of an impact at the next tick).

    Input port `robot_state` (2 n,): [q; v] of `model_instance`.
    Input port `contact_normal_W` (3,), optional: the contact normal, out of
      the wall; when unconnected, `normal_W` given here.
    Output port `impulse_polyhedron` (abstract PolyhedronSnapshot). It never
      raises during a simulation: when there is no impact to bound (the tool
      separating or static, n . v^- >= 0) or no bounded polyhedron (e.g. a
      singular J), it holds polyhedron = None and the reason.

    Parameters are checked here (ValueError naming the bad one): friction mu,
    restitution (c_lo, c_hi), num_generators N_mu, approximation (outer |
    inner), inverse_inertia (crb | gm), peak_factor a and impact_duration dt.
    """

    def __init__(self, plant, model_instance, impact_model, normal_W, friction,
                 restitution=DEFAULT_RESTITUTION, num_generators=8,
                 approximation="outer", inverse_inertia="crb",
                 peak_factor=DEFAULT_PEAK_FACTOR,
                 impact_duration=DEFAULT_IMPACT_DURATION):
        super().__init__()
        self._plant = plant
        self._instance = model_instance
        self._impact_model = impact_model
        self._normal_W = unit_vector(normal_W, "normal_W")
        self._parameters = dict(
            friction=friction, restitution=tuple(restitution),
            num_generators=num_generators, approximation=approximation,
            inverse_inertia=inverse_inertia, peak_factor=peak_factor,
            impact_duration=impact_duration)
        self._check_parameters()
        self._plant_context = plant.CreateDefaultContext()
        n = plant.num_positions(model_instance) + plant.num_velocities(model_instance)
        self._state_port = self.DeclareVectorInputPort("robot_state", n)
        self._normal_port = self.DeclareVectorInputPort("contact_normal_W", 3)
        self.DeclareAbstractOutputPort(
            "impulse_polyhedron",
            lambda: AbstractValue.Make(PolyhedronSnapshot(None, None, None, "not evaluated")),
            self._calc_snapshot)

    def _check_parameters(self):
        """Raises ValueError for bad parameters, by building them once on a
        unit W and n (the build validates mu, c_r, N_mu and the approximation)."""
        p = self._parameters
        if p["inverse_inertia"] not in INVERSE_INERTIAS:
            raise ValueError(f"inverse_inertia={p['inverse_inertia']!r} must be one "
                             f"of {INVERSE_INERTIAS}")
        ImpulsePolyhedron.build(np.eye(3), self._normal_W, -self._normal_W,
                                p["friction"], restitution=p["restitution"],
                                num_generators=p["num_generators"],
                                approximation=p["approximation"])
        impulse_to_force(p["peak_factor"], p["impact_duration"])

    @property
    def parameters(self):
        """The polyhedron parameters, as keyword arguments of CalcPolyhedronSnapshot."""
        return dict(self._parameters)

    @property
    def normal_W(self):
        """The normal used when `contact_normal_W` is unconnected."""
        return self._normal_W.copy()

    def _calc_snapshot(self, context, output):
        self._plant.SetPositionsAndVelocities(self._plant_context, self._instance,
                                              self._state_port.Eval(context))
        kinematics = self._impact_model.CalcFromContext(self._plant_context)
        normal = (self._normal_port.Eval(context) if self._normal_port.HasValue(context)
                  else self._normal_W)
        try:
            snapshot = CalcPolyhedronSnapshot(
                kinematics, normal, kinematics.contact_velocity_W, **self._parameters)
        except ValueError as error:  # no impact ahead, or no bounded set here
            snapshot = PolyhedronSnapshot(None, None, kinematics, str(error))
        output.set_value(snapshot)
