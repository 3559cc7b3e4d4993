"""Training sets for the surrogates: AoR tables -> scaled inputs, AoR targets, seeded splits.

Inputs are scaled to the unit box by the surrogate bounds, x_unit = (x - lower) / (upper - lower),
so every surrogate, grid and distance in this package lives in [0, 1]^4.
Rows whose status is not ``ok`` (or whose AoR is not finite) are excluded from regression;
they are counted and listed with their parameters so the report can say where failures lie.
One model learns one observable (`observable`: heap_aor, the default, or drum_aor in a two-test
study): its value and status columns are `demcal.tables.OBSERVABLE_COLUMNS`, so a
drum model trains on the rows whose drum run finished ok, whatever their heap run did.

Two kinds of tables are pooled:

- *splittable* tables (the training design, GrainLearning runs): their ok rows are split with
  one seeded permutation into train / validation / test parts (default 70 / 15 / 15 %). The
  validation part picks the model (NN architectures, RF hyperparameters); the test part is
  touched only for the reported error.
- *train-only* tables (active-learning rows: earlier validation runs): always in the training
  part, never held out, because they sit exactly where the previous model was wrong or right
  about the target and are what the next model must learn from.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.tables import OBSERVABLE_COLUMNS, observable_matrix

#: The fewest usable rows of a training set, and the fewest in the training part.
MIN_ROWS = 5


def read_aor_table(path: str | Path, key: str = "--tables") -> pd.DataFrame:
    """Read one AoR table CSV (checked by `demcal.tables.read_table`)."""
    from demcal.tables import read_table

    if not Path(path).is_file():
        raise ConfigError(path, key, str(path), "an existing AoR table CSV")
    return read_table(path)


def ok_mask(table: pd.DataFrame, observable: str = "heap_aor") -> np.ndarray:
    """Rows usable for regression of `observable`: its test's status ok and a finite value."""
    return np.isfinite(observable_matrix(table, [observable])[:, 0])


