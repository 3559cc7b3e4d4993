"""Training sets for the surrogates: AoR tables -> scaled inputs, AoR targets, seeded split.

Inputs are scaled to the unit box by the surrogate bounds, x_unit = (x - lower) / (upper - lower),
so every surrogate, grid and distance in this package lives in [0, 1]^4.
Rows whose status is not ``ok`` (or whose AoR is not finite) are excluded from regression;
they are counted and listed with their parameters so the report can say where failures lie.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS, ParameterRanges


def read_aor_table(path: str | Path, key: str = "tables") -> pd.DataFrame:
    """Read one AoR table CSV (checked by `demcal.calibrate.tables.read_table`)."""
    from demcal.calibrate.tables import read_table

    if not Path(path).is_file():
        raise ConfigError(path, key, str(path), "an existing AoR table CSV")
    return read_table(path)


def split_ok(table: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Split a table into usable rows (status ok, finite AoR) and excluded rows."""
    ok = (table["status"] == "ok") & np.isfinite(table["aor"].to_numpy(dtype=float))
    return table[ok].reset_index(drop=True), table[~ok].reset_index(drop=True)


def excluded_report(excluded: pd.DataFrame) -> dict:
    """Count of excluded rows, by status, and each row's parameters (where failures lie)."""
    rows = [
        {
            "source": str(r["source"]),
            "run": int(r["run"]),
            **{p: float(r[p]) for p in PARAMETERS},
            "status": str(r["status"]),
            "reason": str(r["reason"]),
        }
        for _, r in excluded.iterrows()
    ]
    by_status = {str(k): int(v) for k, v in excluded["status"].value_counts().items()}
    return {"count": len(rows), "by_status": by_status, "rows": rows}


@dataclass(frozen=True)
class Dataset:
    """A seeded train / held-out split in unit-scaled inputs (n, 4) and AoR in degrees (n,)."""

    x_train: np.ndarray
    y_train: np.ndarray
    x_test: np.ndarray
    y_test: np.ndarray
    ranges: ParameterRanges
    excluded: dict
    sources: tuple[str, ...]

    @property
    def n_used(self) -> int:
        return len(self.y_train) + len(self.y_test)


def split_arrays(x_unit: np.ndarray, y: np.ndarray, seed: int, test_fraction: float = 0.2):
    """Seeded random split; the held-out part has round(test_fraction * n) rows (at least 1)."""
    n = len(y)
    n_test = min(max(1, round(test_fraction * n)), n - 1)
    order = np.random.default_rng(seed).permutation(n)
    test, train = order[:n_test], order[n_test:]
    return x_unit[train], y[train], x_unit[test], y[test]


def load_dataset(
    tables: Sequence[str | Path], ranges: ParameterRanges, seed: int, test_fraction: float = 0.2
) -> Dataset:
    """Pool the AoR tables, drop failed rows, scale inputs and split 80/20 with `seed`."""
    frames = []
    for path in tables:
        frame = read_aor_table(path)
        frame["source"] = str(path)
        frames.append(frame)
    if not frames:
        raise ConfigError("<command line>", "tables", [], "at least one AoR table")
    pooled = pd.concat(frames, ignore_index=True)
    ok, excluded = split_ok(pooled)
    if len(ok) < 5:
        raise ConfigError(
            ", ".join(map(str, tables)),
            "tables",
            f"{len(ok)} ok rows",
            "at least 5 rows with status ok and a finite aor",
        )
    x_unit = ranges.to_unit(ok[list(PARAMETERS)].to_numpy(dtype=float))
    y = ok["aor"].to_numpy(dtype=float)
    x_train, y_train, x_test, y_test = split_arrays(x_unit, y, seed, test_fraction)
    return Dataset(
        x_train,
        y_train,
        x_test,
        y_test,
        ranges,
        excluded_report(excluded),
        tuple(str(t) for t in tables),
    )


def regression_metrics(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, float]:
    """MAE = mean |y - y_hat| and RMSE = sqrt(mean (y - y_hat)^2), in degrees."""
    err = np.asarray(y_pred, dtype=float) - np.asarray(y_true, dtype=float)
    return {"mae": float(np.mean(np.abs(err))), "rmse": float(np.sqrt(np.mean(err**2)))}
