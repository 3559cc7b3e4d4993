"""What the networks see of a parameter combination: the unit-box inputs, with the frictions
and the Bond number on a log scale ('log') or as they are ('linear').

Without torch, so that the reference-scale posterior's emulators (`demcal.posterior.emulator`)
use the same map as the nets while `demcal posterior`, `demcal design` and `demcal report`
never load torch (`.importlinter`, tests/test_layers.py).
"""

from __future__ import annotations

import numpy as np

#: Offset c of the 'log' inputs (unit box): the map is nearly log u above 0.1, linear below 0.01.
LOG_OFFSET = 0.01


def input_features(x_unit: np.ndarray, inputs: str) -> np.ndarray:
    """What the nets see of unit-box inputs (n, 4): 'linear' the unit values; 'log' keeps e
    and maps mu_s, mu_r and Bo by (log(u + c) - log c) / (log(1 + c) - log c), c = LOG_OFFSET,
    onto [0, 1]."""
    x = np.asarray(x_unit, dtype=np.float64)
    if inputs == "log":
        x = x.copy()
        x[:, 1:] = (np.log(np.clip(x[:, 1:], 0.0, None) + LOG_OFFSET) - np.log(LOG_OFFSET)) / (
            np.log(1.0 + LOG_OFFSET) - np.log(LOG_OFFSET)
        )
    return x.astype(np.float32)
