"""The numba DEM engine: contact laws (linear, hertz), walls, neighbour search, velocity Verlet.

Compiled kernels are cached by numba (`cache=True`) in a folder named after a hash of this
package's source (`demcal.fingerprint.source_hash("dem")`): numba's own check looks only at the
modification time of the file that defines a kernel, so a kernel that inlines a function of a
changed module would otherwise be served stale from the cache. The folder lies in
`$NUMBA_CACHE_DIR` if that is set, else in this package's `__pycache__` (or, where that is not
writable, in the user's cache folder); see `cache_dir()`. `warm_up()` compiles or loads every
serial kernel of a heap run, so that timings can leave JIT and cache loading out.

The kernels are compiled for one fixed CPU, x86-64-v3, unless $DEMCAL_ENGINE_TARGET says
otherwise (`demcal.fingerprint.TARGETS`; `_set_target`), and the cache folder is named after
that target too.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numba

from demcal.errors import DemcalError
from demcal.fingerprint import TARGET_VARIABLE, engine_target, llvm_cpu_name, source_hash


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


def _set_target() -> str:
    """Point numba's code generation at the requested CPU before any kernel is compiled; fail
    clearly on a CPU that cannot run it, or when numba was set up for another CPU already."""
    from llvmlite import binding

    target = engine_target()
    cpu = llvm_cpu_name(target)
    if target == "portable":
        features = binding.get_host_cpu_features()
        missing = [f for f in ("avx2", "fma") if not features.get(f, False)]
        if missing:
            raise DemcalError(
                f"{TARGET_VARIABLE}=portable needs an x86-64-v3 CPU (AVX2 + FMA); this one lacks "
                f"{', '.join(missing)}: set engine.target (or --engine-target) to host"
            )
    if target == "host":
        numba.config.CPU_NAME, numba.config.CPU_FEATURES = None, None
    else:
        numba.config.CPU_NAME, numba.config.CPU_FEATURES = cpu, ""
    from numba.core.registry import cpu_target

    # numba fixes the target machine when its code generator is first made: if other numba
    # code came first, the features it captured tell (a fixed CPU has none beyond its own).
    codegen = cpu_target.target_context.codegen()
    if codegen._tm_features != codegen._get_host_cpu_features():
        raise DemcalError(
            f"numba was set up for another CPU before demcal.dem was imported ({target} wanted): "
            f"import demcal.dem first, or set NUMBA_CPU_NAME={cpu} NUMBA_CPU_FEATURES=''"
        )
    return cpu


_CPU = _set_target()
_CACHE_DIR = numba_cache_dir(_cache_base(), f"{source_hash('dem')}-{_CPU}")


def cache_dir() -> str:
    """Where the engine's compiled kernels are cached (follows the engine's source)."""
    return _CACHE_DIR


# numba binds a kernel's cache folder when it is decorated: point numba.config.CACHE_DIR at the
# fingerprinted folder while the kernel modules are imported, then give other packages theirs.
_previous = numba.config.CACHE_DIR
numba.config.CACHE_DIR = _CACHE_DIR
try:
    from demcal.dem import contact, hertz, integrate, neighbours, pairs  # noqa: E402, F401
    from demcal.dem.model import ContactModel, HertzModel  # noqa: E402
    from demcal.dem.simulation import Energies, Simulation, StepOutcome, warm_up  # noqa: E402
    from demcal.dem.walls import Casing, Drum, Pedestal, Plane, Walls  # noqa: E402
finally:
    numba.config.CACHE_DIR = _previous

__all__ = [
    "Casing",
    "ContactModel",
    "Drum",
    "Energies",
    "HertzModel",
    "Pedestal",
    "Plane",
    "Simulation",
    "StepOutcome",
    "Walls",
    "cache_dir",
    "numba_cache_dir",
    "warm_up",
]
