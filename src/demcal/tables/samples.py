"""The sample file (CSV) a table starts from: `run, <4 parameters>, seed`, one row per run."""

from __future__ import annotations

import os

import numpy as np
import pandas as pd

from demcal.bulk.samples import SAMPLE_COLUMNS
from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS

__all__ = ["SAMPLE_COLUMNS", "read_sample_file"]


def read_sample_file(path: str | os.PathLike) -> pd.DataFrame:
    """Read and check a sample file: exact columns, run = 0..N-1, finite parameters, int seeds."""
    try:
        frame = pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ConfigError(path, "<file>", type(exc).__name__, "a readable sample CSV") from exc
    if tuple(frame.columns) != SAMPLE_COLUMNS:
        raise ConfigError(path, "columns", list(frame.columns), f"exactly {list(SAMPLE_COLUMNS)}")
    if len(frame) == 0:
        raise ConfigError(path, "rows", 0, "at least one sample row")
    for column in ("run", "seed"):
        if not pd.api.types.is_integer_dtype(frame[column]):
            raise ConfigError(path, column, frame[column].tolist()[:5], "integers")
    if not np.array_equal(frame["run"].to_numpy(), np.arange(len(frame))):
        raise ConfigError(path, "run", frame["run"].tolist()[:5], "0, 1, ..., N-1 in file order")
    for name in PARAMETERS:
        column = pd.to_numeric(frame[name], errors="coerce").to_numpy(dtype=float)
        if not np.all(np.isfinite(column)):
            bad = frame[name][~np.isfinite(column)].tolist()[0]
            raise ConfigError(path, name, bad, "finite numbers")
        frame[name] = column
    return frame
