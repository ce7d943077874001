"""PolyhedronParameters: the seven parameters of the impulse polyhedron and
its projections (the QP paper Sec. 4, eqs. 7-14), validated once."""

from dataclasses import dataclass
from typing import Tuple

from .errors import ImpactValueError
from .inverse_inertia import as_positive_scalar
from .polyhedron import (
    APPROXIMATIONS, DEFAULT_RESTITUTION, check_num_generators, check_restitution_bounds)
from .projections import DEFAULT_IMPACT_DURATION, DEFAULT_PEAK_FACTOR

INVERSE_INERTIAS = ("crb", "gm")

#: More generators than this buy nothing visible (the outer/inner cones differ
#: by 1 - cos(pi / N) < 1e-3 at N = 64) and cost O(N) per QP tick.
MAX_GENERATORS = 64


class PolyhedronParameterError(ImpactValueError):
    """A bad PolyhedronParameters field; `field` names it."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


def _at_most_max_generators(value):
    value = check_num_generators(value)
    if value > MAX_GENERATORS:
        raise ImpactValueError(f"num_generators={value} must be <= {MAX_GENERATORS}")
    return value


def _one_of(name, choices):
    def check(value: object) -> object:
        if value not in choices:
            raise ImpactValueError(f"{name}={value!r} must be one of {choices}")
        return value
    return check


def _positive(name):
    return lambda value: as_positive_scalar(value, name)


@dataclass(frozen=True)
class PolyhedronParameters:
    """What builds X_iota (eq. 12) and X_f (eq. 14), besides the state:

      friction: Coulomb's mu of the friction cone (eq. 7);
      restitution: (c_lo, c_hi), the planes of restitution (eqs. 10-11);
      num_generators: N_mu, the rays of the discretised cone (eq. 7);
      approximation: `outer` (the cone's circumscribed pyramid) or `inner`;
      inverse_inertia: `crb` (W_crb, the jump paper eq. 20) or `gm`
        (W_gm = J M^-1 J^T, eq. 22);
      peak_factor, impact_duration: a and dt of the peak force a iota / dt
        (eq. 14).

    Construction validates every field (PolyhedronParameterError naming it),
    so whoever holds one can use it without checking again.
    """
    friction: float
    restitution: Tuple[float, float] = DEFAULT_RESTITUTION
    num_generators: int = 8
    approximation: str = "outer"
    inverse_inertia: str = "crb"
    peak_factor: float = DEFAULT_PEAK_FACTOR
    impact_duration: float = DEFAULT_IMPACT_DURATION

    def __post_init__(self):
        for field, check in _CHECKS:
            try:
                object.__setattr__(self, field, check(getattr(self, field)))
            except (ImpactValueError, TypeError, ValueError) as error:  # float() of a string
                raise PolyhedronParameterError(field, str(error)) from None

    @property
    def peak_force_per_impulse(self) -> float:
        """a / dt (1/s), the scalar of eq. 14's impulse-to-force map."""
        return self.peak_factor / self.impact_duration


#: Each field's check, in field order; a check returns the normalised value.
_CHECKS = (("friction", _positive("friction")), ("restitution", check_restitution_bounds),
           ("num_generators", _at_most_max_generators),
           ("approximation", _one_of("approximation", APPROXIMATIONS)),
           ("inverse_inertia", _one_of("inverse_inertia", INVERSE_INERTIAS)),
           ("peak_factor", _positive("peak_factor")),
           ("impact_duration", _positive("impact_duration")))
