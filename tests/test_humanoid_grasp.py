"""The squeeze after the impacts (grasp.py): with it, each palm's normal
force moves from where the held position left it toward the squeeze force
and below the 45 N the wrist yaw's 5 N m holds at the pad; without it (a
squeeze force of 0, the palms only held where they were at detection) the
force stays above that cap. Negating the squeeze fails this test."""

import numpy as np
import pytest

from impact_drake.humanoid.grasp import GraspConfig
from impact_drake.humanoid.scenario import WRIST_YAW_SQUEEZE, HumanoidScenario
from impact_drake.humanoid.simulation import RunHumanoidSimulation
from impact_drake.humanoid.whole_body_qp import SIDES

SQUEEZE = 25.0
#: Detection near 0.49 s; the force is read over the 100 ms from 0.75 s.
WINDOW = (0.75, 0.85)


def _mean_normal_forces(squeeze_force: float) -> list:
    scenario = HumanoidScenario(duration=WINDOW[1], grasp=GraspConfig(
        squeeze_force=squeeze_force, lift_height=0.0))
    result = RunHumanoidSimulation(scenario, progress=False)
    built, forces = result.built, []
    for side in SIDES:
        log = built.loggers[f"{side}_force"].FindLog(result.root_context)
        f_n = -built.reference.direction[side] @ log.data()
        t = log.sample_times()
        forces.append(float(f_n[(t >= WINDOW[0]) & (t < WINDOW[1])].mean()))
    return forces


@pytest.mark.slow
def test_the_squeeze_regulates_the_palm_force_that_holding_alone_leaves_too_high():
    squeezed, held = _mean_normal_forces(SQUEEZE), _mean_normal_forces(0.0)
    assert all(f > WRIST_YAW_SQUEEZE for f in held)
    assert all(0.0 < f < WRIST_YAW_SQUEEZE for f in squeezed)
    assert np.all(np.abs(np.array(squeezed) - SQUEEZE) < np.abs(np.array(held) - SQUEEZE))
