"""The primitive checks every scenario check is made of: a value for an error
message (describe_value, shorten) and a number, vector, per-joint list, choice
or range that must hold, each raising ScenarioError naming the key."""

import math

from impact_drake.scenario.schema import NUM_JOINTS, ScenarioError


def shorten(text, limit=60):
    """`text`, cut to `limit` characters with "..." when longer."""
    return text if len(text) <= limit else text[:limit - 3] + "..."


def describe_value(value, limit: int = 8) -> str:
    """`value` for an error message: plain numbers (never `np.float64(...)`,
    a huge integer in short scientific form), a list longer than `limit` as
    its first entries and "... (N entries)", any text cut to 80 characters."""
    if hasattr(value, "tolist"):  # a numpy array or scalar
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        entries = list(value)
        shown = ", ".join(describe_value(x) for x in entries[:limit])
        more = f", ... ({len(entries)} entries)" if len(entries) > limit else ""
        return f"[{shown}{more}]"
    if isinstance(value, float):
        return f"{value + 0.0:g}"  # + 0.0: no "-0"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**15:
        # Short scientific form, as a float would print (no 150-digit numbers).
        if abs(value) < 10**308:
            return f"{float(value):g}"
        return f"an integer of {len(str(abs(value)))} digits"
    return shorten(str(value), 80)


def require_vector(name, value, length):
    if len(value) != length:
        raise ScenarioError(f"'{name}' must have {length} entries, got {len(value)}: "
                            f"{describe_value(value)}")
    if not all(math.isfinite(float(x)) for x in value):
        raise ScenarioError(f"'{name}' must be finite, got {describe_value(value)}")


def require_number(name, value, minimum, inclusive=False):
    """`value` finite and > minimum (>= with `inclusive`); ScenarioError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"'{name}' must be a number, got {describe_value(value)}")
    if not (math.isfinite(value) and (value >= minimum if inclusive else value > minimum)):
        raise ScenarioError(f"'{name}' must be finite and {'>=' if inclusive else '>'} "
                            f"{minimum:g}, got {describe_value(value)}")


def require_joint_values(name, values, minimum, inclusive):
    """`values` empty, one entry (for every joint) or one per joint, each finite
    and > minimum (>= with `inclusive`); ScenarioError naming the key."""
    if len(values) not in (0, 1, NUM_JOINTS):
        raise ScenarioError(f"'{name}' must have 1 entry (every joint) or {NUM_JOINTS}, "
                            f"got {len(values)}: {describe_value(values)}")
    for index, value in enumerate(values):
        require_number(f"{name}[{index}]", value, minimum, inclusive)


def require_numbers(prefix, config, positive=(), nonnegative=(), finite=()):
    for name in positive:
        require_number(f"{prefix}.{name}", getattr(config, name), 0.0)
    for name in nonnegative:
        require_number(f"{prefix}.{name}", getattr(config, name), 0.0, inclusive=True)
    for name in finite:
        require_number(f"{prefix}.{name}", getattr(config, name), -math.inf)



def require_choice(name, value, choices):
    if value not in choices:
        raise ScenarioError(f"'{name}' must be one of {list(choices)}, got "
                            f"'{describe_value(value)}'")


def require_range(name, value, low, high, unit="s"):
    """`value` a finite number within [low, high]; ScenarioError naming it."""
    require_number(name, value, -math.inf)
    if not low <= value <= high:
        raise ScenarioError(f"'{name}' must be within [{low:g}, {high:g}]"
                            f"{' ' + unit if unit else ''}, got {describe_value(value)}")

