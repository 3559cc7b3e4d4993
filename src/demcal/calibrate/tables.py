"""AoR tables: a sample file joined row by row with the result files of its heap runs (and, in
a two-test study, of its drum runs).

Table columns (docs/architecture.md): the sample file's columns, then ``status, reason, aor,
aor_first, aor_profile, particles_inserted, particles_kept, sim_time, wall_time``; one row per
sample in run order; failed runs have empty AoR cells. ``sim_time`` is the total simulated time.
These columns are always the heap run's. A table of heap and drum runs (the same sample rows,
seeds included) has the drum's columns after them, ``drum_status, drum_reason, drum_aor,
drum_aor_std, drum_aor_profile, drum_sim_time, drum_wall_time`` (DRUM_COLUMNS).

A sample counts as ok only when every test of its row is ok (`all_ok`); `observable_matrix`
gives the observables of the rows with NaN where that test failed, so the filter gives a sample
with any failed test zero weight.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np
import pandas as pd

from demcal.bulk.result import STATUSES
from demcal.calibrate.sampling import SAMPLE_COLUMNS, read_sample_file
from demcal.errors import ConfigError, ResultFileError
from demcal.heap.result import read_result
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
#: Columns of the drum runs, after TABLE_COLUMNS (two-test tables only).
DRUM_COLUMNS = (
    "drum_status",
    "drum_reason",
    "drum_aor",
    "drum_aor_std",
    "drum_aor_profile",
    "drum_sim_time",
    "drum_wall_time",
)
DRUM_AOR_FIELDS = ("aor", "aor_std", "aor_profile")
#: Observable (demcal.materials.OBSERVABLES) -> (its value column, its status column).
OBSERVABLE_COLUMNS = {"heap_aor": ("aor", "status"), "drum_aor": ("drum_aor", "drum_status")}

# Parameters travel sample CSV -> heap run -> result JSON as round-trip floats; the tolerance
# only absorbs a writer that prints fewer digits, never a different combination.
_PARAMETER_RTOL = 1e-9


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _is_drum_result(path: str | os.PathLike) -> bool:
    """True when the file is a drum result (its `format`); anything unreadable is left to the
    heap reader, which names the defect."""
    import json

    from demcal.drum.result import FORMAT as DRUM_FORMAT

    try:
        with open(path, encoding="utf-8") as handle:
            return json.load(handle).get("format") == DRUM_FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def load_result(path: str | os.PathLike) -> dict:
    """Read one run result (heap: ``demcal.heap.result.read_result``; a drum result by its
    format: ``demcal.drum.result.read_result``) plus the checks the join needs.

    Raises ResultFileError naming the file when it is truncated, malformed or lacks an integer
    seed or a finite AoR on an ok run.
    """
    if _is_drum_result(path):
        from demcal.drum.result import read_result as read_drum_result

        data = read_drum_result(path)
    else:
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


def _drum_row(data: dict) -> dict:
    ok = data["status"] == "ok"
    sim_time = data.get("sim_time")
    if isinstance(sim_time, dict):
        sim_time = sim_time.get("total")
    wall = data.get("wall_time")
    row = {
        "drum_status": data["status"],
        "drum_reason": str(data.get("reason") or ""),
        "drum_sim_time": sim_time if _is_number(sim_time) else None,
        "drum_wall_time": wall if _is_number(wall) else None,
    }
    for key in DRUM_AOR_FIELDS:
        row[f"drum_{key}"] = data[key] if ok and _is_number(data[key]) else None
    return row


def _check_row(data: dict, sample: pd.Series, path: object, samples_path: object) -> None:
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


def aggregate(
    samples_path: str | os.PathLike, result_paths: Sequence[str | os.PathLike]
) -> pd.DataFrame:
    """Join a sample file with its result files (given in run order) into the AoR table.

    One heap result per sample row, in run order; a two-test study gives, after them, one drum
    result per sample row in run order too (each file's `format` says which test it is). Each
    result's parameters and seed must equal its sample row; a mismatch, a count mismatch or an
    unusable result raises an error naming the offending file.
    """
    samples = read_sample_file(samples_path)
    n = len(samples)
    if len(result_paths) not in (n, 2 * n):
        raise ConfigError(
            samples_path,
            "--results",
            f"{len(result_paths)} files",
            f"exactly one result per sample row ({n}) of the heap, optionally followed by one drum "
            f"result per row ({2 * n} in all)",
        )
    from demcal.drum.result import FORMAT as DRUM_FORMAT

    data = [load_result(path) for path in result_paths]
    drum = [d.get("format") == DRUM_FORMAT for d in data]
    expected_drum = [False] * n + [True] * (len(result_paths) - n)
    for path, is_drum, want in zip(result_paths, drum, expected_drum, strict=True):
        if is_drum != want:
            raise ResultFileError(
                f"{path}: a {'drum' if is_drum else 'heap'} result where the "
                f"{'drum' if want else 'heap'} result of a sample row belongs (give the {n} "
                "heap results first, then the drum results, each in run order)"
            )
    rows = []
    for i, (_, sample) in enumerate(samples.iterrows()):
        _check_row(data[i], sample, result_paths[i], samples_path)
        rows.append(_result_row(data[i]))
    results = pd.DataFrame(rows, columns=list(RESULT_COLUMNS))
    parts = [samples.reset_index(drop=True), results]
    if len(result_paths) == 2 * n:
        drum_rows = []
        for i, (_, sample) in enumerate(samples.iterrows()):
            _check_row(data[n + i], sample, result_paths[n + i], samples_path)
            drum_rows.append(_drum_row(data[n + i]))
        parts.append(pd.DataFrame(drum_rows, columns=list(DRUM_COLUMNS)))
    table = pd.concat(parts, axis=1)
    for column in ("particles_inserted", "particles_kept"):
        table[column] = table[column].astype("Int64")
    return table


def table_observables(table: pd.DataFrame) -> tuple[str, ...]:
    """The observables a table holds: heap_aor, and drum_aor in a two-test table."""
    return ("heap_aor", "drum_aor") if "drum_status" in table.columns else ("heap_aor",)


def all_ok(table: pd.DataFrame) -> np.ndarray:
    """Per row: every test of the row finished ok (a sample with any failed test failed)."""
    ok = np.ones(len(table), dtype=bool)
    for name in table_observables(table):
        ok &= (table[OBSERVABLE_COLUMNS[name][1]] == "ok").to_numpy()
    return ok


def observable_matrix(
    table: pd.DataFrame, names: Sequence[str], source: object = "<table>"
) -> np.ndarray:
    """(N, len(names)) observables of the rows, NaN where that test did not finish ok."""
    missing = [name for name in names if name not in table_observables(table)]
    if missing:
        raise ConfigError(
            source,
            "columns",
            f"no {OBSERVABLE_COLUMNS[missing[0]][0]} column",
            f"a table with the runs of every calibrated observable ({', '.join(names)}); "
            "a drum observable needs the drum runs (config observables: [heap_aor, drum_aor])",
        )
    columns = []
    for name in names:
        value, status = OBSERVABLE_COLUMNS[name]
        x = pd.to_numeric(table[value], errors="coerce").to_numpy(dtype=float)
        columns.append(np.where((table[status] == "ok").to_numpy(), x, np.nan))
    return np.column_stack(columns)


def failed_by_test(table: pd.DataFrame) -> dict[str, int]:
    """Per observable of the table: the rows whose run of that test did not finish ok."""
    names = table_observables(table)
    x = observable_matrix(table, names)
    return {name: int(np.isnan(x[:, j]).sum()) for j, name in enumerate(names)}


def failure_labels(rows: pd.DataFrame) -> tuple[list[str], list[str]]:
    """Status and reason of each row (meant for failed samples); in a two-test table a failed
    drum run beside an ok heap run shows as 'drum <status>', one that failed both tests names
    both."""
    if "drum_status" not in rows.columns:
        return [str(s) for s in rows["status"]], [str(r) for r in rows["reason"]]
    statuses, reasons = [], []
    for st, re, dst, dre in rows[["status", "reason", "drum_status", "drum_reason"]].itertuples(
        index=False
    ):
        if dst == "ok":
            statuses.append(str(st))
            reasons.append(str(re))
        elif st == "ok":
            statuses.append(f"drum {dst}")
            reasons.append(str(dre))
        else:
            statuses.append(f"{st}, drum {dst}")
            reasons.append("; ".join(str(part) for part in (re, dre) if part))
    return statuses, reasons


def write_table(path: str | os.PathLike, table: pd.DataFrame) -> None:
    """Write an AoR table atomically (missing values as empty cells)."""
    columns = [*TABLE_COLUMNS, *(DRUM_COLUMNS if "drum_status" in table.columns else ())]
    write_text_atomic(path, table.loc[:, columns].to_csv(index=False))


def read_table(path: str | os.PathLike) -> pd.DataFrame:
    """Read and check an AoR table: columns, run order, statuses, a finite AoR on every ok row."""
    try:
        table = pd.read_csv(
            path,
            keep_default_na=False,
            na_values=[""],
            dtype={"status": str, "reason": str, "drum_status": str, "drum_reason": str},
        )
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ConfigError(path, "<file>", type(exc).__name__, "a readable AoR table CSV") from exc
    if tuple(table.columns) not in (TABLE_COLUMNS, (*TABLE_COLUMNS, *DRUM_COLUMNS)):
        raise ConfigError(
            path,
            "columns",
            list(table.columns),
            f"exactly {list(TABLE_COLUMNS)}, optionally followed by {list(DRUM_COLUMNS)}",
        )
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
    if "drum_status" in table.columns:
        bad = ~table["drum_status"].isin(STATUSES)
        if bad.any():
            raise ConfigError(
                path,
                "drum_status",
                table["drum_status"][bad].iloc[0],
                f"one of {', '.join(STATUSES)}",
            )
        reason = table["drum_reason"]
        table["drum_reason"] = reason.astype(object).where(reason.notna(), "").astype(str)
        for column in DRUM_COLUMNS[2:]:  # the numbers: AoR fields and times
            table[column] = pd.to_numeric(table[column], errors="coerce").astype(float)
        drum_ok = (table["drum_status"] == "ok").to_numpy()
        if not np.all(np.isfinite(table["drum_aor"].to_numpy()[drum_ok])):
            raise ConfigError(
                path, "drum_aor", "empty or non-numeric on an 'ok' row", "a finite drum AoR"
            )
    return table
