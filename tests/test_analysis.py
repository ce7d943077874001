"""impact_drake.analysis.first_impact_interval on synthetic force signals
(measured_velocity_jump, the dq° window, is tested in tests/test_sweep.py)."""

import numpy as np
import pytest

from impact_drake.analysis import first_impact_interval

DT = 0.0005


def _triangle(times, start, duration, peak, direction):
    """A force pulse rising linearly to `peak` N at mid-contact and back to 0."""
    rise = np.clip(1.0 - np.abs(times - start - duration / 2) / (duration / 2), 0.0, None)
    return np.outer(direction, peak * rise)


def test_triangle_pulse_interval_impulse_and_peak():
    times = np.arange(0.0, 0.1, DT)
    direction = np.array([0.1, 0.0, 1.0])
    forces = _triangle(times, 0.02, 0.016, 80.0, direction)
    forces += _triangle(times, 0.06, 0.01, 40.0, direction)   # a second contact, ignored
    interval = first_impact_interval(times, forces, threshold=1.0)
    # The samples above 1 N: the pulse minus its two 1/80 ends.
    above = np.linalg.norm(forces[:, times < 0.05], axis=0) > 1.0
    assert interval.start == pytest.approx(times[np.flatnonzero(above)[0]])
    assert interval.end == pytest.approx(times[np.flatnonzero(above)[-1] + 1])
    # Integrated from the sample before contact: the whole triangle, exactly
    # (the trapezoidal rule is exact on a piecewise-linear signal).
    np.testing.assert_allclose(interval.impulse_W, 0.5 * 0.016 * 80.0 * direction, rtol=1e-9)
    assert interval.peak_force == pytest.approx(80.0 * np.linalg.norm(direction))
    # The 16 ms pulse starts on a sample at 0 N (not in contact) and ends on
    # one at 0 N (the interval's end): 16 ms less one sample period.
    assert interval.duration == pytest.approx(0.016 - DT)


def test_no_contact_and_contact_until_the_end():
    times = np.arange(0.0, 0.05, DT)
    assert first_impact_interval(times, np.zeros((3, times.size))) is None
    pressing = np.zeros((3, times.size))
    pressing[2, times >= 0.03] = 10.0
    interval = first_impact_interval(times, pressing)
    assert interval.start == pytest.approx(0.03) and interval.end == times[-1]
