"""The bulk tests whose runs an AoR table joins, and the columns each brings.

Every bulk test describes its table columns in its own result module (`TABLE`, a
`demcal.bulk.result.TableFormat`: name, observable, result reader, columns, prefix). This module
is where a test registers it: one line in `TESTS`. The table functions (`demcal.tables.aor`) and
every method above them only see `TESTS`, so a new test joins the tables, the filter, the
surrogates and the posterior without an edit to any of them.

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
