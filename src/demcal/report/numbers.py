"""How the report's documents round numbers: to significant digits (parameters, AoRs) or to two
decimals (degrees in tables), None for a missing or non-finite value."""

from __future__ import annotations

import numpy as np


def significant(x, digits: int = 4) -> float | None:
    """x rounded to `digits` significant digits, as a plain float (None stays None)."""
    if x is None or not np.isfinite(x):
        return None
    return float(f"{float(x):.{digits}g}")


def two_decimals(x) -> float | None:
    """x rounded to two decimals, as a plain float (None stays None)."""
    return None if x is None or not np.isfinite(x) else round(float(x), 2)
