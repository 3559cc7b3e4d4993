"""The heap's scale law tan(AoR_f) = a + b / f (docs/heap_test.md, scale study): its fit over
seed means at several scales f, and the AoR it gives at another f or in the large-heap limit
f -> infinity, with a standard deviation carried from the seed errors of the means.

A lab's heap is hundreds of grains across, far larger than the reference scale f = 15, so the
AoR a combination gives there is the limit atan(a). Through two scales the law is exact and the
limit's error is the seed errors' alone; the law itself is checked against direct heaps up to
f = 30 in docs/heap_test.md ("Large heaps"), not beyond.

>>> law = fit_law([ScalePoint(8, 38.36, 0.3), ScalePoint(15, 32.95, 0.12)])
>>> round(law.predict(math.inf)[0], 1), round(law.b, 2)
(25.8, 2.46)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ScalePoint:
    """A seed mean of the primary AoR at scale f (degrees) and its standard error (degrees;
    None when unknown, e.g. one seed)."""

    f: float
    mean: float
    se: float | None


@dataclass(frozen=True)
class ScaleLaw:
    """tan(AoR_f) = a + b / f with the covariance of (a, b) (None when a point's error is
    unknown); `chi2_per_dof` is None through two points (an exact fit)."""

    a: float
    b: float
    cov: np.ndarray | None
    points: int
    chi2_per_dof: float | None

    def predict(self, f: float) -> tuple[float, float | None]:
        """(AoR at scale f in degrees, its standard deviation in degrees or None);
        f = math.inf gives the large-heap limit atan(a)."""
        x = np.array([1.0, 0.0 if math.isinf(f) else 1.0 / f])
        tan = float(x @ np.array([self.a, self.b]))
        aor = math.degrees(math.atan(tan))
        if self.cov is None:
            return aor, None
        sd_tan = math.sqrt(max(float(x @ self.cov @ x), 0.0))
        return aor, math.degrees(sd_tan / (1.0 + tan * tan))


def fit_law(points: Sequence[ScalePoint]) -> ScaleLaw:
    """Weighted least squares of tan(AoR) = a + b / f over points at >= 2 distinct scales,
    weights 1 / var(tan mean) from the standard errors. A point without one takes the median
    of the others' (all unknown: equal weights and no covariance). With more than two points
    the covariance is scaled by the reduced chi^2 when the scatter exceeds the seed errors."""
    f = np.array([p.f for p in points], dtype=float)
    if len(np.unique(f)) < 2:
        raise ValueError(f"the scale law needs points at two scales at least, got f = {f}")
    theta = np.radians([p.mean for p in points])
    known = [p.se for p in points if p.se is not None and p.se > 0]
    se = np.array(
        [p.se if p.se is not None and p.se > 0 else (np.median(known) if known else 1.0)
         for p in points]
    )  # fmt: skip
    se_tan = np.radians(se) / np.cos(theta) ** 2
    design = np.column_stack([np.ones_like(f), 1.0 / f])
    weights = 1.0 / se_tan**2
    normal = design.T @ (design * weights[:, None])
    coef = np.linalg.solve(normal, design.T @ (weights * np.tan(theta)))
    residual = np.tan(theta) - design @ coef
    dof = len(f) - 2
    chi2 = float(np.sum(weights * residual**2))
    cov = np.linalg.inv(normal) * (max(1.0, chi2 / dof) if dof > 0 else 1.0)
    return ScaleLaw(
        a=float(coef[0]),
        b=float(coef[1]),
        cov=cov if known else None,
        points=len(f),
        chi2_per_dof=chi2 / dof if dof > 0 else None,
    )


def seed_error(std: float | None, seeds: int | None) -> float | None:
    """The standard error of a seed mean: std / sqrt(seeds); None from one seed or no std."""
    if std is None or not seeds or seeds < 2:
        return None
    return float(std) / math.sqrt(int(seeds))
