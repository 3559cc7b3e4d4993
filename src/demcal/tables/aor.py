"""AoR tables: a sample file joined row by row with the result files of its runs, one run per
sample row of each bulk test the study measures.

Table columns (docs/architecture.md, "AoR table"): the sample file's columns, then the primary
test's (the heap: ``status, reason, aor, aor_first, aor_profile, particles_inserted,
particles_kept, sim_time, wall_time``), then, for every further test the study runs, that
test's prefixed columns (the drum: ``drum_status, drum_reason, drum_aor, drum_aor_std,
drum_aor_profile, drum_sim_time, drum_wall_time``; drum_aor and drum_aor_std are those of
the measure the run's drum_config chose, `aor_measure`), in `registry.TESTS` order. One row per
sample in run order; failed runs have empty AoR cells; ``sim_time`` is the total simulated
time. Which tests exist and which columns each brings is `demcal.tables.registry`'s.

A sample counts as ok only when every test of its row is ok (`all_ok`); `observable_matrix`
gives the observables of the rows with NaN where that test failed, so the filter gives a sample
with any failed test zero weight.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence

import numpy as np
import pandas as pd

from demcal.bulk.result import STATUSES, TableFormat
from demcal.errors import ConfigError, ResultFileError
from demcal.io import write_text_atomic
from demcal.parameters import PARAMETERS
from demcal.tables import registry
from demcal.tables.registry import PRIMARY
from demcal.tables.samples import SAMPLE_COLUMNS, read_sample_file

#: The primary test's columns, after the sample file's: every table has them.
RESULT_COLUMNS = PRIMARY.table_columns
TABLE_COLUMNS = (*SAMPLE_COLUMNS, *RESULT_COLUMNS)
#: Result fields kept as they are (integers); the others are text (status, reason) or floats.
_COUNT_FIELDS = ("particles_inserted", "particles_kept")
_TEXT_FIELDS = ("status", "reason")

# Parameters travel sample CSV -> run -> result JSON as round-trip floats; the tolerance only
# absorbs a writer that prints fewer digits, never a different combination.
_PARAMETER_RTOL = 1e-9


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _result_test(path: str | os.PathLike) -> TableFormat:
    """The registered test a result file belongs to, by its `format`; a file that cannot be
    read or has no registered format goes to the primary test's reader, which names the
    defect."""
    try:
        with open(path, encoding="utf-8") as handle:
            return registry.by_format(json.load(handle).get("format")) or PRIMARY
    except (OSError, ValueError, AttributeError):
        return PRIMARY


def load_result(path: str | os.PathLike) -> dict:
    """Read one run result with its test's reader (chosen by the file's `format`), plus the
    checks the join needs.

    Raises ResultFileError naming the file when it is truncated, malformed or lacks an integer
    seed or a finite AoR on an ok run.
    """
    test = _result_test(path)
    data = test.result.read(path)
    if not isinstance(data["seed"], int) or isinstance(data["seed"], bool):
        raise ResultFileError(f"{path}: seed {data['seed']!r} is not an integer")
    if data["status"] == "ok" and not _is_number(data["aor"]):
        raise ResultFileError(f"{path}: status is 'ok' but aor is {data['aor']!r}")
    if data["status"] == "ok" and not _is_number(_field_value(test, data, "aor")):
        raise ResultFileError(
            f"{path}: status is 'ok' but its {test.name} observable is "
            f"{_field_value(test, data, 'aor')!r}"
        )
    return data


def _field_value(test: TableFormat, data: dict, field: str) -> object:
    """The result value behind a table column: the field itself, unless the test's TableFormat
    reads the column from another field of the result (a `field_value(data, field)` method:
    the drum's `aor` from the measure its config chose)."""
    read = getattr(test, "field_value", None)
    return data.get(field) if read is None else read(data, field)


def run_observable(data: dict) -> float:
    """The observable of one run result (as `load_result` reads it): the value its test's
    `aor` column takes, NaN unless the run finished ok."""
    test = registry.by_format(data.get("format")) or PRIMARY
    value = _field_value(test, data, "aor")
    return float(value) if data["status"] == "ok" and _is_number(value) else math.nan


def _table_cells(test: TableFormat, data: dict) -> dict:
    """One run's table cells: AoR fields only on an ok run, numbers only when finite."""
    ok = data["status"] == "ok"
    row = {}
    for field in test.columns:
        value = _field_value(test, data, field)
        if field == "sim_time" and isinstance(value, dict):
            value = value.get("total")
        if field in _TEXT_FIELDS:
            value = str(value or "")
        elif field in test.result.aor_fields:
            value = value if ok and _is_number(value) else None
        elif field not in _COUNT_FIELDS:
            value = value if _is_number(value) else None
        row[test.column(field)] = value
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


def _further_names() -> str:
    """The names of the registered tests after the primary one ("drum")."""
    return ", ".join(test.name for test in registry.TESTS[1:])


def _block_tests(
    data: list[dict], result_paths: Sequence[str | os.PathLike], n: int
) -> list[TableFormat]:
    """The test of each block of n results: the primary test first, then further registered
    tests in registry order, each block holding only that test's results."""
    order = "give the {n} {primary} results first, then those of each further test ({others}), "
    order = order.format(
        n=n, primary=PRIMARY.name, others=", ".join(t.name for t in registry.TESTS[1:])
    )
    order += "each in run order"
    tests = []
    for block in range(len(data) // n):
        test = registry.by_format(data[block * n].get("format"))
        rank = registry.TESTS.index(test)
        later = registry.TESTS[registry.TESTS.index(tests[-1]) + 1 :] if tests else (PRIMARY,)
        if test not in later or (block == 0) != (rank == 0):
            wanted = " or ".join(t.name for t in later) or "no further"
            raise ResultFileError(
                f"{result_paths[block * n]}: a {test.name} result where the {wanted} result of "
                f"a sample row belongs ({order})"
            )
        tests.append(test)
        for i in range(block * n, (block + 1) * n):
            if data[i].get("format") != test.result.format:
                got = registry.by_format(data[i].get("format"))
                raise ResultFileError(
                    f"{result_paths[i]}: a {got.name} result where the {test.name} result of a "
                    f"sample row belongs ({order})"
                )
    return tests


def aggregate(
    samples_path: str | os.PathLike, result_paths: Sequence[str | os.PathLike]
) -> pd.DataFrame:
    """Join a sample file with its result files into the AoR table.

    One primary-test (heap) result per sample row, in run order; a study of several tests gives,
    after them, one result per sample row of each further test, in registry order and run order
    (each file's `format` says which test it is). Each result's parameters and seed must equal
    its sample row; a mismatch, a count mismatch or an unusable result raises an error naming
    the offending file.
    """
    samples = read_sample_file(samples_path)
    n = len(samples)
    if len(result_paths) % n or not n <= len(result_paths) <= n * len(registry.TESTS):
        raise ConfigError(
            samples_path,
            "--results",
            f"{len(result_paths)} files",
            f"exactly one result per sample row ({n}) of the {PRIMARY.name}, optionally followed "
            f"by one result per row of each further test ({_further_names()})",
        )
    data = [load_result(path) for path in result_paths]
    parts = [samples.reset_index(drop=True)]
    for block, test in enumerate(_block_tests(data, result_paths, n)):
        rows = []
        for i, (_, sample) in enumerate(samples.iterrows()):
            k = block * n + i
            _check_row(data[k], sample, result_paths[k], samples_path)
            rows.append(_table_cells(test, data[k]))
        parts.append(pd.DataFrame(rows, columns=list(test.table_columns)))
    table = pd.concat(parts, axis=1)
    for test in registry.TESTS:
        for field in _COUNT_FIELDS:
            if test.column(field) in table.columns:
                table[test.column(field)] = table[test.column(field)].astype("Int64")
    return table


def table_tests(table: pd.DataFrame) -> tuple[TableFormat, ...]:
    """The registered tests whose runs a table holds (the primary test always)."""
    return tuple(test for test in registry.TESTS if test.column("status") in table.columns)


def table_observables(table: pd.DataFrame) -> tuple[str, ...]:
    """The observables a table holds, in registry order (heap_aor first)."""
    return tuple(test.observable for test in table_tests(table))


def all_ok(table: pd.DataFrame) -> np.ndarray:
    """Per row: every test of the row finished ok (a sample with any failed test failed)."""
    ok = np.ones(len(table), dtype=bool)
    for name in table_observables(table):
        ok &= (table[registry.by_observable(name).column("status")] == "ok").to_numpy()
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
            f"no {registry.by_observable(missing[0]).column('aor')} column",
            f"a table with the runs of every calibrated observable ({', '.join(names)}); "
            "a drum observable needs the drum runs (config observables: [heap_aor, drum_aor])",
        )
    columns = []
    for name in names:
        test = registry.by_observable(name)
        value, status = test.column("aor"), test.column("status")
        x = pd.to_numeric(table[value], errors="coerce").to_numpy(dtype=float)
        columns.append(np.where((table[status] == "ok").to_numpy(), x, np.nan))
    return np.column_stack(columns)


def failed_by_test(table: pd.DataFrame) -> dict[str, int]:
    """Per observable of the table: the rows whose run of that test did not finish ok."""
    names = table_observables(table)
    x = observable_matrix(table, names)
    return {name: int(np.isnan(x[:, j]).sum()) for j, name in enumerate(names)}


def failure_labels(rows: pd.DataFrame) -> tuple[list[str], list[str]]:
    """Status and reason of each row (meant for failed samples). With several tests the label
    names each failed test: a failed drum run beside an ok heap run shows as 'drum <status>',
    one that failed both as '<status>, drum <status>', the reasons joined by '; '."""
    tests = table_tests(rows)
    statuses, reasons = [], []
    for _, row in rows.iterrows():
        failed = [t for t in tests if row[t.column("status")] != "ok"] or [PRIMARY]
        statuses.append(
            ", ".join(
                str(row[t.column("status")])
                if t is PRIMARY
                else f"{t.name} {row[t.column('status')]}"
                for t in failed
            )
        )
        reasons.append(
            "; ".join(str(row[t.column("reason")]) for t in failed if row[t.column("reason")])
        )
    return statuses, reasons


def write_table(path: str | os.PathLike, table: pd.DataFrame) -> None:
    """Write an AoR table atomically (missing values as empty cells)."""
    columns = [*SAMPLE_COLUMNS, *(c for test in table_tests(table) for c in test.table_columns)]
    write_text_atomic(path, table.loc[:, columns].to_csv(index=False))


def _tests_of_columns(columns: tuple[str, ...]) -> tuple[TableFormat, ...] | None:
    """The tests whose columns `columns` are, in order (the sample file's and the primary
    test's first), or None when they are not a table's."""
    if columns[: len(TABLE_COLUMNS)] != TABLE_COLUMNS:
        return None
    tests, rest = [PRIMARY], columns[len(TABLE_COLUMNS) :]
    for test in registry.TESTS[1:]:
        if rest[: len(test.table_columns)] == test.table_columns:
            tests.append(test)
            rest = rest[len(test.table_columns) :]
    return tuple(tests) if not rest else None


def read_table(path: str | os.PathLike) -> pd.DataFrame:
    """Read and check an AoR table: columns, run order, statuses, a finite AoR on every ok row
    of every test."""
    text_columns = [test.column(field) for test in registry.TESTS for field in _TEXT_FIELDS]
    try:
        table = pd.read_csv(
            path,
            keep_default_na=False,
            na_values=[""],
            dtype=dict.fromkeys(text_columns, str),
        )
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ConfigError(path, "<file>", type(exc).__name__, "a readable AoR table CSV") from exc
    tests = _tests_of_columns(tuple(table.columns))
    if tests is None:
        further = " and/or ".join(str(list(test.table_columns)) for test in registry.TESTS[1:])
        raise ConfigError(
            path,
            "columns",
            list(table.columns),
            f"exactly {list(TABLE_COLUMNS)}, optionally followed by {further}",
        )
    if len(table) == 0 or not np.array_equal(table["run"].to_numpy(), np.arange(len(table))):
        raise ConfigError(path, "run", table["run"].tolist()[:5], "0, 1, ..., N-1 in file order")
    for column in PARAMETERS:
        table[column] = pd.to_numeric(table[column], errors="coerce").astype(float)
    for test in tests:
        status, reason, aor = (test.column(f) for f in ("status", "reason", "aor"))
        bad = ~table[status].isin(STATUSES)
        if bad.any():
            raise ConfigError(
                path, status, table[status][bad].iloc[0], f"one of {', '.join(STATUSES)}"
            )
        table[reason] = table[reason].astype(object).where(table[reason].notna(), "").astype(str)
        for field in test.columns:
            if field not in (*_TEXT_FIELDS, *_COUNT_FIELDS):
                column = test.column(field)
                table[column] = pd.to_numeric(table[column], errors="coerce").astype(float)
        ok = (table[status] == "ok").to_numpy()
        if not np.all(np.isfinite(table[aor].to_numpy()[ok])):
            what = "a finite AoR" if test is PRIMARY else f"a finite {test.name} AoR"
            raise ConfigError(path, aor, "empty or non-numeric on an 'ok' row", what)
    return table
