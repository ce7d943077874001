"""Where the project's files live."""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
MODELS_DIR = REPO_ROOT / "models"
DIAGRAMS_DIR = REPO_ROOT / "diagrams"
PACKAGE_XML = MODELS_DIR / "package.xml"
PACKAGE_NAME = "impact_drake_models"
DEFAULT_SCENARIO = DIAGRAMS_DIR / "experiment1.yaml"
"""The scenario `make run` runs: Panda Experiment 1 in the vertical-wall scene."""
IMPACT_STATE_SCENARIO = DIAGRAMS_DIR / "experiment1_plate.yaml"
"""The scenario `predict` and `polyhedron` evaluate by default: the tool-down
plate (normal +z), the jump paper's setting."""
