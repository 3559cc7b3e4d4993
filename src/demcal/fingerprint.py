"""Fingerprints of demcal's own source, so that results and compiled kernels follow the code.

An editable install never changes `demcal.__version__`, and numba's `cache=True` checks only the
modification time of the file that defines a kernel, not of the modules whose functions it
inlines. A hash of the source files closes both gaps: the run cache keys on it, and the numba
cache directory is chosen by it.

>>> len(source_hash("dem")) == 16 and source_hash("dem") != source_hash("heap")
True
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent

#: The packages whose code decides what a heap run computes (engine, protocol, packing).
ENGINE_PACKAGES = ("dem", "heap", "materials")


@functools.cache
def source_hash(*packages: str) -> str:
    """First 16 hex digits of the sha256 over the .py files of the named subpackages of demcal
    (relative path and bytes of each, in sorted order)."""
    digest = hashlib.sha256()
    for package in packages:
        folder = PACKAGE_ROOT / package
        files = sorted(folder.rglob("*.py")) if folder.is_dir() else [folder.with_suffix(".py")]
        for path in files:
            digest.update(str(path.relative_to(PACKAGE_ROOT)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


#: The drum test: the heap's packages (engine, phase runner, insertion) and its own.
DRUM_PACKAGES = (*ENGINE_PACKAGES, "drum")


def engine_hash() -> str:
    """Fingerprint of everything that determines a heap run's numbers."""
    return source_hash(*ENGINE_PACKAGES)


def drum_engine_hash() -> str:
    """Fingerprint of everything that determines a drum run's numbers."""
    return source_hash(*DRUM_PACKAGES)
