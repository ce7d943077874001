"""The QP paper's H-1.1 in simulation: the impulse integrated from the
contact force lies inside the impulse polyhedron (eq. 12) built from the
pre-impact state, for the wall friction of the paper's two configurations
(mu = 0.279, 0.114) and two approach speeds of the reference controller.

What the simulation shows: the friction cone (eq. 7) and the upper plane of
restitution (c_r = 0.3) hold, but every measured impulse lies below the lower
plane (c_r = 0) of the W_crb polyhedron, so H-1.1 fails here; measured with
the free-joint W_gm the same impulses imply a c_r inside the bounds
(test_h11_fails_on_the_crb_lower_plane_and_the_impulse_is_gm_sized). The contact's friction is the wall's mu: the diagram gives
the tool the same mu, because Drake combines the two surfaces' friction
(test_wall_friction_is_the_contact_friction).
"""

import dataclasses

import numpy as np
import pytest

from pydrake.multibody.plant import CalcContactFrictionFromSurfaceProperties

from impact_drake.analysis import first_impact_interval
from impact_drake.scene import MakeScene
from impact_drake.simulation import RunSimulation

FRICTIONS = (0.279, 0.114)
SPEEDS = (0.1, 0.15)
CASES = [(mu, speed) for mu in FRICTIONS for speed in SPEEDS]
TOL = 1e-6   # relative, as ImpulsePolyhedron.contains


@dataclasses.dataclass
class Impact:
    impulse_W: np.ndarray     # integrated contact force over the first contact, N s
    snapshot: object          # the builder's output at the pre-impact state
    speed: float


def run_impact(reference_scenario, mu, speed):
    """One approach of the reference scenario with wall friction `mu` at
    `speed`; the tool tip starts 8 cm above the wall."""
    scenario = dataclasses.replace(
        reference_scenario, duration=0.08 / speed + 0.1,
        wall=dataclasses.replace(reference_scenario.wall, friction=mu),
        controller=dataclasses.replace(reference_scenario.controller, approach_speed=speed))
    result = RunSimulation(scenario, progress=False)
    interval = first_impact_interval(result.times, result.contact_force_W)
    assert interval is not None and interval.end < result.times[-1], "contact did not end"
    k = np.searchsorted(result.times, interval.start) - 1   # last sample before contact
    builder = result.built.polyhedron_builder
    context = builder.CreateDefaultContext()
    builder.GetInputPort("robot_state").FixValue(
        context, np.concatenate([result.q[:, k], result.v[:, k]]))
    snapshot = builder.GetOutputPort("impulse_polyhedron").Eval(context)
    return Impact(interval.impulse_W, snapshot, speed)


@pytest.fixture(scope="module")
def impacts(reference_scenario):
    return {case: run_impact(reference_scenario, *case) for case in CASES}


def rows_violated(poly, iota):
    scale = max(np.linalg.norm(iota), np.abs(poly.b).max())
    return poly.A @ iota - poly.b > TOL * scale


@pytest.mark.parametrize("case", CASES)
def test_pre_impact_polyhedron_uses_the_scenario_and_the_approach(impacts, case):
    mu, speed = case
    poly = impacts[case].snapshot.polyhedron
    assert poly is not None, impacts[case].snapshot.reason
    assert poly.friction == mu and poly.restitution == (0.0, 0.3)
    assert poly.num_generators == 8 and poly.approximation == "outer"
    assert poly.v_n == pytest.approx(-speed, rel=0.05)


