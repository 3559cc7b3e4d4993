"""Run the real workflow in a temporary working directory (used by the workflow, reliability
and cluster tests)."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
TINY_CONFIG = Path(__file__).with_name("tiny_config.yaml")


def deep_update(base: dict, overrides: dict) -> dict:
    merged = dict(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_update(merged[key], value)
        else:
            merged[key] = value
    return merged


def prepare_workdir(tmp_path: Path, overrides: dict | None = None) -> Path:
    """A working directory with the shipped material files and the tiny config (+ overrides)."""
    workdir = Path(tmp_path) / "work"
    (workdir / "config").mkdir(parents=True, exist_ok=True)
    shutil.copytree(
        REPO / "config" / "materials", workdir / "config" / "materials", dirs_exist_ok=True
    )
    config = yaml.safe_load(TINY_CONFIG.read_text())
    config = deep_update(config, overrides or {})
    (workdir / "config" / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    return workdir


def snakemake_cmd(workdir: Path, *extra_args: str, cores: int = 2) -> list[str]:
    """The command line running the repository's Snakefile in `workdir`."""
    return [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(workdir),
        "--configfile",
        str(Path(workdir) / "config" / "config.yaml"),
        "--cores",
        str(cores),
        "--workflow-profile",
        "none",
        "--rerun-incomplete",
        *extra_args,
    ]


def subprocess_env() -> dict[str, str]:
    env = dict(os.environ)
    env["NUMBA_NUM_THREADS"] = "1"
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def run_snakemake(
    workdir: Path, *extra_args: str, cores: int = 2, timeout: float = 1200
) -> subprocess.CompletedProcess:
    return subprocess.run(
        snakemake_cmd(workdir, *extra_args, cores=cores),
        cwd=workdir,
        env=subprocess_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def dry_run_in_process(workdir: Path) -> tuple[int, str]:
    """`snakemake --dry-run` of the repository's Snakefile in `workdir`, in this process (the
    Snakemake API, no new interpreter): the exit code and everything printed (stdout, stderr and
    the message of an exception). For the config and material checks, which stop at parse time;
    the working directory is restored afterwards."""
    from snakemake.api import SnakemakeApi
    from snakemake.settings.types import ConfigSettings, OutputSettings, ResourceSettings

    configfile = Path(workdir) / "config" / "config.yaml"
    printed = io.StringIO()
    code = 0
    with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(printed):
        try:
            with SnakemakeApi(OutputSettings()) as api:
                workflow = api.workflow(
                    ResourceSettings(cores=1),
                    ConfigSettings(configfiles=[configfile]),
                    snakefile=REPO / "Snakefile",
                    workdir=Path(workdir),
                )
                workflow.dag().execute_workflow(executor="dryrun")
        except SystemExit as exc:  # the workflow's fail(): one line on stderr, then exit 1
            code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
        except Exception as exc:  # noqa: BLE001 - Snakemake's own errors, reported as its CLI does
            code = 1
            printed.write(f"{type(exc).__name__}: {exc}\n")
    return code, printed.getvalue()


def finished_run(tmp_path_factory, name: str, overrides: dict) -> Path:
    """A complete run of the tiny workflow with `overrides` in a fresh folder `name` (for a
    module fixture shared by a file's tests); fails with the run's output tails otherwise."""
    workdir = prepare_workdir(tmp_path_factory.mktemp(name), overrides)
    proc = run_snakemake(workdir)
    assert proc.returncode == 0, f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"
    return workdir
