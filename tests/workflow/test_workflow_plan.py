"""The dry-run plans of the shipped configs are the stored ones (tests/workflow/plans/): the
same jobs, files and commands (tests/workflow/plan_compare.py; a change to what the workflow
runs shows here, and the stored plans are renewed with its --update)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "plan_compare", Path(__file__).with_name("plan_compare.py")
)
plan_compare = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(plan_compare)


@pytest.mark.parametrize("name", list(plan_compare.CONFIGS))
def test_dry_run_plan_is_the_stored_one(name: str) -> None:
    count, missing, extra = plan_compare.differences(name)
    assert count > 0
    assert not missing and not extra, f"only stored: {missing[:3]}\nonly now: {extra[:3]}"
