"""One row of a sample file (CSV: run, restitution, sliding_friction, rolling_friction,
bond_number, seed), read without pandas or scipy: every heap and drum job of the workflow reads
one row, and importing `demcal.calibrate.sampling` costs ~2.5 s per job. The rules are those of
`demcal.tables.samples.read_sample_file` (exact columns, run = 0..N-1 in file order, integer
seeds, finite parameters); tests/heap/test_heap_stage.py checks that both agree.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS

SAMPLE_COLUMNS = ("run", *PARAMETERS, "seed")


def _integer(text: str) -> int | None:
    try:
        return int(text)
    except ValueError:
        return None


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_sample_row(path: str | Path, run: object) -> tuple[dict[str, float], int]:
    """The four parameters (floats, not yet range-checked) and the seed of row `run`.

    Any defect of the file or a `run` outside 0..N-1 raises one ConfigError naming the file.
    """
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ConfigError(path, "<file>", type(exc).__name__, "a readable sample CSV") from None
    header = [name.strip() for name in rows[0]] if rows else []
    if tuple(header) != SAMPLE_COLUMNS:
        raise ConfigError(path, "columns", header, f"exactly {list(SAMPLE_COLUMNS)}")
    body = [row for row in rows[1:] if row]
    if not body:
        raise ConfigError(path, "rows", 0, "at least one sample row")
    if any(len(row) != len(SAMPLE_COLUMNS) for row in body):
        bad = next(row for row in body if len(row) != len(SAMPLE_COLUMNS))
        raise ConfigError(path, "rows", bad, f"{len(SAMPLE_COLUMNS)} values per row")
    for column in ("run", "seed"):
        values = [row[SAMPLE_COLUMNS.index(column)] for row in body]
        if any(_integer(v) is None for v in values):
            raise ConfigError(path, column, values[:5], "integers")
    runs = [int(row[0]) for row in body]
    if runs != list(range(len(body))):
        raise ConfigError(path, "run", runs[:5], "0, 1, ..., N-1 in file order")
    values = {}
    for name in PARAMETERS:
        column = [_number(row[SAMPLE_COLUMNS.index(name)]) for row in body]
        bad = [text for text, v in zip(body, column, strict=True) if not math.isfinite(v)]
        if bad:
            raise ConfigError(path, name, bad[0][SAMPLE_COLUMNS.index(name)], "finite numbers")
        values[name] = column
    if not isinstance(run, int) or isinstance(run, bool) or not 0 <= run < len(body):
        raise ConfigError(path, "run", run, f"0 .. {len(body) - 1}")
    seed = int(body[run][SAMPLE_COLUMNS.index("seed")])
    return {name: values[name][run] for name in PARAMETERS}, seed
