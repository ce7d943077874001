"""Helpers shared by the command modules."""

import json
from pathlib import Path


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
