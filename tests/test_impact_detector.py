"""ImpactDetector: thresholds, latching, the torque rule on joints 5 and 6."""

import numpy as np
import pytest

from impact_drake.systems.impact_detector import ImpactDetector


def _step(detector, context, time, force=(0, 0, 0), tau=None, tau_ref=None):
    context.SetTime(time)
    detector.GetInputPort("contact_force_W").FixValue(context, np.asarray(force, float))
    detector.GetInputPort("joint_torque").FixValue(
        context, np.zeros(7) if tau is None else np.asarray(tau, float))
    detector.GetInputPort("reference_torque").FixValue(
        context, np.zeros(7) if tau_ref is None else np.asarray(tau_ref, float))
    update = detector.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update.get_vector().get_value())
    return (detector.GetOutputPort("impact_detected").Eval(context)[0],
            detector.GetOutputPort("impact_time").Eval(context)[0])


def test_force_rule_fires_above_threshold_and_latches():
    detector = ImpactDetector(7, rules=["force"], force_threshold=20.0)
    context = detector.CreateDefaultContext()
    assert _step(detector, context, 0.010, force=(0, 0, 19.9)) == (0.0, -1.0)
    assert _step(detector, context, 0.011, force=(0, 15.0, 15.0)) == (1.0, 0.011)
    # Latched: the time of the first detection stays, even with no force.
    assert _step(detector, context, 0.050) == (1.0, 0.011)


def test_torque_rule_sums_joints_5_and_6_only():
    detector = ImpactDetector(7, rules=["torque"], torque_threshold=2.5)
    context = detector.CreateDefaultContext()
    # Large errors on joints 1-4 and 7 do not count.
    tau = np.array([9.0, 9.0, 9.0, 9.0, 1.2, -1.2, 9.0])
    assert _step(detector, context, 0.001, tau=tau)[0] == 0.0
    assert detector.torque_error(context) == pytest.approx(2.4)
    tau[5] = -1.4
    assert _step(detector, context, 0.002, tau=tau) == (1.0, 0.002)


def test_reference_torque_is_subtracted():
    detector = ImpactDetector(7, rules=["torque"], torque_threshold=2.5)
    context = detector.CreateDefaultContext()
    tau = np.full(7, 5.0)
    assert _step(detector, context, 0.001, tau=tau, tau_ref=tau)[0] == 0.0


def test_force_only_detector_ignores_torques():
    detector = ImpactDetector(7, rules=["force"])
    context = detector.CreateDefaultContext()
    assert _step(detector, context, 0.001, tau=np.full(7, 100.0))[0] == 0.0


@pytest.mark.parametrize("kwargs, word", [
    ({"rules": []}, "rules"), ({"rules": ["sound"]}, "sound"),
    ({"torque_joints": (0, 6)}, "torque_joints")])
def test_bad_configuration_is_named(kwargs, word):
    with pytest.raises(ValueError, match=word):
        ImpactDetector(7, **kwargs)
