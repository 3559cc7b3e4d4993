"""The numba DEM engine: contact law, analytic walls, neighbour search, velocity Verlet.

Compiled kernels are cached by numba (`cache=True`) in a folder named after a hash of this
package's source (`demcal.fingerprint.source_hash("dem")`): numba's own check looks only at the
modification time of the file that defines a kernel, so a kernel that inlines a function of a
changed module would otherwise be served stale from the cache. The folder lies in
`$NUMBA_CACHE_DIR` if that is set, else in this package's `__pycache__` (or, where that is not
writable, in the user's cache folder); see `cache_dir()`. `warm_up()` compiles or loads every
serial kernel of a heap run, so that timings can leave JIT and cache loading out.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numba

from demcal.fingerprint import source_hash


def numba_cache_dir(base: str | os.PathLike, fingerprint: str) -> str:
    """The cache folder of the engine's kernels for a source fingerprint under `base`."""
    return str(Path(base) / f"demcal-dem-{fingerprint}")


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return False
    return True


def _cache_base() -> Path:
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return Path(user)
    local = Path(__file__).resolve().parent / "__pycache__"
    if _writable(local):
        return local
    xdg = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(xdg) / "demcal"


_CACHE_DIR = numba_cache_dir(_cache_base(), source_hash("dem"))


def cache_dir() -> str:
    """Where the engine's compiled kernels are cached (follows the engine's source)."""
    return _CACHE_DIR


# numba binds a kernel's cache folder when it is decorated: point numba.config.CACHE_DIR at the
# fingerprinted folder while the kernel modules are imported, then give other packages theirs.
_previous = numba.config.CACHE_DIR
numba.config.CACHE_DIR = _CACHE_DIR
try:
    from demcal.dem import contact, integrate, neighbours, pairs  # noqa: E402, F401
    from demcal.dem.model import ContactModel  # noqa: E402
    from demcal.dem.simulation import Energies, Simulation, StepOutcome, warm_up  # noqa: E402
    from demcal.dem.walls import Casing, Drum, Pedestal, Plane, Walls  # noqa: E402
finally:
    numba.config.CACHE_DIR = _previous

__all__ = [
    "Casing",
    "ContactModel",
    "Drum",
    "Energies",
    "Pedestal",
    "Plane",
    "Simulation",
    "StepOutcome",
    "Walls",
    "cache_dir",
    "numba_cache_dir",
    "warm_up",
]
