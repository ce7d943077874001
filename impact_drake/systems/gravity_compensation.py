"""GravityCompensation: the actuation feed-forward that cancels gravity."""

from pydrake.systems.framework import LeafSystem

from impact_drake.robot import CalcGravityCompensation


class GravityCompensation(LeafSystem):
    """u_ff = -B^T tau_g(q), as the Panda's own controller adds it under the
    joint PD ("kinematic control"). Feeds the plant's actuation input, which
    Drake adds to the PD output before clamping at the effort limits.

    Input port `robot_state` (q, v of the model instance).
    Output port `actuation` (na,).
    """

    def __init__(self, plant, model_instance):
        super().__init__()
        self._plant = plant
        self._instance = model_instance
        self._plant_context = plant.CreateDefaultContext()
        nq = plant.num_positions(model_instance)
        nv = plant.num_velocities(model_instance)
        self._nq = nq
        self.DeclareVectorInputPort("robot_state", nq + nv)
        self.DeclareVectorOutputPort(
            "actuation", plant.num_actuated_dofs(model_instance), self._calc_actuation)

    def _calc_actuation(self, context, output):
        state = self.get_input_port().Eval(context)
        self._plant.SetPositions(self._plant_context, self._instance, state[:self._nq])
        output.SetFromVector(CalcGravityCompensation(
            self._plant, self._plant_context, self._instance))
