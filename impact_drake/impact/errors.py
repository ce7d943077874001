"""ImpactValueError: the impact math's expected failure, which the command line reports."""

from impact_drake.errors import ImpactDrakeError


class ImpactValueError(ImpactDrakeError):
    """A value the impact math cannot take: not finite, zero where a direction
    is needed, not positive definite, outside its range, or a result that
    overflows; the message names it. Its subclasses are the states without an
    answer: no impact ahead (SeparatingVelocityError), a singular contact
    Jacobian (SingularConfigurationError), no bounded impulse set
    (ImpactSetError), a bad PolyhedronParameters field.

    A wrong shape or type stays a ValueError: only code passes arrays, so that
    is a caller's bug and keeps its traceback."""
