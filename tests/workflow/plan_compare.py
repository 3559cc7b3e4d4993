"""Compare the dry-run plans of the workflow against stored plans (the workflow layout's check).

A plan is the output of `snakemake -n -p`. Normalised, it is the multiset of its jobs, each
job the tuple (rule, input, output, log, wildcards, resources, shell command): the header,
dates, job ids, "reason:" lines and the job summary are dropped, so that two plans are equal
exactly when they run the same commands on the same files. Renamed rules are mapped with
RENAMES before the comparison.

    python tests/workflow/plan_compare.py                  # run the four configs, compare
    python tests/workflow/plan_compare.py --store DIR      # normalise DIR/<name>.txt into PLANS
    python tests/workflow/plan_compare.py --update         # store the current tree's plans
    python tests/workflow/plan_compare.py --params-against DIR   # params of DIR's workflow

`--params-against` compares the params of every planned job (the rerun triggers, which a dry
run does not print) with those the workflow in DIR (a Snakefile and its workflow/) plans, both
with the installed package and this config/: same params, no job reruns. The dry runs run in
an empty working directory, so results/ of this tree do not change the plans.

The stored plans (tests/workflow/plans/<name>.txt) are the normalised dry-run plans of the
shipped configs; a change to the workflow that is meant to change no job leaves them as they are.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PLANS = Path(__file__).with_name("plans")

#: plan name -> extra snakemake arguments
CONFIGS = {
    "default": [],
    "heap_drum": ["--configfile", "config/heap_and_drum.yaml"],
    "design": ["--config", "design={enabled: true}"],
    "hertz": ["--config", "heap={contact_law: hertz}"],
}

#: old rule name -> new rule name (none: every rule kept its name)
RENAMES: dict[str, str] = {}

#: plan name -> (text in the stored plan, what it is now): the differences accepted. Before
#: its checkpoint has run, the design job's reference tables are one placeholder path, which
#: the old rule spelled out letter by letter (' '.join of a string); a real run (checkpoints
#: done, a list of tables) gets the same options from the old rule and the new one.
ACCEPTED = {
    "design": [
        (
            "--reference-tables " + " ".join("results/limestone/reference/round_0.json"),
            "--reference-tables results/limestone/reference/round_0.json",
        )
    ],
}

#: job fields compared (besides the rule name and the shell command)
FIELDS = ("input", "output", "log", "wildcards", "threads", "resources")


def jobs(text: str) -> Counter:
    """The jobs of a dry-run plan as a multiset of one-line tuples."""
    found: Counter = Counter()
    job: dict[str, str] | None = None

    def close() -> None:
        if job is not None:
            found[_key(job)] += 1

    for line in text.splitlines():
        stripped = line.strip()
        head = stripped.split(" ", 1)
        if head[0] in ("rule", "checkpoint", "localrule", "localcheckpoint") and stripped.endswith(
            ":"
        ):
            close()
            name = head[1].rstrip(":")
            job = {"rule": RENAMES.get(name, name)}
        elif job is None:
            continue
        elif stripped.startswith("Shell command:"):
            job["shell"] = stripped.removeprefix("Shell command:").strip()
        elif ":" in stripped and stripped.split(":", 1)[0] in FIELDS:
            field, value = stripped.split(":", 1)
            job[field] = value.strip()
        elif not stripped or stripped.startswith("["):
            # a blank line or the date line of the next job: the job has ended
            close()
            job = None
    close()
    return found


def _key(job: dict[str, str]) -> str:
    return " | ".join(f"{field}={job.get(field, '')}" for field in ("rule", *FIELDS, "shell"))


def normalise(text: str) -> str:
    """A plan as sorted job lines (the stored form)."""
    lines = []
    for key, count in sorted(jobs(text).items()):
        lines.extend([key] * count)
    return "\n".join(lines) + "\n"


def stored(name: str) -> Counter:
    """The stored plan `name`, with its ACCEPTED differences applied."""
    text = PLANS.joinpath(f"{name}.txt").read_text()
    for old, new in ACCEPTED.get(name, []):
        text = text.replace(old, new)
    return Counter(text.splitlines())


def _run_in_empty_workdir(args: list[str], tree: Path) -> subprocess.CompletedProcess:
    """Snakemake on the Snakefile of `tree` in a fresh working directory that has only links to
    this config/ and profiles/ (no results/ that would change the plan)."""
    with tempfile.TemporaryDirectory(prefix="plan_compare_") as workdir:
        for name in ("config", "profiles"):
            Path(workdir, name).symlink_to(REPO / name)
        return subprocess.run(
            [*args, "--snakefile", str(tree / "Snakefile"), "--directory", workdir],
            cwd=workdir,
            capture_output=True,
            text=True,
            timeout=600,
        )


def dry_run(name: str) -> str:
    """The dry-run plan of config `name` on the current tree."""
    command = [sys.executable, "-m", "snakemake", "-n", "-p", "--cores", "2", *CONFIGS[name]]
    proc = _run_in_empty_workdir(command, REPO)
    if proc.returncode != 0:
        raise RuntimeError(f"dry run {name} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    return proc.stdout + proc.stderr


#: runs snakemake with every planned job's params printed as one "PARAMS {json}" line
_PRINT_PARAMS = """
import json, sys
import snakemake.jobs
from snakemake.cli import main

