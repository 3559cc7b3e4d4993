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
import os
import platform
from importlib.metadata import version
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent

#: The packages whose code decides what a heap run computes (engine, bulk-test layer, protocol).
ENGINE_PACKAGES = ("dem", "bulk", "heap", "materials")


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


#: The packages whose code decides what a drum run computes.
DRUM_PACKAGES = ("dem", "bulk", "materials", "drum")

#: Source fingerprint -> the older fingerprint of code that computes the same numbers. A pure
#: refactor of the engine or a test (code moved, renamed, reworded) changes the source but not
#: one bit of any result; listing it here keeps the older fingerprint, so every result stored
#: under it is still found in the run cache and the workflow's rerun triggers stay quiet. An
#: entry is added at the commit of the refactor, with the golden runs (tests/dem/test_golden.py)
#: as the evidence; any later edit of that code gives a fingerprint not listed here.
SAME_NUMBERS: dict[str, str] = {
    # the bulk-test layer split out of heap/ (golden heap and drum unchanged)
    "018def71bb1ab0d2": "e19e316abba14cab",  # heap: dem + bulk + heap + materials
    "3955742d6ffbc429": "f614a930f790ee7e",  # drum: dem + bulk + materials + drum
    # the hertz law beside the linear one, the law chosen per test (golden heap and drum
    # unchanged under the linear law; linear run keys pinned by tests/bulk)
    "ebd12c5a21f38657": "e19e316abba14cab",  # heap
    "36f9422d97649a26": "f614a930f790ee7e",  # drum
    # materials.config's ELASTIC_DEFAULTS made public for the export (a rename; dem/ unchanged)
    "6cba72a461279fb2": "e19e316abba14cab",  # heap
    "05e4c97a1fc8b3f8": "f614a930f790ee7e",  # drum
    # the results-table registry (each test's TABLE in its result.py), Young's modulus moved
    # from materials.config to bulk.contact, names and comments in dem/heap/drum/materials
    # (golden heap and drum unchanged bit for bit under every code-generation target)
    "a6cbd51e431dbcea": "e19e316abba14cab",  # heap
    "503b2a07538fef91": "f614a930f790ee7e",  # drum
    # the drum's surface measure beside its centre-of-mass angle: three result fields added
    # (aor_surface, aor_surface_std, aor_surface_reason; optional for readers, absent from the
    # runs stored before), every earlier field of the golden drum unchanged bit for bit; the
    # new settings aor_measure and surface_band key a run only when changed; dem/, bulk/,
    # materials/ and the heap hash unchanged
    "07f868ff597d563d": "ed832110e60f4996",  # drum
    # measurements from repeats (materials.measurements: value and uncertainty derived from
    # repeats or a mean / std / count; a value-form file loads to the same numbers): the golden
    # heap unchanged bit for bit under every code-generation target (14 passed)
    "40d05a9f768e570e": "e19e316abba14cab",  # heap
    # priors in the material file (materials.priors; Material.priors, parsed and checked by the
    # loader, never read by a heap or drum run: Material.physics() unchanged): the golden heap
    # and drum unchanged bit for bit under every code-generation target
    "625c5fd2e547fc63": "e19e316abba14cab",  # heap
    "202100a09d97507a": "ed832110e60f4996",  # drum
    # the lab drum (drum.build: lab; end walls that turn with the drum: every wall's rigid
    # rotation in columns 6-8 of its geometry row, the drum's read from there; the material's
    # optional wall_friction): the golden heap and drum unchanged bit for bit under every
    # code-generation target (tests/dem/test_golden.py: 14 passed)
    "5b715d8008084101": "e19e316abba14cab",  # heap
    "5543a98c64dbfc72": "ed832110e60f4996",  # drum
    # the comment on dem.simulation._BUILD_COST cites docs/benchmarks.md's current per-kernel
    # section (a comment only, the constant unchanged): the golden heap and drum unchanged bit
    # for bit under every code-generation target (tests/dem/test_golden.py: 14 passed)
    "bac7caea405ef784": "e19e316abba14cab",  # heap
    "66a48ebb0fe3d12c": "ed832110e60f4996",  # drum
    # per-phase cost in every result (phase_cost: particle-timesteps, list rebuilds, particles;
    # phase_engine_seconds), the heap's column_top and heap_top, and heap.fill_height (keyed
    # only when changed): every earlier field of the golden heap and drum unchanged bit for
    # bit under every code-generation target (tests/dem/test_golden.py: 14 passed; the golden
    # files gained the new deterministic fields)
    "f924c14534188d52": "e19e316abba14cab",  # heap
    "a552ffd5e7ba2f18": "ed832110e60f4996",  # drum
    # heap.target_scale (the scale the measurement belongs to) is a workflow key, not a
    # HeapConfig field (heap.config.WORKFLOW_KEYS): the golden heap unchanged bit for bit under
    # every code-generation target (tests/dem/test_golden.py: 14 passed)
    "50e8553136609abd": "e19e316abba14cab",  # heap
    # every heap and drum result records its CPU seconds (cpu_time, a wall-clock field beside
    # wall_time): the golden heap and drum unchanged bit for bit under every code-generation
    # target (tests/dem/test_golden.py: 14 passed)
    "6cc8f99318a09d09": "e19e316abba14cab",  # heap
    "dbaa4d4e36d85a33": "ed832110e60f4996",  # drum
    # every phase records its peak overlap / smaller radius (phase_cost.peak_overlap, from the
    # engine's StepOutcome.peak_overlap): every earlier field of the golden heap and drum
    # unchanged bit for bit under every code-generation target (tests/dem/test_golden.py: 14
    # passed; the golden files gained the new deterministic field)
    "8813cc02cfc8728f": "e19e316abba14cab",  # heap
    "ba9f5bb57f8c0f2e": "ed832110e60f4996",  # drum
    # the overlap threshold keyed as a constant and checked against a stored run's peak
    # (bulk.cache.fits_overlap_limit), the stop's reason reworded; the heap's default threshold
    # 0.75: the golden heap and drum unchanged bit for bit under every code-generation target
    # but for the golden heap's recorded threshold (tests/dem/test_golden.py: 14 passed)
    "51bb83f2e1f43c84": "e19e316abba14cab",  # heap
    "c2b76d4b0943a1e8": "ed832110e60f4996",  # drum
}