@pytest.mark.parametrize("case", CASES)
def test_impulse_satisfies_the_friction_cone_and_the_upper_plane(impacts, case):
    """Rows 0..N-1 of A (the cone faces, eq. 7) and row N+1 (c_r = 0.3, eq. 11).

    The contact's friction is the wall's mu (see the last test), so Coulomb's
    law bounds |iota_t| / iota_n by mu: measured 0.19 and 0.10 for mu = 0.279,
    0.075 and 0.063 for mu = 0.114, at 0.1 and 0.15 m/s.
    """
    impact = impacts[case]
    poly = impact.snapshot.polyhedron
    violated = rows_violated(poly, impact.impulse_W)
    N = poly.num_generators
    assert poly.normal @ impact.impulse_W > 0.0
    assert not violated[:N].any() and not violated[N + 1]
    # And Coulomb's cone itself (eq. 6), which the outer polygon contains.
    iota_n = poly.normal @ impact.impulse_W
    assert np.linalg.norm(impact.impulse_W - iota_n * poly.normal) <= case[0] * iota_n


#: How far n^T W_gm iota / |v_n^-| may fall outside 1 + [c_lo, c_hi]: W_gm
#: (eq. 22) leaves out the joint torques' impulse during the contact, which
#: adds 5% of |v_n^-| over the compression (0.008 of 0.150 m/s, measured by
#: integrating the logged actuation for mu = 0.279 at 0.15 m/s, when this
#: test was a strict xfail; not re-measured since).
GM_TORQUE_MARGIN = 0.1


@pytest.mark.parametrize("case", CASES)
def test_h11_fails_on_the_crb_lower_plane_and_the_impulse_is_gm_sized(impacts, case):
    """H-1.1 does not hold here, and this says where and why.

    The measured impulse violates only row N of A, the c_r = c_lo plane of
    the W_crb polyhedron: n^T W_crb iota < |v_n^-| (an implied c_r below 0).
    W_crb assumes the arm moves as one locked composite rigid body
    (assumption A.3); the simulated PD joints do not lock it during the
    compliant contact. With the free-joint W_gm = J M^-1 J^T (jump paper
    eq. 22) of the same pre-impact state, the same impulse implies a c_r
    inside [c_lo, c_hi] up to GM_TORQUE_MARGIN (measured: 1 + c_r = 0.97-1.14
    under W_gm, 0.69-0.77 under W_crb).
    """
    impact = impacts[case]
    poly = impact.snapshot.polyhedron
    kinematics = impact.snapshot.kinematics
    N = poly.num_generators
    violated = rows_violated(poly, impact.impulse_W)
    assert np.flatnonzero(violated).tolist() == [N]
    speed = -poly.v_n
    n = poly.normal
    c_lo, c_hi = poly.restitution
    # W_gm written out from the plant's M and J at the pre-impact state.
    W_gm = kinematics.J @ np.linalg.solve(kinematics.M, kinematics.J.T)
    W_crb = poly.W
    implied_crb = n @ W_crb @ impact.impulse_W / speed - 1.0
    implied_gm = n @ W_gm @ impact.impulse_W / speed - 1.0
    assert implied_crb < c_lo
    assert c_lo - GM_TORQUE_MARGIN <= implied_gm <= c_hi + GM_TORQUE_MARGIN
    # The locked-body model is the worse explanation of the measured impulse.
    assert c_lo - implied_crb > max(c_lo - implied_gm, 0.0)


@pytest.mark.parametrize("mu", FRICTIONS)
def test_wall_friction_is_the_contact_friction(reference_scenario, mu):
    """The friction Drake applies between the tool and the wall."""
    scenario = dataclasses.replace(
        reference_scenario, wall=dataclasses.replace(reference_scenario.wall, friction=mu))
    scene = MakeScene(scenario)
    inspector = scene.scene_graph.model_inspector()

    def surface(body):
        geometry, = scene.plant.GetCollisionGeometriesForBody(body)
        return inspector.GetProximityProperties(geometry).GetProperty(
            "material", "coulomb_friction")

    wall, = (scene.plant.get_body(index) for index in scene.plant.GetBodyIndices(
        scene.plant.GetModelInstanceByName(scenario.wall_model)))
    friction = CalcContactFrictionFromSurfaceProperties(surface(scene.tool_body),
                                                        surface(wall))
    assert friction.dynamic_friction() == pytest.approx(mu, rel=1e-12)
