"""The calibrated form's impulse set: fitted to the robot's own impacts, in the
loop that will use it (beyond the papers; the QP paper measures every impulse
with its force sensor, Sec. 6.1).

Pure numpy. World coordinates; `normal` n points out of the wall toward the
robot, the approach speed is s = -v_n^- > 0.

One calibration impact i gives its approach speed s_i (the contact speed from
the joint encoders on the controller's model) and its measured impulse
iota_i (the contact force sensor integrated over the whole force transient,
the impulse the safety verdict judges), written in the frame

  - n, the wall normal;
  - t, the mean tangential direction of the impulses (any tangent when they
    have none);
  - l = n x t.

The model: along each axis x of (n, t, l), the impulse is affine in the
approach speed, iota_x(s) = P_x + m_x s. The rigid-impact models of the
papers have P = 0 (iota = m_eff (1 + c_r) s, eq. 12); in a closed loop the
joint PD keeps pressing during the contact and the detection comes some
milliseconds into it, which adds an impulse that does not scale with s (the
impulse per unit speed then falls with speed, as measured in
docs/calibration.md).

The fit (`FitCalibratedSet`), by rules stated before any measurement:

  - least squares of iota_x on s over the k >= MIN_IMPACTS impacts (their
    speeds spanning MIN_SPEED_SPAN of the fastest at least), residual spread
    sigma_x = sqrt(sum r^2 / (k - 2));
  - extrapolation: the set holds up to max_speed = EXTRAPOLATION_FACTOR x the
    fastest calibration speed, on the fitted line; faster approaches are not
    allowed (aware_constraints.approach_speed_row);
  - margin: the offsets P_x +- (max(MARGIN_SIGMAS x the regression's
    prediction spread at max_speed, max |r_i|) + MARGIN_FLOOR |P_x|), the
    slopes m_x +- MARGIN_FLOOR |m_x|: the scatter measured, and a share of
    each component's own fit for what a few impacts cannot show. The
    prediction spread at s is
    sigma_x sqrt(1 + 1/k + (s - mean s)^2 / sum (s_i - mean s)^2); taken at
    max_speed it covers every s within max_speed - mean s of the mean (every
    s >= 0 for the calibrate command's speeds, impacts.py). So every
    calibration impulse is inside, and at every speed each component has
    at least MARGIN_FLOOR of its fit on either side.

The set at speed s is the Minkowski sum B_P + s B_m of the offset box B_P and
the slope box B_m. A linear map's largest value over it is its largest over
B_P's 8 vertices plus s times its largest over B_m's 8: the calibrated form
holds eqs. 29-30 at every impulse of the set by the predicted form's vertex
rows on B_m's vertices, with the bounds moved by B_P's extremes.

A measured impulse outside the set at its speed, or an approach faster than
max_speed, is a mismatch (`CalibratedSet.Mismatch`).
"""

from dataclasses import dataclass
import itertools

import numpy as np

from impact_drake.impact.errors import ImpactValueError
from impact_drake.impact.linalg import tangent_basis, unit_vector

#: The fewest impacts a fit takes: a line (two) and one more for its spread.
MIN_IMPACTS = 3
#: The least spread of the calibration speeds, as a fraction of the fastest:
#: closer speeds leave the slope to the scatter.
MIN_SPEED_SPAN = 0.2
#: Prediction standard deviations the offsets are widened by.
MARGIN_SIGMAS = 3.0
#: The least margin, as a fraction of each axis's fitted offset and slope.
MARGIN_FLOOR = 0.1
#: How far beyond its fastest calibration speed the set is held to apply.
EXTRAPOLATION_FACTOR = 1.5
#: Below this share of the mean normal impulse the impacts have no tangential
#: direction of their own (then t is tangent_basis(n)[0]).
TANGENTIAL_FLOOR = 1e-6
#: Relative tolerance of the mismatch test (round-off of a refit sample).
CONTAINS_TOLERANCE = 1e-9
#: The frame's axes, in the order of every interval list.
AXES = ("normal", "tangential", "lateral")


