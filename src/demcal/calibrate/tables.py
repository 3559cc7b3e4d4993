"""AoR tables: a sample file joined row by row with the result files of its heap runs.

Table columns (docs/architecture.md): the sample file's columns, then ``status, reason, aor,
aor_first, aor_profile, particles_inserted, particles_kept, sim_time, wall_time``; one row per
sample in run order; failed runs have empty AoR cells. ``sim_time`` is the total simulated time.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np
import pandas as pd

from demcal.calibrate.sampling import SAMPLE_COLUMNS, read_sample_file
from demcal.errors import ConfigError, ResultFileError
from demcal.heap.result import STATUSES, read_result
from demcal.io import write_text_atomic
from demcal.parameters import PARAMETERS

RESULT_COLUMNS = (
    "status",
    "reason",
    "aor",
    "aor_first",
    "aor_profile",
    "particles_inserted",
    "particles_kept",
    "sim_time",
    "wall_time",
)
TABLE_COLUMNS = (*SAMPLE_COLUMNS, *RESULT_COLUMNS)
AOR_FIELDS = ("aor", "aor_first", "aor_profile")

# Parameters travel sample CSV -> heap run -> result JSON as round-trip floats; the tolerance
# only absorbs a writer that prints fewer digits, never a different combination.
_PARAMETER_RTOL = 1e-9


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def load_result(path: str | os.PathLike) -> dict:
    """Read one run result (``demcal.heap.result.read_result``) plus the checks the join needs.

    Raises ResultFileError naming the file when it is truncated, malformed or lacks an integer
    seed or a finite AoR on an ok run.
    """
    data = read_result(path)
    if not isinstance(data["seed"], int) or isinstance(data["seed"], bool):
        raise ResultFileError(f"{path}: seed {data['seed']!r} is not an integer")
    if data["status"] == "ok" and not _is_number(data["aor"]):
        raise ResultFileError(f"{path}: status is 'ok' but aor is {data['aor']!r}")
    return data


def _result_row(data: dict) -> dict:
    ok = data["status"] == "ok"
    sim_time = data.get("sim_time")
    if isinstance(sim_time, dict):
        sim_time = sim_time.get("total")
    row = {
        "status": data["status"],
        "reason": str(data.get("reason") or ""),
        "particles_inserted": data.get("particles_inserted"),
        "particles_kept": data.get("particles_kept"),
        "sim_time": sim_time if _is_number(sim_time) else None,
        "wall_time": data.get("wall_time") if _is_number(data.get("wall_time")) else None,
    }
    for key in AOR_FIELDS:
        row[key] = data[key] if ok and _is_number(data[key]) else None
    return row


def aggregate(
    samples_path: str | os.PathLike, result_paths: Sequence[str | os.PathLike]
) -> pd.DataFrame:
    """Join a sample file with its result files (given in run order) into the AoR table.

    Each result's parameters and seed must equal its sample row; a mismatch, a count mismatch
    or an unusable result raises an error naming the offending file.
    """
    samples = read_sample_file(samples_path)
    if len(result_paths) != len(samples):
        raise ConfigError(
            samples_path,
            "--results",
            f"{len(result_paths)} files",
            f"exactly one result per sample row ({len(samples)})",
        )
    rows = []
    for (_, sample), path in zip(samples.iterrows(), result_paths, strict=True):
        data = load_result(path)
        expected = sample[list(PARAMETERS)].to_numpy(dtype=float)
        got = np.array([data["parameters"][p] for p in PARAMETERS], dtype=float)
        if not np.allclose(got, expected, rtol=_PARAMETER_RTOL, atol=1e-300):
            raise ResultFileError(
                f"{path}: parameters {dict(zip(PARAMETERS, got.tolist(), strict=True))} do not "
                f"match run {int(sample['run'])} of {samples_path} "
                f"{dict(zip(PARAMETERS, expected.tolist(), strict=True))}"
            )
        if data["seed"] != int(sample["seed"]):
            raise ResultFileError(
                f"{path}: seed {data['seed']} does not match run "
                f"{int(sample['run'])} of {samples_path} (seed {sample['seed']})"
            )
        rows.append(_result_row(data))
    results = pd.DataFrame(rows, columns=list(RESULT_COLUMNS))
    table = pd.concat([samples.reset_index(drop=True), results], axis=1)
    for column in ("particles_inserted", "particles_kept"):
        table[column] = table[column].astype("Int64")
    return table


def write_table(path: str | os.PathLike, table: pd.DataFrame) -> None:
    """Write an AoR table atomically (missing values as empty cells)."""
    write_text_atomic(path, table.loc[:, list(TABLE_COLUMNS)].to_csv(index=False))


def read_table(path: str | os.PathLike) -> pd.DataFrame:
    """Read and check an AoR table: columns, run order, statuses, a finite AoR on every ok row."""
    try:
        table = pd.read_csv(
            path, keep_default_na=False, na_values=[""], dtype={"status": str, "reason": str}
        )
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ConfigError(path, "<file>", type(exc).__name__, "a readable AoR table CSV") from exc
    if tuple(table.columns) != TABLE_COLUMNS:
        raise ConfigError(path, "columns", list(table.columns), f"exactly {list(TABLE_COLUMNS)}")
    if len(table) == 0 or not np.array_equal(table["run"].to_numpy(), np.arange(len(table))):
        raise ConfigError(path, "run", table["run"].tolist()[:5], "0, 1, ..., N-1 in file order")
    bad_status = ~table["status"].isin(STATUSES)
    if bad_status.any():
        raise ConfigError(
            path, "status", table["status"][bad_status].iloc[0], f"one of {', '.join(STATUSES)}"
        )
    table["reason"] = table["reason"].astype(object).where(table["reason"].notna(), "").astype(str)
    for column in (*PARAMETERS, *AOR_FIELDS, "sim_time", "wall_time"):
        table[column] = pd.to_numeric(table[column], errors="coerce").astype(float)
    ok = (table["status"] == "ok").to_numpy()
    if not np.all(np.isfinite(table["aor"].to_numpy()[ok])):
        raise ConfigError(path, "aor", "empty or non-numeric on an 'ok' row", "a finite AoR")
    return table
