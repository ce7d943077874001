"""Tests of ImpulsePolyhedronBuilder (impact_drake/systems/impulse_polyhedron_builder.py):
fixed port values against ImpulsePolyhedron.build on the same W and v^- (QP
paper eq. 12) and project_polyhedron (eqs. 13-18)."""

import dataclasses

import numpy as np
import pytest

from impact_drake.impact.errors import ImpactValueError
from impact_drake.single_arm.diagram import MakeSimulationDiagram
from impact_drake.impact.polyhedron_parameters import PolyhedronParameters
from impact_drake.impact_point import PolyhedronSnapshot
from impact_drake.scene import MakeScene
from impact_drake.impact.inverse_inertia import inverse_inertia_crb, inverse_inertia_gm
from impact_drake.impact.polyhedron import ImpulsePolyhedron
from impact_drake.impact.projections import project_polyhedron
from impact_drake.scenario import ImpactAwareQpConfig
from impact_drake.systems.impulse_polyhedron_builder import ImpulsePolyhedronBuilder

# A tool-tip velocity toward the wall (normal +z) with a tangential component.
TIP_VELOCITY_W = np.array([0.03, -0.02, -0.15])


@pytest.fixture(scope="module")
def scene(reference_scenario):
    return MakeScene(reference_scenario)


def make_builder(scene, **parameters):
    parameters = PolyhedronParameters(**{"friction": 0.279, **parameters})
    return ImpulsePolyhedronBuilder(scene.controller_model, scene.wall_normal_W, parameters)


def evaluate(builder, q, v, normal=None):
    context = builder.CreateDefaultContext()
    builder.GetInputPort("robot_state").FixValue(context, np.concatenate([q, v]))
    if normal is not None:
        builder.GetInputPort("contact_normal_W").FixValue(context, normal)
    return builder.GetOutputPort("impulse_polyhedron").Eval(context)


def approaching_velocity(scene, q):
    """Joint velocities that move the tool tip at TIP_VELOCITY_W (least norm)."""
    k = scene.controller_model.impact_model.Calc(q, np.zeros(scene.plant.num_velocities()))
    return np.linalg.pinv(k.J) @ TIP_VELOCITY_W


def assert_same_arrays(a, b):
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("inverse_inertia", ["crb", "gm"])
def test_output_equals_build_on_the_same_W_and_velocity(scene, reference_scenario,
                                                       inverse_inertia):
    q = np.asarray(reference_scenario.initial_q)
    v = approaching_velocity(scene, q)
    builder = make_builder(scene, restitution=(0.05, 0.4), num_generators=6,
                           approximation="inner", inverse_inertia=inverse_inertia,
                           peak_factor=2.5, impact_duration=0.02)
    snapshot = evaluate(builder, q, v)
    assert isinstance(snapshot, PolyhedronSnapshot) and snapshot.reason is None

    k = scene.controller_model.impact_model.Calc(q, v)
    W = (inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
         if inverse_inertia == "crb" else inverse_inertia_gm(k.M, k.J))
    expected = ImpulsePolyhedron.build(W, scene.wall_normal_W, k.J @ v, 0.279,
                                       restitution=(0.05, 0.4), num_generators=6,
                                       approximation="inner")
    poly = snapshot.polyhedron
    for name in ("W", "v_minus", "generators", "vertices", "A", "b"):
        assert_same_arrays(getattr(poly, name), getattr(expected, name))
    assert poly.restitution == (0.05, 0.4) and poly.friction == 0.279
    np.testing.assert_allclose(poly.v_minus, TIP_VELOCITY_W, atol=1e-12)  # v^- = tool tip's
    projections = project_polyhedron(expected, k.J, k.mass, k.com_W, k.contact_point_W,
                                     peak_factor=2.5, impact_duration=0.02).as_dict()
    for name, vertices in snapshot.projections.as_dict().items():
        assert_same_arrays(vertices, projections[name])
    assert_same_arrays(snapshot.kinematics.contact_point_W, k.contact_point_W)


def test_contact_normal_input_overrides_the_construction_normal(scene, reference_scenario):
    q = np.asarray(reference_scenario.initial_q)
    v = approaching_velocity(scene, q)
    tilted = np.array([0.3, 0.0, 1.0]) / np.hypot(0.3, 1.0)
    snapshot = evaluate(make_builder(scene), q, v, normal=2.0 * tilted)
    assert_same_arrays(snapshot.polyhedron.normal, tilted)
    k = scene.controller_model.impact_model.Calc(q, v)
    W = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
    expected = ImpulsePolyhedron.build(W, tilted, k.J @ v, 0.279)
    assert_same_arrays(snapshot.polyhedron.vertices, expected.vertices)


@pytest.mark.parametrize("sign", [0.0, -1.0])
def test_static_or_separating_state_gives_no_polyhedron(scene, reference_scenario, sign):
    q = np.asarray(reference_scenario.initial_q)
    v = sign * approaching_velocity(scene, q)   # at rest, or moving away
    snapshot = evaluate(make_builder(scene), q, v)
    assert snapshot.polyhedron is None and snapshot.projections is None
    assert "not negative" in snapshot.reason
    assert_same_arrays(snapshot.kinematics.q, q)


def test_zero_normal_input_gives_no_polyhedron_instead_of_raising(scene,
                                                                 reference_scenario):
    q = np.asarray(reference_scenario.initial_q)
    snapshot = evaluate(make_builder(scene), q, approaching_velocity(scene, q),
                        normal=np.zeros(3))
    assert snapshot.polyhedron is None and "zero" in snapshot.reason


@pytest.mark.parametrize("parameters, message", [
    ({"friction": 0.0}, "friction"),
    ({"restitution": (0.4, 0.2)}, "exceeds"),
    ({"restitution": (0.0, 1.5)}, "restitution"),
    ({"num_generators": 2}, "num_generators"),
    ({"approximation": "middle"}, "approximation"),
    ({"inverse_inertia": "lumped"}, "inverse_inertia"),
    ({"peak_factor": -3.0}, "peak_factor"),
    ({"impact_duration": 0.0}, "impact_duration"),
])
def test_bad_parameters_raise_at_construction(scene, parameters, message):
    with pytest.raises(ImpactValueError, match=message):
        make_builder(scene, **parameters)


def test_simulation_diagram_builder_takes_the_qp_parameters_or_the_papers(
        reference_scenario):
    """MakeSimulationDiagram: the QP controller's polyhedron parameters when it
    is the controller (friction None -> the wall's), else the QP paper's."""
    built = MakeSimulationDiagram(reference_scenario)
    assert built.polyhedron_builder.parameters == PolyhedronParameters(
        friction=0.279, restitution=(0.0, 0.3), num_generators=8, approximation="outer",
        inverse_inertia="crb", peak_factor=3.0, impact_duration=0.018)
    qp = ImpactAwareQpConfig(friction=None, restitution=[0.05, 0.25], num_generators=6,
                             approximation="inner", inverse_inertia="gm",
                             peak_factor=2.0, impact_duration=0.02)
    scenario = dataclasses.replace(
        reference_scenario, controller=qp,
        wall=dataclasses.replace(reference_scenario.wall, friction=0.114))
    assert MakeSimulationDiagram(scenario).polyhedron_builder.parameters == PolyhedronParameters(
        friction=0.114, restitution=(0.05, 0.25), num_generators=6, approximation="inner",
        inverse_inertia="gm", peak_factor=2.0, impact_duration=0.02)
    scenario = dataclasses.replace(scenario, controller=dataclasses.replace(qp, friction=0.2))
    assert MakeSimulationDiagram(scenario).polyhedron_builder.parameters.friction == 0.2
