"""An analytic forward model in place of the DEM, and contract-valid AoR tables built from it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.tables import TABLE_COLUMNS, write_table

REPO = Path(__file__).resolve().parents[2]
MATERIAL = REPO / "config" / "materials" / "limestone.yaml"  # target 33 deg
TARGET = 33.0
RANGES = ParameterRanges((0.5, 1e-5, 1e-5, 1e-5), (1.0, 1.0, 1.0, 1.0))  # surrogate_ranges


def analytic_aor(params: np.ndarray) -> np.ndarray:
    """AoR = 20 + 10 mu_s + 15 mu_r + 5 Bo - 2 e (degrees); 33 deg is a 3-d surface in the box."""
    p = np.atleast_2d(np.asarray(params, dtype=float))
    return 20.0 + 10.0 * p[:, 1] + 15.0 * p[:, 2] + 5.0 * p[:, 3] - 2.0 * p[:, 0]


def analytic_unit(x_unit: np.ndarray) -> np.ndarray:
    """The analytic model as a surrogate over unit-scaled inputs."""
    return analytic_aor(RANGES.from_unit(x_unit))


def table_frame(
    params: np.ndarray, seeds=None, failed: tuple[int, ...] = (), aor: np.ndarray | None = None
) -> pd.DataFrame:
    """An AoR table (architecture.md columns) for the given parameter rows; `failed` rows are
    'unstable' with an empty AoR."""
    n = len(params)
    aor = analytic_aor(params) if aor is None else np.asarray(aor, dtype=float)
    frame = pd.DataFrame(params, columns=list(PARAMETERS))
    frame.insert(0, "run", np.arange(n))
    frame["seed"] = np.arange(n) + 1 if seeds is None else seeds
    frame["status"] = ["unstable" if i in failed else "ok" for i in range(n)]
    frame["reason"] = ["overlap > 0.5 d" if i in failed else "" for i in range(n)]
    values = np.where(np.isin(np.arange(n), failed), np.nan, aor)
    frame["aor"] = values
    frame["aor_first"] = values
    frame["aor_profile"] = values - 0.3
    frame["particles_inserted"] = 300
    frame["particles_kept"] = 250
    frame["sim_time"] = 0.2
    frame["wall_time"] = 2.0
    return frame.loc[:, list(TABLE_COLUMNS)]


def random_table(path: Path, n: int, seed: int, failed: tuple[int, ...] = ()) -> pd.DataFrame:
    """Write an AoR table of n uniform random points of the surrogate box."""
    unit = np.random.default_rng(seed).random((n, 4))
    frame = table_frame(RANGES.from_unit(unit), failed=failed)
    write_table(path, frame)
    return frame


class AnalyticModel:
    """A surrogate with a known mean (the analytic model), a known uncertainty and support:
    `std(x_unit)` gives the uncertainty, `support_unit` the fitted inputs."""

    def __init__(self, std=None, support_unit=None, offset: float = 0.0):
        self._std = std or (lambda x: np.zeros(len(x)))
        self.support_unit = (
            np.random.default_rng(0).random((400, 4)) if support_unit is None else support_unit
        )
        self.offset = offset

    def screen(self, x_unit):
        return analytic_unit(x_unit) + self.offset

    def predict_with_std(self, x_unit):
        return self.screen(x_unit), np.asarray(self._std(np.asarray(x_unit)), dtype=float)