def log_info(self, *args, **kwargs):
    params = {k: str(v) for k, v in self.params.items()}
    print("PARAMS " + json.dumps([self.rule.name, list(self.output), params], sort_keys=True))

snakemake.jobs.Job.log_info = log_info
sys.argv = ["snakemake", *sys.argv[1:]]
main()
"""


def planned_params(name: str, tree: Path) -> Counter:
    """(rule, outputs, params) of every job config `name` plans with the workflow in `tree`."""
    command = [sys.executable, "-c", _PRINT_PARAMS, "-n", "--cores", "2", *CONFIGS[name]]
    proc = _run_in_empty_workdir(command, tree)
    lines = [line for line in proc.stdout.splitlines() if line.startswith("PARAMS ")]
    if not lines:
        raise RuntimeError(f"dry run {name} in {tree} failed:\n{proc.stderr[-4000:]}")
    return Counter(lines)


def differences(name: str) -> tuple[int, list[str], list[str]]:
    """(jobs planned, jobs only in the stored plan, jobs only in the current plan)."""
    before = stored(name)
    now = Counter(normalise(dry_run(name)).splitlines())
    return (
        sum(now.values()),
        sorted((before - now).elements()),
        sorted((now - before).elements()),
    )


def _report(missing: list[str], extra: list[str], most: int) -> bool:
    """Print up to `most` lines of each side of a difference; True when there is one."""
    for line in missing[:most]:
        print(f"  - {line}")
    for line in extra[:most]:
        print(f"  + {line}")
    return bool(missing or extra)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path, metavar="DIR", help="normalise DIR/<name>.txt")
    parser.add_argument("--update", action="store_true", help="store the current plans")
    parser.add_argument(
        "--params-against", type=Path, metavar="DIR", help="compare job params with DIR's"
    )
    parser.add_argument("names", nargs="*", default=list(CONFIGS), help="plans to compare")
    args = parser.parse_args(argv)
    if args.store:
        PLANS.mkdir(exist_ok=True)
        for name in args.names:
            text = args.store.joinpath(f"{name}.txt").read_text()
            PLANS.joinpath(f"{name}.txt").write_text(normalise(text))
        return 0
    if args.update:
        for name in args.names:
            PLANS.joinpath(f"{name}.txt").write_text(normalise(dry_run(name)))
        return 0
    failed = False
    if args.params_against:
        for name in args.names:
            before = planned_params(name, args.params_against)
            now = planned_params(name, REPO)
            missing, extra = sorted((before - now).elements()), sorted((now - before).elements())
            print(f"{name} params: {sum(now.values())} jobs, {len(missing)} differ")
            failed = _report(missing, extra, 10) or failed
        return 1 if failed else 0
    for name in args.names:
        count, missing, extra = differences(name)
        print(f"{name}: {count} jobs, {len(missing)} missing, {len(extra)} new")
        failed = _report(missing, extra, 20) or failed
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
