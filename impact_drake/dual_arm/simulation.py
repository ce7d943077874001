"""Runs a dual-arm scenario's Diagram and collects its logs."""

import dataclasses

import numpy as np
from pydrake.systems.analysis import Simulator

from impact_drake.diagram_parts import CommandLimiterActivity
from impact_drake.dual_arm.diagram import DualArmDiagram, MakeDualArmDiagram
from impact_drake.scenario import ScenarioError
from impact_drake.running import AdvanceWithProgress, ControllerFailedError
from impact_drake.systems.dual_arm_qp_controller import DUAL_ARM_STEP_MS_ROW
from impact_drake.dual_arm.scenario import ValidateDualArmScenario


@dataclasses.dataclass
class DualArmResult:
    """Logged signals of one run, (k, N) arrays sampled at `times` (plant
    period) or `controller_times` (control period)."""
    scenario: object
    built: DualArmDiagram
    times: np.ndarray
    plant_state: np.ndarray          # the whole simulated plant's [q; v]
    contact_force_W: list            # per arm, (3, N)
    impact_state: list               # per arm, (5, N) ImpactDetector state
    controller_times: np.ndarray
    controller_logs: dict            # DUAL_ARM_DEBUG_PORTS + grasp_times -> (k, M)
    wall_time: float
    sim_duration: float
    command_limiters: list = None    # per arm, diagram_parts.CommandLimiterActivity

    @property
    def controller_step_ms(self) -> np.ndarray:
        """The QP's wall-clock step time (ms) of every tick, from its logged `qp_status`."""
        return self.controller_logs["qp_status"][DUAL_ARM_STEP_MS_ROW]

    def arm_state(self, i):
        """(q, v) of arm i, (7, N) each."""
        plant, robot = self.built.plant, self.built.scene.arms[i].robot
        nq = plant.num_positions()
        q_index = plant.GetPositionsFromArray(robot, np.arange(nq, dtype=float)).astype(int)
        v_index = plant.GetVelocitiesFromArray(
            robot, np.arange(plant.num_velocities(), dtype=float)).astype(int)
        return self.plant_state[q_index], self.plant_state[nq + v_index]

    def box_pose_and_velocity(self):
        """(p_WBox (3, N), v_WBox (3, N), w_WBox (3, N)) from the logged state."""
        plant, body = self.built.plant, self.built.scene.box_body
        nq = plant.num_positions()
        q0, v0 = body.floating_positions_start(), body.floating_velocities_start_in_v()
        x = self.plant_state
        return x[q0 + 4:q0 + 7], x[nq + v0 + 3:nq + v0 + 6], x[nq + v0:nq + v0 + 3]


def _check_controller_ran(scenario, built, context) -> None:
    """ControllerFailedError when the dual-arm QP failed on every tick, as the
    single-arm run's check (simulation._check_controller_ran)."""
    controller = built.controller
    _, failures, _, ticks = controller.GetOutputPort("qp_status").Eval(
        controller.GetMyContextFromRoot(context))
    ticks = int(ticks)
    if ticks > 0 and failures >= ticks:
        raise ControllerFailedError(
            f"the dual-arm QP failed on every one of its {ticks} ticks: the robots only "
            "got the safe fallback; check the controller settings (e.g. "
            f"dual_arm.impact_duration {scenario.dual_arm.impact_duration:g} s, "
            f"dual_arm.solver {scenario.dual_arm.solver})")


def RunDualArmSimulation(scenario, meshcat=None, duration=None, progress=True,
                         record=False) -> DualArmResult:
    if duration is not None:  # --duration: the cap and the periods' step counts
        try:
            ValidateDualArmScenario(dataclasses.replace(scenario, duration=float(duration)),
                                    "--duration")
        except ScenarioError as error:
            raise ScenarioError(str(error).replace("'duration'", "the duration")) from None
    built = MakeDualArmDiagram(scenario, meshcat=meshcat)
    duration = scenario.duration if duration is None else float(duration)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    plant_context = built.plant.GetMyMutableContextFromRoot(context)
    for arm in built.scene.arms:
        built.plant.SetPositions(plant_context, arm.robot, scenario.initial_q)
    wall_time = AdvanceWithProgress(simulator, duration, progress,
                                    built.visualizer if record else None)
    _check_controller_ran(scenario, built, context)

    def log(name):
        return built.loggers[name].FindLog(context)

    arms = [arm.name for arm in built.scene.arms]
    controller_names = [name for name in built.loggers
                        if name != "plant_state" and not name.endswith(("_W", "_impact_state"))]
    state = log("plant_state")
    return DualArmResult(
        scenario=scenario, built=built, times=state.sample_times(), plant_state=state.data(),
        contact_force_W=[log(f"{a}_contact_force_W").data() for a in arms],
        impact_state=[log(f"{a}_impact_state").data() for a in arms],
        controller_times=log("qp_status").sample_times(),
        controller_logs={name: log(name).data() for name in controller_names},
        wall_time=wall_time, sim_duration=duration,
        command_limiters=[CommandLimiterActivity(limiter, context)
                          for limiter in built.rate_limiters])
