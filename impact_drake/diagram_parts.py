"""Diagram parts every kind of scenario shares: the loggers (one multiplexed
VectorLogSink a rate), the Meshcat illustration and the Franka command path
(a FrankaRateLimiter between a controller and a robot's joint PD)."""

import dataclasses

import numpy as np
from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

from impact_drake.scenario import ScenarioError
from impact_drake.franka_limits import FRANKA_PERIOD
from impact_drake.systems.franka_rate_limiter import FrankaRateLimiter


class SignalLog:
    """One signal's rows of a multiplexed VectorLog (AddLoggers): `data()`
    (size, N) and `sample_times()` (N,), as a VectorLog gives them."""

    def __init__(self, log, rows: slice):
        self._log, self._rows = log, rows

    def data(self) -> np.ndarray:
        return self._log.data()[self._rows]

    def sample_times(self) -> np.ndarray:
        return self._log.sample_times()


@dataclasses.dataclass(frozen=True)
class LoggedSignal:
    """One signal that AddLoggers logs: rows `rows` of `logger`'s input."""
    logger: object        # VectorLogSink
    rows: slice

    def FindLog(self, context) -> SignalLog:
        """This signal's log in `context` (the root context)."""
        return SignalLog(self.logger.FindLog(context), self.rows)


def _log_multiplexed(builder, ports: dict, period: float, name: str) -> dict:
    """One VectorLogSink `log_<name>` every `period` of the Multiplexer of
    `ports` (name -> port): one publish event a period for all of them
    instead of one each (Experiment 1 runs about 4 % faster than with one
    VectorLogSink a signal).
    Returns name -> LoggedSignal."""
    sizes = [port.size() for port in ports.values()]
    mux = builder.AddSystem(Multiplexer(sizes))
    # Its inputs are u0, u1, ...: the name says which signal each is, for the
    # Diagram's picture.
    mux.set_name(f"{name}_signals: {', '.join(ports)}")
    for i, port in enumerate(ports.values()):
        builder.Connect(port, mux.get_input_port(i))
    logger = LogVectorOutput(mux.get_output_port(), builder, period)
    logger.set_name(f"log_{name}")
    starts = np.cumsum([0] + sizes)
    return {signal: LoggedSignal(logger, slice(int(starts[i]), int(starts[i + 1])))
            for i, signal in enumerate(ports)}


def AddLoggers(builder, sources: dict, period: float, controller=None,
               controller_ports: tuple = (), control_period: float | None = None) -> dict:
    """Logs each output port of `sources` (name -> port) every `period` and
    each of `controller`'s `controller_ports` every `control_period`, each
    set through one multiplexed VectorLogSink (`log_plant_step`,
    `log_controller`). Returns name -> LoggedSignal, whose FindLog(context)
    reads like a VectorLogSink's."""
    loggers = _log_multiplexed(builder, sources, period, "plant_step")
    if controller_ports:
        loggers |= _log_multiplexed(
            builder, {name: controller.GetOutputPort(name) for name in controller_ports},
            control_period, "controller")
    return loggers


def AddMeshcatVisualization(builder, scene, meshcat, config):
    """The scene's illustration geometry (and its contact forces when
    `config.show_contact_forces`) in `meshcat`, with `config`'s camera and
    without Meshcat's own world axes (at the robot's base they read as stray
    lines; the grid stays); returns the MeshcatVisualizer (for recording)."""
    meshcat.SetProperty("/Axes", "visible", False)
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, scene.scene_graph, meshcat,
        MeshcatVisualizerParams(publish_period=config.publish_period, role=Role.kIllustration))
    if config.show_contact_forces:
        ContactVisualizer.AddToBuilder(
            builder, scene.plant, meshcat,
            ContactVisualizerParams(publish_period=config.publish_period,
                                    newtons_per_meter=200.0, radius=0.004))
    meshcat.SetCameraPose(np.asarray(config.camera_position, float),
                          np.asarray(config.camera_target, float))
    return visualizer


def AddCommandPath(builder, command_port, desired_state_port, initial_q, enabled: bool,
                   control_period: float, period_key: str):
    """The command path from a controller's desired state to a robot's joint
    PD: through a FrankaRateLimiter (Franka's velocity, acceleration and jerk
    limits, as libfranka applies them) when `enabled`, else directly (for
    comparison only). Returns the limiter (None when not enabled) and the
    port the PD reads. ScenarioError naming `period_key` when the limiter is
    on and the controller's period is not libfranka's 1 ms."""
    if not enabled:
        builder.Connect(command_port, desired_state_port)
        return None, command_port
    if abs(control_period - FRANKA_PERIOD) > 1e-12:
        raise ScenarioError(
            f"'{period_key}' must be {FRANKA_PERIOD:g} s (libfranka's 1 kHz command rate) "
            f"while 'franka_rate_limiter' is on, got {control_period:g} s")
    limiter = builder.AddSystem(FrankaRateLimiter(initial_q))
    builder.Connect(command_port, limiter.GetInputPort("commanded_state"))
    builder.Connect(limiter.GetOutputPort("desired_state"), desired_state_port)
    return limiter, limiter.GetOutputPort("desired_state")


def CommandLimiterActivity(limiter, root_context) -> dict | None:
    """The FrankaRateLimiter's activity over the run (None when it is off):
    per joint the 1 kHz updates that cut the command and the largest cut of
    the commanded velocity (rad/s)."""
    if limiter is None:
        return None
    return limiter.GetActivity(limiter.GetMyContextFromRoot(root_context))