def split_ok(
    table: pd.DataFrame, observable: str = "heap_aor"
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Split a table into usable rows (status ok, finite value) and excluded rows."""
    ok = ok_mask(table, observable)
    return table[ok].reset_index(drop=True), table[~ok].reset_index(drop=True)


def excluded_report(excluded: pd.DataFrame, observable: str = "heap_aor") -> dict:
    """Count of excluded rows, by status, and each row's parameters (where failures lie)."""
    status = OBSERVABLE_COLUMNS[observable][1]
    reason = status.replace("status", "reason")
    rows = [
        {
            "source": str(row["source"]),
            "run": int(row["run"]),
            **{p: float(row[p]) for p in PARAMETERS},
            "status": str(row[status]),
            "reason": str(row[reason]),
        }
        for _, row in excluded.iterrows()
    ]
    by_status = {str(name): int(count) for name, count in excluded[status].value_counts().items()}
    return {"count": len(rows), "by_status": by_status, "rows": rows}


@dataclass(frozen=True)
class Dataset:
    """Unit-scaled inputs (n, 4) and AoR in degrees (n,) of the three parts of a training set.

    `sources` says which table contributed how many rows to which part; `observable` is the
    AoR the y arrays hold.
    """

    x_train: np.ndarray
    y_train: np.ndarray
    x_val: np.ndarray
    y_val: np.ndarray
    x_test: np.ndarray
    y_test: np.ndarray
    ranges: ParameterRanges
    excluded: dict
    sources: tuple[dict, ...] = ()
    observable: str = "heap_aor"

    @property
    def n_used(self) -> int:
        return len(self.y_train) + len(self.y_val) + len(self.y_test)

    def summary(self) -> dict:
        """The row counts of the metrics JSON (`heldout_rows` is the test part)."""
        return {
            "observable": self.observable,
            "training_rows": len(self.y_train),
            "validation_rows": len(self.y_val),
            "test_rows": len(self.y_test),
            "heldout_rows": len(self.y_test),
            "rows_used": self.n_used,
            "excluded": self.excluded,
            "sources": list(self.sources),
            "tables": [s["table"] for s in self.sources],
        }


def split_counts(n: int, validation_fraction: float, test_fraction: float) -> tuple[int, int]:
    """(validation rows, test rows) of n splittable rows: round(fraction * n), at least 1 each
    when the fraction is > 0 and n allows it."""
    n_val = max(1, round(validation_fraction * n)) if validation_fraction > 0 and n >= 3 else 0
    n_test = max(1, round(test_fraction * n)) if test_fraction > 0 and n >= 3 else 0
    while n_val + n_test > n - 1 and (n_val or n_test):  # leave one row to train on
        if n_test >= n_val:
            n_test -= 1
        else:
            n_val -= 1
    return n_val, n_test


def split_arrays(
    x_unit: np.ndarray,
    y: np.ndarray,
    seed: int,
    validation_fraction: float = 0.15,
    test_fraction: float = 0.15,
) -> tuple[np.ndarray, ...]:
    """Seeded random split into (x_train, y_train, x_val, y_val, x_test, y_test)."""
    n_val, n_test = split_counts(len(y), validation_fraction, test_fraction)
    order = np.random.default_rng(seed).permutation(len(y))
    test, val, train = order[:n_test], order[n_test : n_test + n_val], order[n_test + n_val :]
    return x_unit[train], y[train], x_unit[val], y[val], x_unit[test], y[test]


def _pool(paths: Sequence[str | Path], key: str, observable: str) -> list[pd.DataFrame]:
    frames = []
    for path in paths:
        frame = read_aor_table(path, key)
        observable_matrix(frame, [observable], path)  # the table holds that test's runs
        frame["source"] = str(path)
        frames.append(frame)
    return frames


def _source_counts(role: str, paths: Sequence[str | Path], ok: pd.DataFrame) -> list[dict]:
    """Rows each table gave to each part (a table named twice is counted for each mention)."""
    rows = []
    for path, frame in zip(paths, [ok[ok["source"] == str(p)] for p in paths], strict=True):
        counts = frame["part"].value_counts()
        rows.append(
            {
                "table": str(path),
                "role": role,
                "ok": len(frame),
                **{p: int(counts.get(p, 0)) for p in ("train", "validation", "test")},
            }
        )
    return rows


def load_dataset(
    tables: Sequence[str | Path],
    ranges: ParameterRanges,
    seed: int,
    *,
    train_only_tables: Sequence[str | Path] = (),
    validation_fraction: float = 0.15,
    test_fraction: float = 0.15,
    observable: str = "heap_aor",
) -> Dataset:
    """Pool the AoR tables, drop failed rows, scale inputs and split (see the module docstring).

    The split depends only on the ok rows of `tables` (in order) and `seed`: adding train-only
    tables never moves a row between validation and test.
    """
    if not tables:
        raise ConfigError("<command line>", "--tables", [], "at least one AoR table")
    split_frames = _pool(tables, "--tables", observable)
    only_frames = _pool(train_only_tables, "--train-only-tables", observable)
    splittable = pd.concat(split_frames, ignore_index=True)
    only = pd.concat(only_frames, ignore_index=True) if only_frames else splittable.iloc[:0].copy()
    ok_split, bad_split = split_ok(splittable, observable)
    ok_only, bad_only = split_ok(only, observable)
    n_val, n_test = split_counts(len(ok_split), validation_fraction, test_fraction)
    if len(ok_split) + len(ok_only) - n_val - n_test < MIN_ROWS:
        raise ConfigError(
            ", ".join(map(str, [*tables, *train_only_tables])),
            "--tables",
            f"{len(ok_split) + len(ok_only)} ok rows",
            f"at least {MIN_ROWS} rows with {observable} ok and finite in the training part",
        )
    order = np.random.default_rng(seed).permutation(len(ok_split))
    part = np.empty(len(ok_split), dtype=object)
    part[order[:n_test]] = "test"
    part[order[n_test : n_test + n_val]] = "validation"
    part[order[n_test + n_val :]] = "train"
    ok_split["part"] = part
    ok_only["part"] = "train"

    def arrays(frame: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
        return (
            ranges.to_unit(frame[list(PARAMETERS)].to_numpy(dtype=float)).reshape(-1, 4),
            frame[OBSERVABLE_COLUMNS[observable][0]].to_numpy(dtype=float),
        )

    # training part: splittable rows in permutation order, then the train-only rows
    train = pd.concat([ok_split.iloc[order[n_test + n_val :]], ok_only], ignore_index=True)
    x_train, y_train = arrays(train)
    x_val, y_val = arrays(ok_split.iloc[order[n_test : n_test + n_val]])
    x_test, y_test = arrays(ok_split.iloc[order[:n_test]])
    sources = _source_counts("split", tables, ok_split)
    sources += _source_counts("train_only", train_only_tables, ok_only)
    for source, frame in zip(sources, [*split_frames, *only_frames], strict=True):
        source["rows"] = len(frame)
    excluded = pd.concat([bad_split, bad_only], ignore_index=True)
    return Dataset(
        x_train,
        y_train,
        x_val,
        y_val,
        x_test,
        y_test,
        ranges,
        excluded_report(excluded, observable),
        tuple(sources),
        observable,
    )


def regression_metrics(y_true: np.ndarray, y_pred: np.ndarray) -> dict[str, float | None]:
    """MAE = mean |y - y_hat| and RMSE = sqrt(mean (y - y_hat)^2), in degrees (None if empty)."""
    error = np.asarray(y_pred, dtype=float) - np.asarray(y_true, dtype=float)
    if len(error) == 0:
        return {"mae": None, "rmse": None}
    return {"mae": float(np.mean(np.abs(error))), "rmse": float(np.sqrt(np.mean(error**2)))}
