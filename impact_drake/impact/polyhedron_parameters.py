"""PolyhedronParameters: the seven parameters of the impulse polyhedron and
its projections (the QP paper Sec. 4, eqs. 7-14), validated once."""

from dataclasses import dataclass
from typing import Tuple

from .inverse_inertia import as_positive_scalar
from .polyhedron import (
    APPROXIMATIONS, DEFAULT_IMPACT_DURATION, DEFAULT_PEAK_FACTOR, DEFAULT_RESTITUTION,
    _num_generators, _restitution)

INVERSE_INERTIAS = ("crb", "gm")

#: More generators than this buy nothing visible (the outer/inner cones differ
#: by 1 - cos(pi / N) < 1e-3 at N = 64) and cost O(N) per QP tick.
MAX_GENERATORS = 64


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

    Construction validates every field (ValueError naming it), so whoever
    holds one can use it without checking again.
    """
    friction: float
    restitution: Tuple[float, float] = DEFAULT_RESTITUTION
    num_generators: int = 8
    approximation: str = "outer"
    inverse_inertia: str = "crb"
    peak_factor: float = DEFAULT_PEAK_FACTOR
    impact_duration: float = DEFAULT_IMPACT_DURATION

    def __post_init__(self):
        set_field = object.__setattr__
        set_field(self, "friction", as_positive_scalar(self.friction, "friction"))
        set_field(self, "restitution", _restitution(self.restitution))
        set_field(self, "num_generators", _num_generators(self.num_generators))
        if self.num_generators > MAX_GENERATORS:
            raise ValueError(f"num_generators={self.num_generators} must be <= "
                             f"{MAX_GENERATORS}")
        if self.approximation not in APPROXIMATIONS:
            raise ValueError(f"approximation={self.approximation!r} must be one of "
                             f"{APPROXIMATIONS}")
        if self.inverse_inertia not in INVERSE_INERTIAS:
            raise ValueError(f"inverse_inertia={self.inverse_inertia!r} must be one of "
                             f"{INVERSE_INERTIAS}")
        set_field(self, "peak_factor", as_positive_scalar(self.peak_factor, "peak_factor"))
        set_field(self, "impact_duration",
                  as_positive_scalar(self.impact_duration, "impact_duration"))

    @property
    def peak_force_per_impulse(self) -> float:
        """a / dt (1/s), the scalar of eq. 14's impulse-to-force map."""
        return self.peak_factor / self.impact_duration
