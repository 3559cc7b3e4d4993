"""Do the combinations a target-scale calibration delivers hold where the twin was measured?

Issue 31, item 4, second half. A twin (`studies.coverage measure --scale 30`) is a truth whose
"measurement" is the mean AoR of its heaps at f = 30. For each twin this study runs what the
workflow runs after its posterior when `heap.target_scale` is that scale and `check_scale` is
on, with the same `demcal` commands and options (`demcal.plan.options`, from
config/config.yaml with the schema's defaults; the time step and check interval of the
store's own runs):

1. the reference rounds: `demcal reference-candidates` on a finished default run's cheap-scale
   runs (--store: its validation files and calibration tables), reruns of the candidates at
   the reference scale (`demcal heap`, `demcal aggregate`) and `demcal reference-verdict`,
   which judges each combination by its AoR continued to the target scale; round 1 only when
   round 0 did not converge (reference.rounds);
2. the direct check: `demcal check-scale-samples` (the best `--check-combinations`, the
   recommended one first) rerun at the target scale with check_scale.replicates seeds.

A twin passes when the checked combination's f = 30 seed mean lies within reference.tolerance
of the twin's measurement. Deviations from a whole workflow run, for cost: the cheap-scale
runs are the default run's (the calibration iterations, surrogates and refinement waves are
not redone for the twin's value, so the pool was aimed at 33 deg at f = 15), and by default
only the recommended combination is checked (the workflow checks check_scale.combinations = 2;
--check-replicates sets its seeds in place of check_scale.replicates = 2).
Every run goes through the study's run cache and every step's file is kept, so an interrupted
study resumes where it stopped. The rows already in --json (same store, scale and tolerance)
are kept for the truths not named in --truths, so the study can grow a few twins at a time.

    python -m studies.twin_rerun --store <clone>/results/limestone \\
        --twins docs/data/large_twins --truths 0 1 --check-combinations 2 \\
        --check-replicates 1 --jobs 2 --out results/twin_rerun --json docs/data/twin_rerun.json
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import yaml
from snakemake.utils import validate

from demcal import plan, schemas
from demcal.cli.heap import SETTING_OPTIONS as HEAP_SETTINGS
from demcal.parameters import PARAMETERS
from demcal.plan import targets
from demcal.plan.sizes import LARGE_STUDY, stable_seed
from demcal.scale.check import checked_aor
from studies.coverage import run_table

#: what a round file says of a combination, kept beside its direct check
JUDGED = ("reference_aor_mean", "reference_aor_std", "target_aor_mean", "target_aor_sd", "valid")


def study_config(path: Path, target_scale: float) -> dict:
    """The workflow config at `path` with the schema's defaults, the target and the check at
    `target_scale`."""
    config = yaml.safe_load(path.read_text())
    validate(config, str(schemas.SCHEMA_DIR / "config.schema.yaml"))
    config["heap"]["target_scale"] = target_scale
    config["check_scale"].update(enabled=True, size_factor=target_scale)
    return config


def store_protocol(store: Path) -> dict:
    """The time step and rest-check interval of the store's runs (its first GrainLearning
    run's heap_config): the twin's reference rounds and checks step as the pool they continue,
    whatever config/config.yaml now chooses."""
    run = min(store.glob("gl_*/runs/*/run_*.json"))
    settings = json.loads(run.read_text())["heap_config"]
    return {key: settings[key] for key in ("dt_fraction", "check_interval")}


def store_inputs(config: dict, store: Path) -> tuple[list[Path], list[Path]]:
    """The reference stage's inputs in a finished run's store (results/<material>), as the
    workflow lists them (`demcal.plan.targets`): the validation files and the cheap-scale
    tables (the calibration iterations' and the surrogates', not the waves')."""
    material, root = store.name, store.parent.parent

    def iterations_of(attempt: str) -> list[int]:  # the ones the finished run made
        tables = (store / f"gl_{attempt}" / "tables").glob("iter_*.csv")
        return sorted(int(p.stem.removeprefix("iter_")) for p in tables)

    validations = targets.gl_validations(config, material) + targets.sur_validations(
        config, material
    )
    tables = targets.calibration_tables(config, material, iterations_of)
    return [root / p for p in validations], [root / p for p in tables]


def twin_measurements(twins: Path) -> pd.DataFrame:
    """Per twin whose runs all finished ok: its parameters, measured AoR (seed mean), seeds."""
    runs = run_table(twins)
    ok = runs.groupby("truth").filter(lambda g: (g["status"] == "ok").all())
    measured = ok.groupby("truth")["aor"].agg(measured="mean", seeds="count")
    truths = pd.read_csv(twins / "truths.csv", index_col="truth")[list(PARAMETERS)]
    return truths.join(measured, how="inner")


def _shell(command: str) -> None:
    subprocess.run(shlex.split(command), check=True)


def _heap_runs(material: Path, samples: Path, folder: Path, options: str, cache: Path,
               jobs: int) -> list[Path]:  # fmt: skip
    """Every run of a sample file (finished ones kept), `jobs` at a time; their result files."""
    folder.mkdir(parents=True, exist_ok=True)
    outputs = [folder / f"run_{i}.json" for i in range(len(pd.read_csv(samples)))]
    todo = [
        f"demcal heap --material {material} --samples {samples} --run {i} {options}"
        f" --threads 1 --cache-dir {cache} --out {out} --quiet"
        for i, out in enumerate(outputs)
        if not out.is_file()
    ]
    with ThreadPoolExecutor(jobs) as pool:
        list(pool.map(_shell, todo))
    return outputs


def _aggregate(samples: Path, runs: list[Path], table: Path) -> None:
    results = " ".join(map(str, runs))
    _shell(f"demcal aggregate --samples {samples} --results {results} --out {table}")


def rerun_twin(args, config: dict, truth: int, measured: float) -> dict:
    """The reference rounds and the direct check of one twin; its row of the study."""
    folder = args.out / f"truth_{truth}"
    folder.mkdir(parents=True, exist_ok=True)
    material = folder / "material.yaml"
    text = yaml.safe_load(args.material.read_text())
    material.write_text(yaml.safe_dump({**text, "measured_aor": round(float(measured), 3)}))
    validations, tables = store_inputs(config, args.store)
    cache = args.out / "run_cache"
    reference_heap = plan.options.heap_options(config, "reference", HEAP_SETTINGS)
    rounds: list[Path] = []
    for j in range(config["reference"]["rounds"]):
        candidates, samples = folder / f"candidates_{j}.csv", folder / f"samples_{j}.csv"
        previous = plan.options.command_options({"--previous": rounds})
        if not samples.is_file():
            _shell(
                f"demcal reference-candidates --material {material} --round {j}"
                f" --validations {' '.join(map(str, validations))}"
                f" --tables {' '.join(map(str, tables))} {previous}"
                f" {plan.options.reference_candidates_options(config)}"
                f" --packing-seed {stable_seed(config, 'twin-rerun', truth, j)}"
                f" --out-candidates {candidates} --out-samples {samples}"
            )
        runs = _heap_runs(material, samples, folder / f"round_{j}", reference_heap, cache,
                          args.jobs)  # fmt: skip
        table, verdict = folder / f"round_{j}.csv", folder / f"round_{j}.json"
        _aggregate(samples, runs, table)
        _shell(
            f"demcal reference-verdict --material {material} --round {j}"
            f" --candidates {candidates} --table {table} {previous}"
            f" --calibration-tables {' '.join(map(str, tables))}"
            f" {plan.options.reference_verdict_options(config)} --out {verdict}"
        )
        rounds.append(verdict)
        if json.loads(verdict.read_text())["converged"]:
            break
    samples, planned = folder / "check_samples.csv", folder / "check_samples.new.csv"
    _shell(
        f"demcal check-scale-samples --references {' '.join(map(str, rounds))}"
        f" --combinations {args.check_combinations}"
        f" --replicates {args.check_replicates or config['check_scale']['replicates']}"
        f" --packing-seed {stable_seed(config, 'twin-rerun-check', truth)} --out {planned}"
    )
    # run i of the check is a file: another plan would pair old runs with new rows
    if samples.is_file() and samples.read_text() != planned.read_text():
        sys.exit(f"{samples}: planned with other --check-combinations / --check-replicates")
    planned.replace(samples)
    large_heap = plan.options.heap_options(config, LARGE_STUDY, HEAP_SETTINGS)
    runs = _heap_runs(material, samples, folder / "check", large_heap, cache, args.jobs)
    table = folder / "check.csv"
    _aggregate(samples, runs, table)
    tolerance = config["reference"]["tolerance"]
    last = json.loads(rounds[-1].read_text())
    checked = checked_aor(pd.read_csv(table), config["check_scale"]["size_factor"])
    judged = {
        tuple(c[p] for p in PARAMETERS): c
        for r in rounds
        for c in json.loads(r.read_text())["combinations"]
    }
    for combination in checked:
        mean = combination["aor_mean"]
        combination["error"] = None if mean is None else mean - measured
        combination["holds"] = mean is not None and abs(mean - measured) <= tolerance
        # what the round expected there: the continuation of its f = 8 and 15 seed means
        round_row = judged[tuple(combination["parameters"][p] for p in PARAMETERS)]
        combination.update({k: round_row.get(k) for k in JUDGED})
    return {
        "truth": truth,
        "measured_aor": measured,
        "rounds": len(rounds),
        "valid_at_target": last["valid_so_far"],
        "reference_dem_runs": sum(len(pd.read_csv(r.with_suffix(".csv"))) for r in rounds),
        "checked": checked,
        "recommended_holds": bool(checked and checked[0]["holds"]),
        # CPU seconds of each direct-check run, in sample order: what a large heap costs
        "check_cpu_seconds": [json.loads(run.read_text()).get("cpu_time") for run in runs],
    }


def merged_rows(earlier: dict | None, summary: dict, rows: list[dict]) -> list[dict]:
    """`rows` and the rows of an earlier study file (`earlier`, its JSON) of the same store,
    scale and tolerance for the truths not rerun, in truth order: the study grows a few twins
    at a time, and a rerun twin replaces its old row."""
    same = earlier is not None and all(
        earlier["summary"][key] == summary[key] for key in ("store", "scale", "tolerance")
    )
    rerun = {r["truth"] for r in rows}
    kept = [r for r in earlier["twins"] if r["truth"] not in rerun] if same else []
    return sorted(kept + rows, key=lambda r: r["truth"])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--store", type=Path, required=True, help="a finished run's results/<material>")
    p.add_argument("--twins", type=Path, required=True)
    p.add_argument("--truths", type=int, nargs="*", help="default: every twin measured ok")
    p.add_argument("--material", type=Path, default=Path("config/materials/limestone.yaml"))
    p.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    p.add_argument("--scale", type=float, default=30.0, help="the twins' measurement scale")
    p.add_argument("--check-combinations", type=int, default=1)
    p.add_argument("--check-replicates", type=int, help="default: check_scale.replicates")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--json", type=Path, required=True)
    args = p.parse_args()
    args.scale = int(args.scale) if args.scale.is_integer() else args.scale  # as the twins ran
    config = study_config(args.config, args.scale)
    config["heap"].update(store_protocol(args.store))
    twins = twin_measurements(args.twins)
    chosen = twins.index if args.truths is None else args.truths
    new_rows = [rerun_twin(args, config, int(t), float(twins.loc[t, "measured"])) for t in chosen]
    summary = {
        "store": "/".join(args.store.parts[-3:]),
        "scale": args.scale,
        "tolerance": config["reference"]["tolerance"],
    }
    earlier = json.loads(args.json.read_text()) if args.json.is_file() else None
    rows = merged_rows(earlier, summary, new_rows)
    summary.update(twins=len(rows), recommended_holds=sum(r["recommended_holds"] for r in rows))
    print(json.dumps(summary))
    for r in rows:
        c = r["checked"][0]
        print(f"truth {r['truth']}: measured {r['measured_aor']:.2f}, checked {c['aor_mean']}"
              f" ({c['seeds']} seeds), holds {r['recommended_holds']}")  # fmt: skip
    args.json.write_text(json.dumps({"summary": summary, "twins": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
