"""The one base class of the errors that the command line reports as bad input."""


class ImpactDrakeError(Exception):
    """An expected failure: bad input (a scenario, a flag, a benchmark) or a
    state the math has no answer for; the message says which.

    `impact-drake` prints these as `error: ...` and exits with code 2; any
    other exception is a bug and keeps its traceback. It is not a ValueError,
    so that no `except ValueError` can take a code bug for bad input.
    """
