"""The papers' impact mathematics in plain numpy: no Drake, no Context.

Every function takes arrays and returns arrays or small frozen dataclasses.
All vectors are in world coordinates unless a name says otherwise.
"""

import importlib.util
import os
import sys
from pathlib import Path

#: The environment variable that tells this package's Dask workers that their
#: parent has already said why the numba kernels are off.
_NO_NUMBA_CACHE_SAID = "IMPACT_DRAKE_NO_NUMBA_CACHE_SAID"


def note_first_compile(module_file: str, seconds: int) -> None:
    """Says on stderr that the numba kernels of `module_file` are being
    compiled, about `seconds` s once, when numba's cache beside it holds none
    of them yet (a fresh checkout or install); later runs load the cache."""
    path = Path(module_file)
    if "NUMBA_CACHE_DIR" in os.environ:  # numba's cache is elsewhere
        return
    if not any((path.parent / "__pycache__").glob(f"{path.stem}.*.nbi")):
        print(f"Compiling the numba kernels of {path.name} once (about {seconds} s); "
              "later runs load them from numba's cache ...", file=sys.stderr, flush=True)


def _numba_can_cache_here() -> bool:
    """Whether numba is installed and finds a writable cache for the kernels
    of this directory (compiled.py, compiled_commands.py, compiled_multibody.py,
    compiled_dual_arm.py: their njit(cache=True) fails at import, "no locator
    available", without one). numba's own search decides: NUMBA_CACHE_DIR, this directory's
    __pycache__, then the user's cache directory (XDG_CACHE_HOME or
    ~/.cache). Without either, says once on stderr that the controllers run
    their numpy kernels, which compute the same ticks more slowly."""
    if importlib.util.find_spec("numba") is None:
        return False
    try:
        # deferred: numba takes 0.6 s to import, and only a controller's kernels need it
        from numba.core.caching import FunctionCache
        FunctionCache(note_first_compile)  # a function of this directory: the same locators
        return True
    except RuntimeError:  # numba's own: "no locator available"
        reason = ("numba finds no writable cache directory (NUMBA_CACHE_DIR, "
                  f"{Path(__file__).parent / '__pycache__'}, the user's cache directory)")
    except (ImportError, OSError) as error:  # a numba that does not import here
        reason = f"numba does not import ({error})"
    if os.environ.get(_NO_NUMBA_CACHE_SAID) != "1":
        print(f"warning: {reason}: the controllers run their numpy kernels (the same ticks, "
              "about 3x slower); set NUMBA_CACHE_DIR to a writable directory for the numba "
              "ones", file=sys.stderr, flush=True)
        os.environ[_NO_NUMBA_CACHE_SAID] = "1"  # this run's Dask workers inherit it
    return False


def compiled_kernels_available() -> bool:
    """Whether impact_drake.impact.compiled (numba, the `fast` extra) can be
    imported: _numba_can_cache_here, decided once a process (it imports
    numba: 0.6 s that a command without a controller does not spend)."""
    if "COMPILED_KERNELS_AVAILABLE" not in globals():
        globals()["COMPILED_KERNELS_AVAILABLE"] = _numba_can_cache_here()
    return globals()["COMPILED_KERNELS_AVAILABLE"]


def __getattr__(name):
    """COMPILED_KERNELS_AVAILABLE, compiled_kernels_available() when first read."""
    if name == "COMPILED_KERNELS_AVAILABLE":
        return compiled_kernels_available()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
