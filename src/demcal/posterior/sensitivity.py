"""Sobol sensitivity indices of an observable's mean response over the prior box (SALib).

S1 (first order): the share of the response's variance over the box that one parameter explains
alone; ST (total): its share including every interaction. ST ~ 0 means the test does not respond
to the parameter at all, so no measurement of this test can identify it. Saltelli sampling with
N base points costs N (d + 2) evaluations of the (cheap) emulator mean.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample

from demcal.parameters import PARAMETERS

N_BASE = 1024


def sobol_indices(
    mean: Callable[[np.ndarray], np.ndarray],
    lo,
    hi,
    n_base: int = N_BASE,
    seed: int = 0,
    names=PARAMETERS,
    fixed: Mapping[int, float] | None = None,
) -> dict[str, dict[str, float]]:
    """{parameter: {S1, ST, S1_conf, ST_conf}} of `mean(theta (n, d))` over the box [lo, hi].

    `fixed` ({column: value}, the parameters a prior fixes) holds those columns at their
    values; their indices are not computed and read 0. The other parameters vary uniformly over
    their range whatever their prior: the indices say how much the test responds to a
    parameter over its range, not how much a prior lets it vary."""
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    fixed = dict(fixed or {})
    for j, value in fixed.items():
        lo[j] = hi[j] = value
    # SALib needs lo < hi; a pinned parameter gets a token width and so an index of 0
    bounds = np.column_stack([lo, np.where(hi > lo, hi, lo + 1e-12)])
    problem = {"num_vars": len(lo), "names": list(names), "bounds": bounds.tolist()}
    x = sobol_sample.sample(problem, n_base, calc_second_order=False, seed=seed)
    y = np.asarray(mean(x), dtype=float)
    if np.var(y) <= 1e-12 * max(1.0, np.mean(y) ** 2):  # a flat response responds to nothing
        return {n: {"S1": 0.0, "ST": 0.0, "S1_conf": 0.0, "ST_conf": 0.0} for n in names}
    # SALib seeds its bootstrap (the *_conf intervals) only for a truthy seed: 0 would leave
    # them to chance, so the seed is shifted by one
    result = sobol_analyze.analyze(problem, y, calc_second_order=False, seed=seed + 1)
    zero = {"S1": 0.0, "ST": 0.0, "S1_conf": 0.0, "ST_conf": 0.0}
    return {
        n: zero.copy()
        if j in fixed
        else {
            "S1": float(result["S1"][j]),
            "ST": float(result["ST"][j]),
            "S1_conf": float(result["S1_conf"][j]),
            "ST_conf": float(result["ST_conf"][j]),
        }
        for j, n in enumerate(names)
    }
