"""The floating-base G1 stands on the compliant floor for 2 s under the
joint PD (SAP, 1 ms step) with the nominal model's static feed-forward, and
falls without them."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from impact_drake.humanoid.diagram import MakeStandingDiagram

#: Bounds of "standing" (our choice): the pelvis within 2 cm of its initial
#: height and tilted less than 3 degrees from upright, at every 10 ms sample.
HEIGHT_BOUND = 0.02
TILT_BOUND = np.radians(3.0)


def _pelvis_track(built, duration):
    simulator = Simulator(built.diagram)
    built.SetInitialState(simulator.get_mutable_context())
    simulator.Initialize()
    heights, tilts = [], []
    for t in np.arange(0.01, duration + 1e-9, 0.01):
        simulator.AdvanceTo(t)
        X = built.PelvisPose(simulator.get_context())
        heights.append(X.translation()[2])
        tilts.append(np.arccos(np.clip(X.rotation().matrix()[2, 2], -1.0, 1.0)))
    return np.array(heights), np.array(tilts)


@pytest.mark.slow
def test_the_g1_stands_for_two_seconds_and_falls_without_its_controller():
    built = MakeStandingDiagram()
    heights, tilts = _pelvis_track(built, 2.0)
    z0 = built.q0[6]
    assert np.abs(heights - z0).max() < HEIGHT_BOUND
    assert tilts.max() < TILT_BOUND
    limp = MakeStandingDiagram(stiffness=0.0, damping=0.0, feedforward=False)
    heights, tilts = _pelvis_track(limp, 1.0)
    assert np.abs(heights - z0).max() > HEIGHT_BOUND and tilts.max() > TILT_BOUND
