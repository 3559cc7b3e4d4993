"""The results-table layer: sample files joined with the result files of the bulk tests' runs
into AoR tables (`aor`), the tests an AoR table can hold and the columns each brings
(`registry`), the sample file itself (`samples`).

It sits above the bulk tests and below every method: the filter, the surrogates, the
validation, the scale transfer, the posterior and the design read runs only through it, so
they never import a test package (`.importlinter`, tests/test_layers.py).
"""

from demcal.tables.aor import (
    RESULT_COLUMNS,
    TABLE_COLUMNS,
    aggregate,
    all_ok,
    failed_by_test,
    failure_labels,
    load_result,
    observable_matrix,
    read_table,
    run_observable,
    table_observables,
    table_tests,
    write_table,
)
from demcal.tables.registry import OBSERVABLE_COLUMNS, PRIMARY, TESTS, by_format, by_observable
from demcal.tables.samples import SAMPLE_COLUMNS, read_sample_file

__all__ = [
    "OBSERVABLE_COLUMNS",
    "PRIMARY",
    "RESULT_COLUMNS",
    "SAMPLE_COLUMNS",
    "TABLE_COLUMNS",
    "TESTS",
    "aggregate",
    "all_ok",
    "by_format",
    "by_observable",
    "failed_by_test",
    "failure_labels",
    "load_result",
    "observable_matrix",
    "read_sample_file",
    "read_table",
    "run_observable",
    "table_observables",
    "table_tests",
    "write_table",
]
