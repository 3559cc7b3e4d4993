"""Load either saved surrogate (NN ensemble or random forest) as one model object.

Both offer `screen(x)` (the cheap prediction a dense grid is evaluated with: the NN's best
member, the forest's mean), `predict_with_std(x)` (mean and uncertainty, evaluated on the kept
grid points only) and `support_unit` (the unit-box inputs the model was fitted on).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from demcal.errors import ConfigError
from demcal.parameters import ParameterRanges

KINDS = ("nn", "rf")


def support_distance(points: np.ndarray, support_unit: np.ndarray | None) -> np.ndarray:
    """Distance in the unit box of each point to the nearest of `support_unit` (inf when there
    is none)."""
    if support_unit is None or len(support_unit) == 0:
        return np.full(len(points), np.inf)
    distance, _ = cKDTree(np.asarray(support_unit, dtype=float)).query(points, k=1)
    return np.asarray(distance, dtype=float)


def load_surrogate(kind: str, path: str | Path, threads: int = 1):
    """(model, the bounds its inputs were scaled by, the saved metadata).

    `threads` parallelises the RF prediction; the NN always predicts on one thread.
    """
    path = Path(path)
    if kind not in KINDS:
        raise ConfigError("<command line>", "--kind", kind, " or ".join(KINDS))
    if not path.is_file():
        raise ConfigError(path, "--model", str(path), f"an existing {kind} model file")
    try:
        if kind == "nn":
            import torch

            from demcal.surrogate.nn import load_nn

            # one intra-op thread: for these tiny nets more threads only add contention
            # (2 threads make the grid 5x slower on a loaded 2-core machine)
            torch.set_num_threads(1)
            model, saved = load_nn(path)
        else:
            from demcal.surrogate.rf import load_rf

            model, saved = load_rf(path)
            model.set_threads(threads)
    except Exception as exc:  # any unreadable file is the user's input error here
        raise ConfigError(
            path,
            "--model",
            str(path),
            f"a model file written by train-{kind} ({type(exc).__name__}: {exc})",
        ) from exc
    ranges = ParameterRanges(tuple(saved["lower"]), tuple(saved["upper"]))
    return model, ranges, saved
