"""The workflow as a user lives in it: the default profile, what a material-file edit reruns,
the HTML report, and errors in a --config value. Runs the real workflow (tiny config)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

from tests.workflow.helpers import REPO, prepare_workdir, run_snakemake, subprocess_env

MATERIAL_FILE = Path("config/materials/limestone.yaml")


def _copy(tiny_reference: Path, tmp_path: Path) -> Path:
    workdir = tmp_path / "work"
    shutil.copytree(tiny_reference, workdir, symlinks=True)
    return workdir


def _edit_material(workdir: Path, **changes) -> None:
    path = workdir / MATERIAL_FILE
    data = yaml.safe_load(path.read_text())
    data.update(changes)
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def _planned(workdir: Path) -> dict[str, list[str]]:
    """Outputs of the jobs a dry run plans, by rule."""
    proc = run_snakemake(workdir, "--dry-run")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    planned: dict[str, list[str]] = {}
    rule = None
    for line in proc.stdout.splitlines():
        match = re.match(r"^(?:local)?(?:rule|checkpoint) (\w+):", line.strip())
        if match:
            rule = match.group(1)
        elif rule and line.strip().startswith("output:"):
            planned.setdefault(rule, []).extend(
                part.strip() for part in line.split(":", 1)[1].split(",")
            )
    return planned


def test_a_plain_snakemake_uses_the_default_profile(tmp_path: Path) -> None:
    """No --workflow-profile on the command line: profiles/default is found and applied
    (its set-threads gives the training jobs 2 threads; the tiny config asks for 1)."""
    workdir = prepare_workdir(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"), "-n"],
        cwd=workdir,
        env=subprocess_env(),
        capture_output=True,
        text=True,
    )
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    assert f"Using workflow specific profile {REPO / 'profiles' / 'default'}" in out
    blocks = out.split("rule train_nn:")[1:]
    assert blocks and all("threads: 2" in block.split("\n\n")[0] for block in blocks)


def test_editing_the_description_plans_nothing(tiny_reference: Path, tmp_path: Path) -> None:
    workdir = _copy(tiny_reference, tmp_path)
    _edit_material(workdir, description="edited by a user")
    assert _planned(workdir) == {}


def test_editing_the_measured_aor_reruns_no_heap_run_of_unchanged_parameters(
    tiny_reference: Path, tmp_path: Path
) -> None:
    workdir = _copy(tiny_reference, tmp_path)
    _edit_material(workdir, measured_aor=31.0)
    planned = _planned(workdir)
    runs = planned.get("heap_run", [])
    assert not [r for r in runs if "/runs/iter_0/" in r or "/runs/train/" in r], runs
    # what uses the target is redone: the filter and the candidates built on it
    assert any("state/iter_0.json" in out for out in planned["gl_update"])
    assert "candidates" in planned and "calibrated" in planned


def test_editing_the_density_recomputes_the_heap_runs(tiny_reference: Path, tmp_path: Path) -> None:
    workdir = _copy(tiny_reference, tmp_path)
    _edit_material(workdir, density=2700.0)
    runs = _planned(workdir)["heap_run"]
    assert sum("/runs/iter_0/" in r for r in runs) == 5
    assert sum("/runs/train/" in r for r in runs) == 12


def test_html_report_names_the_figures(tiny_reference: Path, tmp_path: Path) -> None:
    workdir = _copy(tiny_reference, tmp_path)
    proc = run_snakemake(workdir, "--report", "report.html")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    html = (workdir / "report.html").read_text(errors="replace")
    for name in ("corner.png", "comparison.png", "parameters_vs_aor.png", "parity_nn.png"):
        assert name in html, name


def test_a_bad_config_value_on_the_command_line_is_blamed_on_it(tmp_path: Path) -> None:
    workdir = prepare_workdir(tmp_path)
    proc = run_snakemake(workdir, "--config", "heap={size_factr: 8}")
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if "demcal workflow: error" in line]
    assert len(lines) == 1, proc.stderr
    assert "--config (command line)" in lines[0] and "size_factr" in lines[0]
    assert "Traceback" not in proc.stderr
    assert not (workdir / "results").exists()
