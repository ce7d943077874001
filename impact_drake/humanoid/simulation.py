"""Runs a humanoid scenario's grab Diagram (diagram.MakeGrabDiagram) and
measures it: the summary of the `simulate` command, with H-2.1, H-2.2 and
the warnings of the run."""

import dataclasses

import numpy as np
from pydrake.systems.analysis import Simulator

from impact_drake.humanoid.diagram import GrabDiagram, MakeGrabDiagram, MakeHeldGrabSceneDiagram
from impact_drake.humanoid.grab_summary import (
    BoxWindows, CalcGrabTracks, GrabTracks, SummarizeGrab)
from impact_drake.humanoid.grasp import stage_times
from impact_drake.humanoid.model import PALM_FRAMES
from impact_drake.humanoid.whole_body_qp import SIDES
from impact_drake.humanoid.whole_body_qp_controller import CONTROL_PERIOD, LOG_FIELDS
from impact_drake.humanoid.scenario import HumanoidScenario, ValidateHumanoidScenario
from impact_drake.running import AdvanceWithProgress
from impact_drake.scenario import ScenarioError
from impact_drake.verdict import SafetyVerdict, broken_bound_warnings

#: H-2.1 (QP paper Sec. 6.2, "without marking any stop or slow at contacts"):
#: each palm's approach speed, averaged over the 50 ms before contact (the
#: 200 Hz command ripples it), is at least this fraction of the reference.
H21_SPEED_FRACTION = 0.9
#: H-2.2 (synchronised impacts): the palms' first contacts at most this far
#: apart (s): two plant steps.
H22_TIME_DIFFERENCE = 0.002
#: A joint closer than this to its URDF position limit (rad) has reached it.
POSITION_LIMIT_REACHED = 1e-3
#: Where each bound of a verdict comes from, for the warnings.
BOUND_SOURCES = {"impulsive_torque": "the URDF's <limit effort>",
                 "post_impact_velocity": "the URDF's <limit velocity>"}


@dataclasses.dataclass(frozen=True)
class HumanoidResult:
    """One run: its Diagram, the root context after it, the wall time (s),
    the simulated duration (s) and the run's tracks."""
    scenario: HumanoidScenario
    built: GrabDiagram
    root_context: object
    wall_time: float
    sim_duration: float
    tracks: GrabTracks

    @property
    def controller_step_ms(self) -> np.ndarray:
        """The whole-body QP's tick times of the run (ms): its logged
        `step_ms`, once per tick (the samples at the ticks' times; the tick at
        t = 0 comes after the logger's first sample and is not counted)."""
        log = self.built.loggers["qp"].FindLog(self.root_context)
        ticks = log.sample_times() / CONTROL_PERIOD
        step_ms = log.data()[LOG_FIELDS.index("step_ms")]
        return step_ms[(np.abs(ticks - np.round(ticks)) < 1e-6) & (step_ms > 0.0)]


def RunHumanoidSimulation(scenario: HumanoidScenario, meshcat=None, duration=None,
                          progress: bool = True, record: bool = False) -> HumanoidResult:
    """Simulates `scenario` for its duration (or `duration`, validated as the
    scenario's), recording the run in `meshcat` when `record`."""
    if duration is not None:
        try:
            ValidateHumanoidScenario(dataclasses.replace(scenario, duration=float(duration)),
                                     "--duration")
        except ScenarioError as error:
            raise ScenarioError(str(error).replace("'duration'", "the duration")) from None
    duration = scenario.duration if duration is None else float(duration)
    built = MakeGrabDiagram(scenario, meshcat=meshcat)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.SetInitialState(context)
    wall = AdvanceWithProgress(simulator, duration, progress,
                               built.visualizer if record else None)
    return HumanoidResult(scenario, built, context, wall, duration,
                          CalcGrabTracks(built, context))


def HumanoidPlantOnlyRealTimeFactor(scenario: HumanoidScenario, duration: float) -> float:
    """The real-time factor of the grab's plant alone (diagram.MakeHeldGrabSceneDiagram:
    the same plant, box and table, the G1 held standing) over `duration`."""
    built = MakeHeldGrabSceneDiagram(scenario)
    simulator = Simulator(built.diagram)
    built.SetInitialState(simulator.get_mutable_context())
    return duration / AdvanceWithProgress(simulator, duration, progress=False)