class CalibrationError(ImpactValueError):
    """Calibration impacts that cannot be fitted (fewer than MIN_IMPACTS,
    speeds too close, a non-finite or non-approaching one, an impulse that
    does not push the tool back)."""


def box_vertices(axes: np.ndarray, intervals: np.ndarray) -> np.ndarray:
    """The 8 vertices (8 x 3, world) of the box sum_x [lo_x, hi_x] axes_x
    (axes 3 x 3, rows n, t, l; intervals 3 x 2), ordered by n, t, l (lo
    before hi)."""
    return np.array([np.asarray(corner) @ axes for corner in itertools.product(*intervals)])


@dataclass(frozen=True)
class CalibratedSet:
    """The set of the module docstring: the frame (n, t), the offset
    intervals (3 x 2, N s) and the slope intervals (3 x 2, N s per m/s) along
    n, t, l, and max_speed (m/s)."""
    normal: np.ndarray
    tangent: np.ndarray
    offset: np.ndarray
    per_speed: np.ndarray
    max_speed: float

    @property
    def axes(self) -> np.ndarray:
        """Rows n, t, l."""
        return np.vstack([self.normal, self.tangent, np.cross(self.normal, self.tangent)])

    def offset_vertices(self) -> np.ndarray:
        """B_P's 8 vertices (8 x 3, N s, world)."""
        return box_vertices(self.axes, self.offset)

    def per_speed_vertices(self) -> np.ndarray:
        """B_m's 8 vertices (8 x 3, impulses per unit approach speed, world)."""
        return box_vertices(self.axes, self.per_speed)

    def vertices_at(self, speed: float) -> np.ndarray:
        """The vertices of B_P + speed B_m (64 x 3, N s, world): every sum of
        an offset vertex and speed times a slope vertex."""
        return (self.offset_vertices()[:, None, :]
                + speed * self.per_speed_vertices()[None, :, :]).reshape(-1, 3)

    def intervals_at(self, speed: float) -> np.ndarray:
        """The set's interval along n, t, l at approach speed `speed` (3 x 2)."""
        return self.offset + speed * self.per_speed

    def Mismatch(self, impulse_W: np.ndarray, speed: float) -> str | None:
        """Why the impact (measured impulse, approach speed) is outside the
        set, or None when it is inside."""
        if not (np.isfinite(speed) and speed > 0):
            return f"its approach speed {speed!r} m/s is not an approach"
        if speed > self.max_speed * (1.0 + CONTAINS_TOLERANCE):
            return (f"its approach speed {speed:.4g} m/s is above the set's "
                    f"{self.max_speed:.4g} m/s (the extrapolation rule's limit)")
        values = self.axes @ np.asarray(impulse_W, float)
        for name, value, (lo, hi) in zip(AXES, values, self.intervals_at(speed)):
            tol = CONTAINS_TOLERANCE * max(abs(lo), abs(hi), 1e-3)
            if not lo - tol <= value <= hi + tol:
                return (f"its {name} impulse {value:.4g} N s at {speed:.4g} m/s is outside "
                        f"the set's [{lo:.4g}, {hi:.4g}] N s")
        return None


@dataclass(frozen=True)
class AxisFit:
    """One axis's least-squares line iota_x = offset + slope s, its residual
    spread, the largest residual and the prediction spread at max_speed."""
    offset: float
    slope: float
    spread: float
    largest_residual: float
    prediction_spread: float


def fit_axis(speeds: np.ndarray, values: np.ndarray, max_speed: float) -> AxisFit:
    """The AxisFit of `values` over `speeds` (at least 3, not all equal)."""
    slope, offset = np.polyfit(speeds, values, 1)
    residuals = values - (offset + slope * speeds)
    k = len(speeds)
    spread = float(np.sqrt(residuals @ residuals / (k - 2)))
    centred = speeds - speeds.mean()
    leverage = 1.0 + 1.0 / k + (max_speed - speeds.mean())**2 / float(centred @ centred)
    return AxisFit(float(offset), float(slope), spread, float(np.abs(residuals).max()),
                   spread * float(np.sqrt(leverage)))