def engine_hash() -> str:
    """Fingerprint of everything that determines a heap run's numbers."""
    current = source_hash(*ENGINE_PACKAGES)
    return SAME_NUMBERS.get(current, current)


def drum_engine_hash() -> str:
    """Fingerprint of everything that determines a drum run's numbers."""
    current = source_hash(*DRUM_PACKAGES)
    return SAME_NUMBERS.get(current, current)


#: Where the engine's code-generation target is chosen (the CLI's --engine-target sets it).
TARGET_VARIABLE = "DEMCAL_ENGINE_TARGET"

#: Code-generation targets: `portable` compiles every kernel for x86-64-v3 (AVX2 + FMA), so a
#: run gives the same bits on every such CPU; `host` lets numba tune for the machine it runs on
#: (recorded in every result as `host:<cpu>` and keyed in the run cache, so results of different
#: nodes never mix). Any other value is taken as an LLVM CPU name (e.g. `x86-64`, `znver4`),
#: for tests that compile the same kernels for several targets.
TARGETS = {"portable": "x86-64-v3", "host": None}
DEFAULT_TARGET = "portable"


def engine_target() -> str:
    """The requested target: $DEMCAL_ENGINE_TARGET, else `portable`."""
    return os.environ.get(TARGET_VARIABLE) or DEFAULT_TARGET


def llvm_cpu_name(target: str | None = None) -> str:
    """The LLVM CPU name the kernels are compiled for under `target` (default: requested)."""
    target = target or engine_target()
    if target in TARGETS and TARGETS[target] is not None:
        return TARGETS[target]
    if target == "host":
        from llvmlite import binding

        return binding.get_host_cpu_name()
    return target


def codegen_target() -> str:
    """What the results record: `x86-64-v3` (portable), `host:<cpu>` or a named CPU."""
    target = engine_target()
    return f"host:{llvm_cpu_name(target)}" if target == "host" else llvm_cpu_name(target)


@functools.cache
def numerics() -> dict:
    """Everything besides demcal's own source that decides a run's bits: the code-generation
    target and the versions of the compiler stack, numpy / scipy, the C library and Python."""
    libc, libc_version = platform.libc_ver()
    return {
        "target": codegen_target(),
        **{name: version(name) for name in ("numba", "llvmlite", "numpy", "scipy")},
        # the measures' and the PSD's exp/log/atan come from the C library (`math`)
        "libc": f"{libc} {libc_version}".strip(),
        "python": platform.python_version(),
    }