def SummarizeHumanoid(result: HumanoidResult, scenario_warnings=()) -> dict:
    """The run's summary: its settings, SummarizeGrab's figures (`contacts`
    with a verdict each), H-2.1 and H-2.2, and `warnings` (the scenario's
    first, then the run's)."""
    scenario = result.scenario
    config = scenario.humanoid
    grab = SummarizeGrab(result.built, result.root_context, result.built.bounds,
                         result.tracks, config.detection_force)
    ratios = [c["approach_speed_mean"] / config.reference_velocity
              if c.get("verdict") is not None else None for c in grab["contacts"]]
    differences = [box["impact_time_difference"] for box in grab["boxes"]]
    difference = None if None in differences else max(differences)
    summary = {"scenario_kind": "humanoid", "sim_duration": result.sim_duration,
               "wall_time": result.wall_time,
               "real_time_factor": result.sim_duration / result.wall_time,
               "form": config.form, "reference_velocity": config.reference_velocity,
               "box_mass": scenario.box_mass, "second_box_mass": scenario.second_box_mass,
               **grab,
               "hypothesis_h2_1": {"holds": all(r is not None and r >= H21_SPEED_FRACTION
                                                for r in ratios),
                                   "approach_speed_mean_ratio": ratios,
                                   "required_ratio": H21_SPEED_FRACTION},
               "hypothesis_h2_2": {"holds": difference is not None
                                   and difference <= H22_TIME_DIFFERENCE + 1e-9,  # 1 ms grid
                                   "impact_time_difference": difference,
                                   "required_at_most": H22_TIME_DIFFERENCE}}
    windows = BoxWindows(result.built, result.root_context)
    for box, (figures, window) in enumerate(zip(grab["boxes"], windows)):
        contacts = [c for c in grab["contacts"] if c["box"] == box + 1]
        figures["grasp"] = _grasp_figures(result, contacts, box, window)
        figures["toss"] = _toss_figures(result, contacts, box, window)
    summary["grasp"], summary["toss"] = grab["boxes"][0]["grasp"], grab["boxes"][0]["toss"]
    summary["warnings"] = [*scenario_warnings, *_run_warnings(summary)]
    return summary


#: The box counts as held when it rose this fraction of the lift height...
HELD_FRACTION = 0.8
#: ...and both palms still press it with more than this (N).
HOLD_FORCE = 1.0


#: The box counts as landed on the ramp when its centre comes this close to
#: the ramp's top plane (its half sizes are 0.06-0.075 m) over the ramp's
#: footprint (0.40 x 0.30 m) widened by RAMP_MARGIN on each side.
LANDED_DISTANCE = 0.09
RAMP_HALF_SIZE = np.array([0.20, 0.15])
RAMP_MARGIN = 0.05


def _toss_figures(result: HumanoidResult, contacts: list, box: int, window: tuple
                  ) -> dict | None:
    """The toss of box `box` (grasp.py stages 3-5) within its BoxWindows
    `window`, None without a swing: when the release began, whether the box
    landed on the ramp, where it ended, and how far each palm ended from
    where every return goes (the first box's approach start), at the end of
    the window (before a next box's turn)."""
    built, plan = result.built, result.scenario.grasp
    if built.ramp_pose is None:
        return None
    detections = [c["detection_time"] for c in contacts if c.get("detection_time") is not None]
    log = built.loggers["state"].FindLog(result.root_context)
    end = window[1]
    plant = built.plant
    context = plant.CreateDefaultContext()
    body, ramp_inverse = built.box_body(box), built.ramp_pose.inverse()
    frames = {side: plant.GetFrameByName(PALM_FRAMES[side]) for side in SIDES}
    release = (min(detections) + stage_times(plan)["release"]) if detections else None
    landed, box_W = False, None
    for t, x in zip(log.sample_times(), log.data().T):
        if t >= end:
            break
        plant.SetPositionsAndVelocities(context, x)
        box_W = plant.EvalBodyPoseInWorld(context, body).translation()
        local = ramp_inverse @ box_W
        landed |= bool(release is not None and t >= release and 0.0 < local[2] < LANDED_DISTANCE
                       and np.all(np.abs(local[:2]) <= RAMP_HALF_SIZE + RAMP_MARGIN))
    return {"release_time": release, "box_landed_on_ramp": landed,
            "box_final_position": box_W.tolist(),
            "palm_return_error": [float(np.linalg.norm(
                frames[side].CalcPoseInWorld(context).translation() - built.reference.start[side]))
                for side in SIDES]}