def _check_impacts(impulses: np.ndarray, speeds: np.ndarray) -> None:
    if impulses.shape != (len(speeds), 3):
        raise CalibrationError(f"needs one 3-D impulse per speed, got {impulses.shape} "
                               f"impulses for {len(speeds)} speeds")
    if not (np.all(np.isfinite(impulses)) and np.all(np.isfinite(speeds))
            and np.all(speeds > 0)):
        raise CalibrationError("every calibration impact needs a finite impulse and an "
                               f"approach speed > 0, got speeds {speeds.tolist()}")
    if len(speeds) < MIN_IMPACTS or np.ptp(speeds) < MIN_SPEED_SPAN * speeds.max():
        raise CalibrationError(
            f"the fit needs at least {MIN_IMPACTS} impacts (a line and its spread) whose "
            f"speeds span at least {MIN_SPEED_SPAN:.0%} of the fastest, got {speeds.tolist()}")


def calibration_frame(impulses: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The rows n, t, l of the module docstring's frame for `impulses` (k x 3)."""
    n = unit_vector(normal, "wall normal")
    mean_t = (impulses - np.outer(impulses @ n, n)).mean(axis=0)
    large = np.linalg.norm(mean_t) > TANGENTIAL_FLOOR * abs(float((impulses @ n).mean()))
    t = mean_t / np.linalg.norm(mean_t) if large else tangent_basis(n)[0]
    return np.vstack([n, t, np.cross(n, t)])


def FitCalibratedSet(impulses_W: np.ndarray, speeds: np.ndarray,
                     normal: np.ndarray) -> tuple[CalibratedSet, list]:
    """(the CalibratedSet of the impacts by the module docstring's rules,
    each axis's AxisFit) for impulses_W (k x 3) at `speeds` (k);
    CalibrationError for impacts that cannot be fitted."""
    impulses = np.atleast_2d(np.asarray(impulses_W, float))
    speeds = np.asarray(speeds, float).reshape(-1)
    _check_impacts(impulses, speeds)
    axes = calibration_frame(impulses, normal)
    if np.any(impulses @ axes[0] <= 0):
        raise CalibrationError(f"a measured impulse does not push the tool back "
                               f"(n . iota = {(impulses @ axes[0]).tolist()} N s)")
    max_speed = EXTRAPOLATION_FACTOR * float(speeds.max())
    fits = [fit_axis(speeds, impulses @ axis, max_speed) for axis in axes]
    offset, per_speed = np.empty((3, 2)), np.empty((3, 2))
    for x, fit in enumerate(fits):
        offset_margin = (max(MARGIN_SIGMAS * fit.prediction_spread, fit.largest_residual)
                         + MARGIN_FLOOR * abs(fit.offset))
        slope_margin = MARGIN_FLOOR * abs(fit.slope)
        offset[x] = fit.offset - offset_margin, fit.offset + offset_margin
        per_speed[x] = fit.slope - slope_margin, fit.slope + slope_margin
    calibrated = CalibratedSet(normal=axes[0], tangent=axes[1], offset=offset,
                               per_speed=per_speed, max_speed=max_speed)
    return calibrated, fits


def restitution_estimates(impulses_W: np.ndarray, compression_impulses_W: np.ndarray,
                          normal: np.ndarray) -> np.ndarray:
    """Poisson's restitution of each impact (eq. 12's c_r as measured): the
    normal impulse after compression over that up to it, (iota_n - P_c) / P_c."""
    n = np.asarray(normal, float)
    whole = np.atleast_2d(np.asarray(impulses_W, float)) @ n
    compression = np.atleast_2d(np.asarray(compression_impulses_W, float)) @ n
    return (whole - compression) / compression
