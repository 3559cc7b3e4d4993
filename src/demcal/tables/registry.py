"""The bulk tests whose runs an AoR table joins, and the columns each brings.

Every bulk test describes its table columns in its own result module (`TABLE`, a
`demcal.bulk.result.TableFormat`: name, observable, result reader, columns, prefix). This module
is where a test registers it: one line in `TESTS`. The table functions (`demcal.tables.aor`)
read only `TESTS`, so a new test's runs join every AoR table, and what reads a table's
observables (`observable_matrix`, `all_ok`: the filter, the surrogates' datasets, the
posterior's emulators) takes them without an edit. The methods never import a test package
(`.importlinter`).

The first entry is the primary test: its columns have no prefix and every table has them.
"""

from __future__ import annotations

from demcal.bulk.result import TableFormat
from demcal.drum.result import TABLE as DRUM_TABLE
from demcal.heap.result import TABLE as HEAP_TABLE

#: The registered tests, the primary one first; a table's columns follow this order.
TESTS: tuple[TableFormat, ...] = (HEAP_TABLE, DRUM_TABLE)
PRIMARY = TESTS[0]

#: Observable (demcal.materials.OBSERVABLES) -> (its value column, its status column).
OBSERVABLE_COLUMNS = {
    test.observable: (test.column("aor"), test.column("status")) for test in TESTS
}


def by_format(format: object) -> TableFormat | None:
    """The registered test whose result files carry `format`, or None."""
    return next((test for test in TESTS if test.result.format == format), None)


def by_observable(observable: str) -> TableFormat:
    """The registered test that measures `observable` (KeyError if none does)."""
    for test in TESTS:
        if test.observable == observable:
            return test
    raise KeyError(observable)