def _grasp_figures(result: HumanoidResult, contacts: list, box: int, window: tuple) -> dict:
    """The grasp of box `box` after its impacts, at the end of its BoxWindows
    `window` or,
    with a swing, as the swing begins: the box's rise, each palm's normal
    force (n . f, n out of the box) then and its range over the 100 ms
    before, and whether the box is held (HELD_FRACTION, HOLD_FORCE)."""
    plan, built = result.scenario.grasp, result.built
    detections = [c["detection_time"] for c in contacts if c.get("detection_time") is not None]
    state = built.loggers["state"].FindLog(result.root_context)
    times = state.sample_times()
    start, end = window
    end = min(end, times[-1])
    if detections and plan.swing_yaw != 0.0:
        end = min(end, min(detections) + stage_times(plan)["swing"])
    k = int(np.searchsorted(times, end - 1e-9))
    plant, body = built.plant, built.box_body(box)
    context = plant.CreateDefaultContext()
    heights = []
    for x in state.data()[:, [int(np.searchsorted(times, start)), k]].T:
        plant.SetPositionsAndVelocities(context, x)
        heights.append(plant.EvalBodyPoseInWorld(context, body).translation()[2])
    lift = float(heights[1] - heights[0])
    final, spread = [], []
    for side in SIDES:
        log = built.loggers[f"{side}_force"].FindLog(result.root_context)
        f_n = -built.reference.direction[side] @ log.data()
        t = log.sample_times()
        before = (t >= end - 0.1) & (t <= end + 1e-9)
        final.append(float(f_n[before][-1]))
        spread.append([float(f_n[before].min()), float(f_n[before].max())])
    return {"squeeze_force": plan.squeeze_force, "lift_height": plan.lift_height,
            "evaluated_at": float(end), "box_lift_height": lift, "final_normal_force": final,
            "normal_force_range_last_100ms": spread,
            "box_held": bool(lift >= HELD_FRACTION * plan.lift_height > 0.0
                             and min(final) > HOLD_FORCE)}


def _run_warnings(summary: dict) -> list:
    """What a reader of the run must not miss: a palm without contact, a
    broken bound, the capture point out of the feet, a failed QP tick."""
    warnings = []
    for contact in summary["contacts"]:
        if not contact["contact"]:
            warnings.append(f"{contact['name']}: no contact with the box in "
                            f"{summary['sim_duration']:g} s")
            continue
        if contact["verdict"] is None:
            warnings.append(f"{contact['name']}: first touched the box at "
                            f"{contact['impact_time']:.3f} s while not approaching it "
                            f"({contact['approach_speed_at_impact']:+.3f} m/s): not judged")
            continue
        warnings += broken_bound_warnings(SafetyVerdict.FromJson(contact["verdict"]),
                                          BOUND_SOURCES, f"{contact['name']}: ")
    if summary["capture_margin_min"] < 0.0:
        warnings.append(f"the LIP capture point left the support polygon by "
                        f"{-summary['capture_margin_min']:.3f} m: the robot would need a step")
    position = summary["joint_position_margin_min"]
    if position["margin"] < POSITION_LIMIT_REACHED:
        warnings.append(f"{position['joint']} reached its URDF position limit (margin "
                        f"{position['margin']:+.1e} rad): the plant stops it there; the QP's "
                        "rows brake it at whole_body_qp.BRAKING_ACCELERATION")
    if summary["qp_failures"]:
        warnings.append(f"the whole-body QP failed on {summary['qp_failures']} ticks")
    return warnings
