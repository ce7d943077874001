"""SimulationResult: the logged signals of one single-arm run (RunSimulation)."""

import dataclasses
import functools

import numpy as np

from impact_drake.systems.impact_aware_qp_controller import STEP_MS_ROW


@dataclasses.dataclass
class SimulationResult:
    """Logged signals of one run, as (n, N) arrays sampled at `times`."""
    scenario: object
    built: object             # the SimulationDiagram
    times: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_desired: np.ndarray
    v_desired: np.ndarray
    contact_force_W: np.ndarray
    net_actuation: np.ndarray
    impact_state: np.ndarray      # the detector's logged state (ImpactDetector)
    wall_time: float
    sim_duration: float
    root_context: object = None   # the Diagram's context after the run
    controller_logs: dict = dataclasses.field(default_factory=dict)  # name -> (n, N)
    controller_log_times: np.ndarray = None
    # The controller model's plant context tool_kinematics_at evaluates in.
    _tool_context: object = dataclasses.field(default=None, init=False, repr=False)

    @functools.cached_property
    def _tool_kinematics(self) -> tuple:
        """The tool tip's position p_WT and velocity v_WT (= J v, eq. 1) in world
        at every logged sample, (3, N) each (tool_kinematics_at); computed
        when first read."""
        samples = [self.tool_kinematics_at(k) for k in range(len(self.times))]
        return (np.array([p for p, _ in samples]).T, np.array([v for _, v in samples]).T)

    def tool_kinematics_at(self, k: int) -> tuple:
        """(p_WT, v_WT) at sample k, on the controller model's plant: the
        tool-tip frame's pose and spatial velocity only (forward kinematics,
        no mass matrix or Jacobian). A sweep reads one sample."""
        if "_tool_kinematics" in self.__dict__:
            p, v = self._tool_kinematics
            return p[:, k], v[:, k]
        model = self.built.controller_model
        plant, frame = model.plant, model.tool_frame
        if self._tool_context is None:
            self._tool_context = plant.CreateDefaultContext()
        plant.SetPositionsAndVelocities(self._tool_context,
                                        np.concatenate([self.q[:, k], self.v[:, k]]))
        return (frame.CalcPoseInWorld(self._tool_context).translation(),
                frame.CalcSpatialVelocityInWorld(self._tool_context).translational())

    @property
    def tool_position_W(self) -> np.ndarray:
        """p_WT (3, N): the tool tip's position at every sample."""
        return self._tool_kinematics[0]

    @property
    def tool_velocity_W(self) -> np.ndarray:
        """v_WT (3, N): the tool tip's velocity at every sample."""
        return self._tool_kinematics[1]

    @property
    def controller_step_ms(self) -> np.ndarray | None:
        """The QP's wall-clock step time (ms) of every tick, from its logged
        `qp_status` (None for the reference controller)."""
        status = self.controller_logs.get("qp_status")
        return None if status is None else status[STEP_MS_ROW]

    @property
    def impact_detected(self) -> bool:
        """The detector's latch at the end of the run."""
        return bool(self.impact_state[0, -1] > 0.5)

    @property
    def impact_time(self) -> float | None:
        """The detection time (s), None if nothing was detected."""
        return float(self.impact_state[1, -1]) if self.impact_detected else None

    @property
    def tool_normal_velocity(self) -> np.ndarray:
        """n . v_tool over time (m/s); negative while approaching the wall."""
        return self.built.scene.wall_normal_W @ self.tool_velocity_W
