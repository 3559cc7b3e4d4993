"""Samplers of the parameter box and the sample file (CSV) they are written to (read back,
checked, by `demcal.tables.samples.read_sample_file`).

All samplers first draw points u in the unit cube [0, 1]^d and then map them linearly onto the
configured box, theta = lower + u * (upper - lower) (``ParameterRanges.from_unit``).

>>> from demcal.parameters import ParameterRanges
>>> box = ParameterRanges((0.5, 0, 0, 0), (1, 1, 1, 1))
>>> draw_samples(box, "halton", 3)[0].tolist()   # unscrambled Halton starts at the lower corner
[0.5, 0.0, 0.0, 0.0]
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pandas as pd
from scipy.stats import qmc

from demcal.errors import ConfigError
from demcal.io import write_text_atomic
from demcal.parameters import PARAMETERS, ParameterRanges

#: Sampler names accepted by `draw_samples` (the regular grid is `regular_grid`).
METHODS = ("halton", "sobol", "lhs", "random")


def unit_samples(method: str, n: int, d: int, seed: int = 0, scramble: bool = False) -> np.ndarray:
    """n points of [0, 1]^d from one of METHODS, deterministic given (method, n, d, seed, scramble).

    - ``halton``: ``qmc.Halton(d, scramble=False)`` by default (the GrainLearning default; its
      first point is the origin); with ``scramble`` the seeded Owen-scrambled sequence.
    - ``sobol``: always scrambled with ``seed`` (the unscrambled sequence repeats coordinates and
      starts with a duplicate-prone origin; scipy recommends scrambling).
    - ``lhs``: ``qmc.LatinHypercube(d, seed)``; ``random``: ``numpy.random.default_rng(seed)``.
    """
    if method not in METHODS:
        raise ConfigError("<arguments>", "method", method, f"one of {', '.join(METHODS)}")
    if n < 1:
        raise ConfigError("<arguments>", "n", n, "an integer >= 1")
    if method == "halton":
        return qmc.Halton(d, scramble=scramble, seed=seed if scramble else None).random(n)
    if method == "sobol":
        with warnings.catch_warnings():
            # Balance is best for n = 2^m; other n are still valid low-discrepancy points.
            warnings.filterwarnings("ignore", message=".*balance properties of Sobol.*")
            return qmc.Sobol(d, scramble=True, seed=seed).random(n)
    if method == "lhs":
        return qmc.LatinHypercube(d, seed=seed).random(n)
    return np.random.default_rng(seed).random((n, d))


def draw_samples(
    ranges: ParameterRanges, method: str, n: int, seed: int = 0, scramble: bool = False
) -> np.ndarray:
    """n parameter combinations (n, 4) in the box `ranges`, columns in PARAMETERS order."""
    return ranges.from_unit(unit_samples(method, n, len(PARAMETERS), seed, scramble))


def regular_grid(ranges: ParameterRanges, n_per_parameter: int) -> np.ndarray:
    """Full tensor grid with n values per parameter including both bounds: (n^4, 4).

    The last parameter varies fastest (C order), e.g. 30 per parameter gives 810 000 rows.
    """
    if n_per_parameter < 1:
        raise ConfigError("<arguments>", "n_per_parameter", n_per_parameter, "an integer >= 1")
    axes = [
        np.linspace(lo, hi, n_per_parameter)
        for lo, hi in zip(ranges.lower, ranges.upper, strict=True)
    ]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def samples_frame(values: np.ndarray, packing_seed: int) -> pd.DataFrame:
    """The sample-file table: run = 0..N-1, the parameters, seed = packing_seed + run."""
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or values.shape[1] != len(PARAMETERS):
        raise ValueError(f"expected an (N, {len(PARAMETERS)}) array, got shape {values.shape}")
    run = np.arange(len(values), dtype=np.int64)
    frame = pd.DataFrame(values, columns=list(PARAMETERS))
    frame.insert(0, "run", run)
    frame["seed"] = np.int64(packing_seed) + run
    return frame


def write_sample_file(path: str | os.PathLike, values: np.ndarray, packing_seed: int) -> None:
    """Write the sample file atomically (floats with round-trip precision)."""
    write_text_atomic(path, samples_frame(values, packing_seed).to_csv(index=False))
