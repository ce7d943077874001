"""Timing figures for `impact-drake bench`: medians of wall-clock times.

Functions here return figures; they assert nothing about speed.
"""

import time
from typing import Callable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from impact_drake.impact.impulses import (
    check_restitution, normal_impulse, normal_impulse_unchecked)
from impact_drake.impact.inverse_inertia import as_vector, inverse_inertia_crb
from impact_drake.impact.linalg import unit_vector
from impact_drake.impact.predictions import (
    JumpPredictions, predict_jumps, predict_task_space, predict_task_space_unchecked)
from impact_drake.impact_point import CalcInverseInertia
from impact_drake.robot import ImpactPointKinematics, RobotImpactModel
from impact_drake.scene import MakeScene


def median_us(function: Callable[[], object], repeats: int) -> float:
    """Median wall-clock microseconds of `function()` over `repeats` calls."""
    function()  # warm-up: caches, lazy imports
    samples = np.empty(repeats)
    for i in range(repeats):
        start = time.perf_counter_ns()
        function()
        samples[i] = time.perf_counter_ns() - start
    return float(np.median(samples)) / 1e3


def time_prediction(impact_model: RobotImpactModel, q: np.ndarray, velocity_W: np.ndarray,
                    normal_W: np.ndarray, restitution: float = 0.0, repeats: int = 2000) -> dict:
    """Median time, in microseconds, of one joint-velocity-jump prediction at q.

    `impact_model` is a RobotImpactModel, `q` the whole plant's positions
    (v = 0), `velocity_W` the contact point's pre-impact velocity. Returns
    a dict:
      crb_with_plant_us: q -> M, J, CRB (RobotImpactModel.Calc) -> W_crb
        (eq. 20) -> iota_crb (eq. 12) -> dq_crb (eq. 21), the plant's values
        used unchecked (as the QP tick does) and v^- validated;
      crb_math_us: the same from the evaluated kinematics (no plant call);
      crb_checked_math_us: the same through the validated public functions
        (inverse_inertia_crb, normal_impulse, predict_task_space);
      all_with_plant_us / all_math_us: likewise for all three predictions
        (predict_jumps: eqs. 5-6, 12, 20-23).
    """
    q = np.asarray(q, float)
    v = np.zeros(impact_model.plant.num_velocities())
    normal_W = unit_vector(normal_W, "normal_W")  # fixed, validated once (as the QP does)
    restitution = check_restitution(restitution)

    def crb(k: ImpactPointKinematics) -> np.ndarray:
        # k comes from the plant (unchecked, as in the QP tick); v^- is validated.
        W = CalcInverseInertia(k, "crb")
        iota = normal_impulse_unchecked(W, normal_W, as_vector(velocity_W, 3, "velocity_W"),
                                        restitution)
        return predict_task_space_unchecked(k.J, W, iota)

    def crb_checked(k: ImpactPointKinematics) -> np.ndarray:
        W = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
        return predict_task_space(k.J, W, normal_impulse(W, normal_W, velocity_W, restitution))

    def all_three(k: ImpactPointKinematics) -> JumpPredictions:
        W = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
        return predict_jumps(k.M, k.J, W, normal_W, velocity_W, restitution)

    kinematics = impact_model.Calc(q, v)
    return {
        "crb_with_plant_us": median_us(lambda: crb(impact_model.Calc(q, v)), repeats),
        "crb_math_us": median_us(lambda: crb(kinematics), repeats),
        "crb_checked_math_us": median_us(lambda: crb_checked(kinematics), repeats),
        "all_with_plant_us": median_us(lambda: all_three(impact_model.Calc(q, v)), repeats),
        "all_math_us": median_us(lambda: all_three(kinematics), repeats),
        "plant_evaluation_us": median_us(lambda: impact_model.Calc(q, v), repeats),
    }


def plant_only_real_time_factor(scenario, duration: float) -> float:
    """Simulated over wall-clock seconds of `scenario`'s scene alone: the same
    plant (MakeScene), its joint PD holding initial_q and the gravity
    feed-forward on the controller model (both C++, as in the closed loop),
    no Python system. The closed loop's real-time factor over this one is
    what its Python systems cost."""
    builder = DiagramBuilder()
    scene = MakeScene(scenario, builder)
    plant, robot = scene.plant, scene.robot
    q0 = np.asarray(scenario.initial_q, float)
    hold = builder.AddSystem(ConstantVectorSource(np.concatenate([q0, np.zeros(len(q0))])))
    builder.Connect(hold.get_output_port(), plant.get_desired_state_input_port(robot))
    gravity = builder.AddSystem(InverseDynamics(
        scene.controller_model.plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    builder.Connect(plant.get_state_output_port(robot), gravity.get_input_port_estimated_state())
    builder.Connect(gravity.get_output_port_generalized_force(),
                    plant.get_actuation_input_port(robot))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), robot, q0)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return duration / (time.perf_counter() - start)
