"""The impulse polyhedron at one impact point: from the controller model's
ImpactPointKinematics to W (the jump paper eqs. 20, 22) and X_iota with its
projections (the QP paper eqs. 12-18). Shared by the polyhedron builder
system, the impact report, `bench` and the `polyhedron` command."""

import functools
from dataclasses import dataclass
from typing import Optional

import numpy as np

from impact_drake.impact.inverse_inertia import (
    as_vector, inverse_inertia_gm, rigid_body_inverse_inertia_unchecked)
from impact_drake.impact.polyhedron import ImpulsePolyhedron, PolyhedronTemplate
from impact_drake.impact.predicted_impulses import predicted_impulse_coefficients
from impact_drake.impact.projections import PolyhedronProjections, project_polyhedron_unchecked
from impact_drake.impact.polyhedron_parameters import PolyhedronParameters
from impact_drake.robot import ImpactPointKinematics


def CalcInverseInertia(kinematics: ImpactPointKinematics, kind: str = "crb") -> np.ndarray:
    """W at the contact point: W_crb (jump paper eq. 20, QP paper eq. 24) or
    W_gm = J M^-1 J^T (jump paper eq. 22). The CRB's mass and inertia come
    from the plant (RobotImpactModel), so W_crb is computed unchecked."""
    if kind == "crb":
        return rigid_body_inverse_inertia_unchecked(kinematics.mass, kinematics.inertia_com_W,
                                                    kinematics.com_to_contact_W)
    if kind == "gm":
        return inverse_inertia_gm(kinematics.M, kinematics.J)
    raise ValueError(f"inverse_inertia={kind!r} must be crb or gm")


def CalcPredictedImpulseSet(kinematics: ImpactPointKinematics, normal_W: np.ndarray,
                            parameters: PolyhedronParameters,
                            W: Optional[np.ndarray] = None) -> np.ndarray:
    """The predicted form's impulses per unit approach speed (k x 3,
    impact.predicted_impulses) at `kinematics`: W from W_crb (eq. 20) to W_gm
    (eq. 22), the parameters' friction and restitution. `W`, when given, is
    the caller's W of the parameters' `inverse_inertia`, reused."""
    def inverse_inertia(kind):
        return W if W is not None and parameters.inverse_inertia == kind \
            else CalcInverseInertia(kinematics, kind)
    return predicted_impulse_coefficients(inverse_inertia("crb"), inverse_inertia("gm"),
                                          normal_W, parameters.friction,
                                          parameters.restitution)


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


def CalcPolyhedronSnapshot(kinematics: ImpactPointKinematics, normal_W: np.ndarray,
                           v_minus: np.ndarray,
                           parameters: PolyhedronParameters) -> PolyhedronSnapshot:
    """The polyhedron of eq. 12 for the pre-impact contact velocity `v_minus`
    (world) at `kinematics`, with its projections (eqs. 13-18).

    Raises SeparatingVelocityError when n . v_minus >= 0, ImpactSetError for
    an unbounded set, SingularConfigurationError for a singular J (each an
    ImpactValueError).
    """
    p = parameters
    W = CalcInverseInertia(kinematics, p.inverse_inertia)
    template = _polyhedron_template(tuple(np.asarray(normal_W, float).tolist()), p)
    polyhedron = template.Build(W, as_vector(v_minus, 3, "v_minus"))
    # J, the mass and p - c come from the plant; the parameters are validated.
    projections = project_polyhedron_unchecked(
        polyhedron, kinematics.J, kinematics.mass, kinematics.com_to_contact_W,
        p.peak_force_per_impulse)
    return PolyhedronSnapshot(polyhedron, projections, kinematics)


@functools.lru_cache(maxsize=16)
def _polyhedron_template(normal_W: tuple, parameters: PolyhedronParameters
                         ) -> PolyhedronTemplate:
    """The state-independent part of the polyhedron, made once per normal and
    (frozen, hashable) parameters."""
    p = parameters
    return PolyhedronTemplate.Make(normal_W, p.friction, p.restitution, p.num_generators,
                                   p.approximation)
