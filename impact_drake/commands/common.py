"""Helpers shared by the command modules."""

import json
from pathlib import Path

import numpy as np


class UsageError(ValueError):
    """Bad command-line input; the message says which."""


def write_json(path, data):
    """Writes `data` as indented JSON, creating the parent directory."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


def MakeMeshcat():
    """A Meshcat server on a free local port (offline: no CDN, no network)."""
    from pydrake.geometry import Meshcat, MeshcatParams
    return Meshcat(MeshcatParams(port=0))


def parse_vector(text, length, flag):
    """`text` ("x1,x2,...") as a finite float array of `length` entries.

    Raises UsageError naming `flag` and the value: wrong count, an entry that
    is not a number, or NaN / inf.
    """
    entries = [entry.strip() for entry in str(text).split(",")]
    if len(entries) != length:
        raise UsageError(f"{flag} needs {length} comma-separated numbers, "
                         f"got {len(entries)} in '{text}'")
    values = []
    for entry in entries:
        try:
            values.append(float(entry))
        except ValueError:
            raise UsageError(f"{flag} '{text}': '{entry}' is not a number") from None
    array = np.array(values)
    if not np.all(np.isfinite(array)):
        raise UsageError(f"{flag} '{text}' has a non-finite entry (NaN or inf)")
    return array


def add_impact_state_arguments(parser, default_scenario):
    """--scenario, --q, --velocity, --normal: the pre-impact state that the
    `predict` and `polyhedron` commands evaluate (world coordinates)."""
    parser.add_argument("--scenario", default=str(default_scenario),
                        help="scenario YAML (default: %(default)s)")
    parser.add_argument("--q", required=True, help="joint positions q1,...,q7 (rad)")
    parser.add_argument("--velocity", required=True,
                        help="tool-tip velocity just before impact vx,vy,vz (m/s)")
    parser.add_argument("--normal", help="contact normal nx,ny,nz, out of the wall toward "
                                         "the robot (default: the scenario wall's)")
