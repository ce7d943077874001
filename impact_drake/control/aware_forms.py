"""The impact-aware forms of the QPs' aware block (QP paper eqs. 29-33), one
object per form, resolved once from the config (ResolveAwareForm): each gives
its impulse set's columns C per unit approach speed at a tick, its bounds'
offsets, its approach-speed cap and its vertex extremes for the predictions.

- RobustForm: eqs. 29-32 at every vertex of the polyhedron (eqs. 10-13);
- LambdaForm: the paper's one impulse K lambda that the QP chooses (eq. 33),
  the polyhedron's vertices only for the predictions;
- PredictedForm: at every impulse of the model's predicted set
  (impact/predicted_impulses.py);
- CalibratedForm: at the calibrated set's vertices B_P + s B_m
  (impact/calibrated_impulses.py), held to its max_speed.

ImpactAwareQp (single_arm.py) runs all four; DualArmImpactAwareQp
(dual_arm.py) the robust and predicted ones."""

import math

import numpy as np

from impact_drake.impact import aware_constraints as rows
from impact_drake.impact.polyhedron import vertex_coefficients
from impact_drake.impact_point import CalcPredictedImpulseSet
from impact_drake.scenario import ResolveCalibratedSet


class AwareForm:
    """What the forms share: the polyhedron's vertices as the set, bounds
    without offsets, the extremes over E = J_Delta C."""
    name = ""
    vertex = True           # eqs. 29-32 at every column of C (robust_form_rows)
    robust_kernel = False   # compiled.robust_aware_block builds these rows

    def __init__(self, max_speed: float = math.inf):
        #: The approach speed's cap at the impact (m/s; inf: none).
        self.max_speed = max_speed

    def columns(self, point, W, normal, parameters, K, K_norms=None) -> np.ndarray:
        """C (3 x m): the impulses per unit approach speed at `point` (an
        ImpactPointKinematics, W its inverse inertia); here the polyhedron's
        2N vertices (eqs. 10-12)."""
        return vertex_coefficients(W, normal, K, parameters.restitution, K_norms).T

    def bounds(self, J_Delta, lower, upper):
        """The rows' bounds (eqs. 29-32) moved by the set's constant part: none."""
        return lower, upper

    def extremes(self, E_dq, E_tau, J_Delta, v_next, speed):
        """(post-impact velocity bound, impulsive torque bound) per joint: the
        largest magnitudes over the set's impulses at approach speed `speed`
        (E = J_Delta C split into its velocity and torque rows)."""
        return (rows.vertex_extremes(v_next, E_dq, speed),
                rows.vertex_extremes(np.zeros(len(v_next)), E_tau, speed))


class RobustForm(AwareForm):
    """Eqs. 29-32 at the polyhedron's vertices, the rows that
    compiled.robust_aware_block also builds."""
    name = "robust"
    robust_kernel = True


class LambdaForm(AwareForm):
    """The paper's form: eq. 33's one impulse K lambda
    (single_arm_rows.lambda_block); the polyhedron's vertices bound the
    predictions."""
    name = "lambda"
    vertex = False


class PredictedForm(AwareForm):
    """Eqs. 29-32 at every impulse of the model's predicted set."""
    name = "predicted"

    def columns(self, point, W, normal, parameters, K, K_norms=None) -> np.ndarray:
        """C (3 x m): the predicted set's impulses per unit approach speed
        (impact_point.CalcPredictedImpulseSet, reusing W)."""
        return CalcPredictedImpulseSet(point, normal, parameters, W).T


class CalibratedForm(AwareForm):
    """Eqs. 29-32 at the calibrated set's vertices, offset box B_P plus s
    times the slope box B_m: the rows on B_m's vertices, the bounds moved by
    B_P's extremes; the approach speed held to the set's max_speed."""
    name = "calibrated"

    def __init__(self, calibrated, max_speed: float = math.inf):
        super().__init__(min(max_speed, calibrated.max_speed))
        self.calibrated = calibrated
        self._C = calibrated.per_speed_vertices().T
        self._offsets = calibrated.offset_vertices().T

    def columns(self, point, W, normal, parameters, K, K_norms=None) -> np.ndarray:
        """C (3 x 8): the slope box's vertices, the same at every tick."""
        return self._C

    def bounds(self, J_Delta, lower, upper):
        """The bounds less the offset box's extremes J_Delta B_P."""
        offsets = J_Delta @ self._offsets
        return lower - offsets.min(axis=1), upper - offsets.max(axis=1)

    def extremes(self, E_dq, E_tau, J_Delta, v_next, speed):
        """As AwareForm.extremes over the set's vertices at `speed` itself."""
        n = len(v_next)
        E = J_Delta[:2 * n] @ self.calibrated.vertices_at(speed).T
        return (rows.vertex_extremes(v_next, E[:n], 1.0),
                rows.vertex_extremes(np.zeros(n), E[n:], 1.0))


def ResolveAwareForm(name: str, calibrated_set=None, max_approach_speed=None) -> AwareForm:
    """The form object of form `name` (scenario.controller_form's, or the dual
    arm's `form`): the calibrated form on `calibrated_set`
    (CalibratedSetConfig, scenario.ResolveCalibratedSet), a vertex form's
    approach speed held to `max_approach_speed` (None: no cap)."""
    cap = math.inf if max_approach_speed is None else float(max_approach_speed)
    if name == CalibratedForm.name:
        return CalibratedForm(ResolveCalibratedSet(calibrated_set), cap)
    form = {form.name: form for form in (RobustForm, LambdaForm, PredictedForm)}[name]
    return form(cap if form.vertex else math.inf)
