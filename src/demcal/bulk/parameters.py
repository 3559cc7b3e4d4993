"""Validation of the four calibrated contact parameters, the inputs of every bulk test."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS, PHYSICAL_LIMITS


def validate_parameters(
    parameters: dict, file: object = "<parameters>", key_name: Callable[[str], str] = str
) -> dict[str, float]:
    """Check the four contact parameters (e in [0, 1], the others >= 0); return them as floats."""
    if not isinstance(parameters, dict):
        raise ConfigError(file, "parameters", parameters, f"a mapping of {', '.join(PARAMETERS)}")
    for name in parameters:
        if name not in PARAMETERS:
            raise ConfigError(
                file, key_name(name), parameters[name], f"one of {', '.join(PARAMETERS)}"
            )
    out = {}
    for name in PARAMETERS:
        key = key_name(name)
        if name not in parameters:
            raise ConfigError(file, key, None, "a value (it is missing)")
        v = parameters[name]
        lo, hi = PHYSICAL_LIMITS[name]
        allowed = f"a number in [{lo}, {hi}]" if np.isfinite(hi) else f"a number >= {lo}"
        if (
            not isinstance(v, int | float)
            or isinstance(v, bool)
            or not np.isfinite(v)
            or not lo <= v <= hi
        ):
            raise ConfigError(file, key, v, allowed)
        out[name] = float(v)
    return out
