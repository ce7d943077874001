"""The papers' impact mathematics in plain numpy: no Drake, no Context.

Every function takes arrays and returns arrays or small frozen dataclasses.
All vectors are in world coordinates unless a name says otherwise.
"""

import importlib.util

#: Whether impact_drake.impact.compiled (numba, the `fast` extra) can be imported.
COMPILED_KERNELS_AVAILABLE = importlib.util.find_spec("numba") is not None
