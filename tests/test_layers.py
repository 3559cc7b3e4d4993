"""The package's layers as the code has them: the import contracts of `.importlinter` hold, and
the commands that must not load torch do not, even through imports made inside functions."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import grimp
import pytest
from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[1]

#: The commands whose stages never need torch (the reference-scale posterior's emulators are
#: Gaussian processes), with the CLI module that defines each.
TORCH_FREE = {"posterior": "posterior", "design": "design", "report": "calibrated"}


def test_the_import_contracts_hold(monkeypatch, capsys) -> None:
    """Layers (engine -> bulk -> tests -> tables -> methods -> report -> cli), no circle between
    packages or between the modules of one, methods that see the bulk tests only through the
    tables' registry, and no chain of imports from the torch-free commands to torch."""
    monkeypatch.chdir(ROOT)
    status = lint_imports(config_filename=str(ROOT / ".importlinter"), no_cache=True)
    out = capsys.readouterr().out
    assert status == 0, out
    assert "0 broken" in out


def test_the_contract_names_every_package() -> None:
    """`exhaustive = True` makes a new package a contract error until it is given a layer;
    the contract file must also keep naming the packages the layers are drawn for."""
    text = (ROOT / ".importlinter").read_text(encoding="utf-8")
    assert "exhaustive = True" in text
    graph = grimp.build_graph("demcal")
    packages = {module.split(".")[1] for module in graph.modules if module.count(".") >= 1}
    for package in ("dem", "bulk", "heap", "drum", "tables", "calibrate", "report", "cli"):
        assert package in packages and package in text


@pytest.mark.parametrize("module", sorted(TORCH_FREE))
def test_a_torch_free_command_loads_no_torch(module: str) -> None:
    """In a fresh interpreter: every demcal module `demcal.cli.<module>` can reach (grimp's
    import graph, imports inside functions included) imported, and the command's parser built
    through `demcal.cli.main`; torch must not be among the loaded modules."""
    graph = grimp.build_graph("demcal")
    reachable = sorted(
        name
        for name in graph.find_upstream_modules(f"demcal.cli.{module}")
        if name.startswith("demcal.")
    )
    assert f"demcal.{module}.stage" in reachable or f"demcal.{module}.stages" in reachable
    command = TORCH_FREE[module]
    script = "\n".join(
        [
            "import importlib, sys",
            "from demcal.cli import main",
            f"for name in {reachable!r}:",
            "    importlib.import_module(name)",
            "try:",
            f"    main([{command!r}, '--help'])",
            "except SystemExit:",
            "    pass",
            "loaded = sorted(m for m in sys.modules if m == 'torch' or m.startswith('torch.'))",
            "assert not loaded, loaded[:5]",
        ]
    )
    run = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stderr[-2000:]
