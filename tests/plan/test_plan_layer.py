"""demcal.plan is a low layer: it imports no stage package and never Snakemake."""

from __future__ import annotations

import subprocess
import sys

ALLOWED = {"demcal", "demcal.schemas", "demcal.parameters", "demcal.errors"}


def test_plan_imports_only_the_allowed_modules() -> None:
    code = (
        "import sys, demcal.plan\n"
        "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('demcal', 'snakemake'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(out.stdout.split())
    assert not {m for m in loaded if m.startswith("snakemake")}
    assert {m for m in loaded if not m.startswith("demcal.plan")} <= ALLOWED, loaded
