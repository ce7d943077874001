"""The jump paper's published figures the sweep is compared with (Table I,
the stated error reduction and the measured state spread, Sec. V-VI)."""

import math

import numpy as np

PAPER_TABLE_I = {
    "crb": {"a": [0.0165, 0.0323, 0.0409, 0.0455, 0.0464],
            "c": [0.0313, 0.0293, 0.0334, 0.0509, 0.0642],
            "e": [0.0321, 0.0327, 0.0547, 0.0428, 0.0752]},
    "classical": {"a": [0.0653, 0.0863, 0.1109, 0.1417, 0.1799],
                  "c": [0.1020, 0.1509, 0.1871, 0.2887, 0.3672],
                  "e": [0.2231, 0.3149, 0.3726, 0.4382, 0.5748]},
    "gm": {"a": [0.0549, 0.0379, 0.0409, 0.0572, 0.0741],
           "c": [0.0689, 0.0840, 0.0817, 0.1378, 0.1459],
           "e": [0.0924, 0.1255, 0.1569, 0.1820, 0.2584]},
}
"""The jump paper's Table I (rad/s): model -> configuration -> the five
reference normal velocities 0.08, 0.10, 0.12, 0.15, 0.18 m/s."""
PAPER_VELOCITIES = [0.08, 0.10, 0.12, 0.15, 0.18]
PAPER_REDUCTION_PERCENT = 81.98
PAPER_STATE_STD = {"q": 0.000954, "v": 0.0042}

MODELS = ("crb", "classical", "gm")
"""Table I's models. 'classical' is eq. 6 with the normal component of
iota_c (the paper's Sec. VI); 'classical_full' keeps iota_c whole."""


def reduction_percent(classical: float, crb: float) -> float:
    """How much lower the CRB error is than the classical one, in percent."""
    return 100.0 * (1.0 - crb / classical)


def paper_value(model: str, configuration: str, velocity: float) -> float | None:
    """Table I's cell for `model`, `configuration` and reference `velocity`;
    None where the paper has none."""
    row = PAPER_TABLE_I[model].get(configuration)
    for v, value in zip(PAPER_VELOCITIES, row or []):
        if math.isclose(v, velocity):
            return value
    return None


def table_i_reduction_percent() -> float:
    """The CRB reduction over classical of Table I's cells (means over all)."""
    table = PAPER_TABLE_I
    return reduction_percent(
        float(np.mean([table["classical"][c] for c in table["classical"]])),
        float(np.mean([table["crb"][c] for c in table["crb"]])))
