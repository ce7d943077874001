"""Timing figures for `impact-drake bench`: medians of wall-clock times.

Functions here return figures; they assert nothing about speed.
"""

import time

import numpy as np

from impact_drake.impact.impulses import normal_impulse
from impact_drake.impact.inverse_inertia import inverse_inertia_crb
from impact_drake.impact.predictions import predict_jumps, predict_task_space


def median_us(function, repeats):
    """Median wall-clock microseconds of `function()` over `repeats` calls."""
    function()  # warm-up: caches, lazy imports
    samples = np.empty(repeats)
    for i in range(repeats):
        start = time.perf_counter_ns()
        function()
        samples[i] = time.perf_counter_ns() - start
    return float(np.median(samples)) / 1e3


def time_prediction(impact_model, q, velocity_W, normal_W, restitution=0.0, repeats=2000):
    """Median time, in microseconds, of one joint-velocity-jump prediction at q.

    `impact_model` is a RobotImpactModel, `q` the whole plant's positions
    (v = 0), `velocity_W` the contact point's pre-impact velocity. Returns
    a dict:
      crb_with_plant_us: q -> M, J, CRB (RobotImpactModel.Calc) -> W_crb
        (eq. 20) -> iota_crb (eq. 12) -> dq_crb (eq. 21);
      crb_math_us: the same from the evaluated kinematics (no plant call);
      all_with_plant_us / all_math_us: likewise for all three predictions
        (predict_jumps: eqs. 5-6, 12, 20-23).
    """
    q = np.asarray(q, float)
    v = np.zeros(impact_model.plant.num_velocities())
    velocity_W = np.asarray(velocity_W, float)

    def crb(k):
        W = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
        return predict_task_space(k.J, W, normal_impulse(W, normal_W, velocity_W, restitution))

    def all_three(k):
        W = inverse_inertia_crb(k.mass, k.com_W, k.inertia_com_W, k.contact_point_W)
        return predict_jumps(k.M, k.J, W, normal_W, velocity_W, restitution)

    kinematics = impact_model.Calc(q, v)
    return {
        "crb_with_plant_us": median_us(lambda: crb(impact_model.Calc(q, v)), repeats),
        "crb_math_us": median_us(lambda: crb(kinematics), repeats),
        "all_with_plant_us": median_us(lambda: all_three(impact_model.Calc(q, v)), repeats),
        "all_math_us": median_us(lambda: all_three(kinematics), repeats),
        "plant_evaluation_us": median_us(lambda: impact_model.Calc(q, v), repeats),
    }
