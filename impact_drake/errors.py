"""The one base class of the errors that the command line reports as bad input."""


class ImpactDrakeError(ValueError):
    """Bad input (a scenario, a flag, a benchmark); the message says which.

    `impact-drake` prints these as `error: ...` and exits with code 2; any
    other exception is a bug and keeps its traceback.
    """
