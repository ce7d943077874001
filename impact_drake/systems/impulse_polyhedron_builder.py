"""ImpulsePolyhedronBuilder: the impulse polyhedron (QP paper eq. 12) and its
projections (eqs. 13-18) at the robot's current state."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.linalg import unit_vector
from impact_drake.impact.polyhedron_parameters import PolyhedronParameters
from impact_drake.impact_point import CalcPolyhedronSnapshot, PolyhedronSnapshot


class ImpulsePolyhedronBuilder(LeafSystem):
    """Builds the impulse polyhedron X_iota (eq. 12) and its projections
    (eqs. 13-18) at the current state, with v^- the current tool-tip velocity
    (the papers' one-step preview of an impact at the next tick), on the
    controller's model (`controller_model`, a scene.ControllerModel).

    Input port `robot_state` (2 n,): [q; v] of the arm.
    Input port `contact_normal_W` (3,), optional: the contact normal, out of
      the wall; when unconnected, `normal_W` given here.
    Output port `impulse_polyhedron` (abstract PolyhedronSnapshot). It never
      raises during a simulation: when there is no impact to bound (the tool
      separating or static, n . v^- >= 0) or no bounded polyhedron (e.g. a
      singular J), it holds polyhedron = None and the reason.
    """

    def __init__(self, controller_model, normal_W: np.ndarray,
                 parameters: PolyhedronParameters):
        super().__init__()
        self._model = controller_model
        self._normal_W = unit_vector(normal_W, "normal_W")
        self._parameters = parameters
        plant = controller_model.plant
        n = plant.num_positions() + plant.num_velocities()
        self._state_port = self.DeclareVectorInputPort("robot_state", n)
        # The controller plant's context at the input state: a cache entry of
        # this system's context (as Drake's InverseDynamics keeps its plant
        # context), never a member written inside an output calculation.
        self._plant_context = self.DeclareCacheEntry(
            "controller_plant_context",
            ValueProducer(allocate=lambda: AbstractValue.Make(plant.CreateDefaultContext()),
                          calc=self._calc_plant_context),
            {self.input_port_ticket(self._state_port.get_index())})
        self._normal_port = self.DeclareVectorInputPort("contact_normal_W", 3)
        self.DeclareAbstractOutputPort(
            "impulse_polyhedron",
            lambda: AbstractValue.Make(PolyhedronSnapshot(None, None, None, "not evaluated")),
            self._calc_snapshot)

    @property
    def parameters(self) -> PolyhedronParameters:
        return self._parameters

    @property
    def normal_W(self) -> np.ndarray:
        """The normal used when `contact_normal_W` is unconnected."""
        return self._normal_W.copy()

    def _calc_plant_context(self, context, value):
        self._model.plant.SetPositionsAndVelocities(value.get_mutable_value(),
                                                    self._state_port.Eval(context))

    def _calc_snapshot(self, context, output):
        plant_context = self._plant_context.Eval(context)
        kinematics = self._model.impact_model.CalcFromContext(plant_context)
        normal = (self._normal_port.Eval(context) if self._normal_port.HasValue(context)
                  else self._normal_W)
        try:
            snapshot = CalcPolyhedronSnapshot(
                kinematics, normal, kinematics.contact_velocity_W, self._parameters)
        except ImpactValueError as error:  # no impact ahead, or no bounded set here
            snapshot = PolyhedronSnapshot(None, None, kinematics, str(error))
        output.set_value(snapshot)
