"""Are the learning stages bit-identical across CPUs? Round 0 of a finished run, rerun natively
and with an AVX2 CPU emulated by environment variables.

    python -m studies.isa_dependence --store CLONE [--config seed=N] [--scratch DIR] \
        [--out docs/data/isa_dependence.json]
    python -m studies.isa_dependence --summary docs/data/isa_dependence.json

CLONE is a clone whose `results/<material>` holds a finished default run, with its own venv at
CLONE/.venv (its `snakemake`, `demcal` and `python` are used). The round-0 stages' shell
commands come from `snakemake -n -p --forcerun train_nn train_rf posterior --cores 2` in CLONE
(the posterior's, a checkpoint behind the reference rounds, from a dry run of its wave-0 target):
`demcal train-nn` and `demcal train-rf` of `*_round0`, `demcal candidates` of `nn_round0` and
`rf_round0` (reading the models this rerun trained), `demcal posterior` of wave 0. --config is
the run's own (default: read from the `Command:` line of CLONE/time_v.txt); the commands' seeds
are checked against the store's files. Every `--out*` path goes to a fresh folder under
--scratch and the logs too, so nothing is written into CLONE/results (its files' sizes and
mtimes are compared before and after).

The commands run, from CLONE, once per environment of VARIANTS: `machine` (the environment as
inherited, which may already force a BLAS kernel), `native` (every ISA-forcing variable
removed: each library picks its kernels for this CPU) and `avx2` (ATen, MKL, OpenBLAS and
numpy's own loops limited to AVX2). A probe records what each environment switched: torch's
CPU capability, OpenBLAS' core type (threadpoolctl), numpy's SIMD extensions, and hashes of a
few kernels' results. Compared: each rerun with the store's files (determinism on one CPU), and
`native` with `avx2`: metrics JSON numbers (timings left out), the candidate lists (same rows,
max |difference| of the four parameters, candidates coinciding within 1e-6), the posterior's
intervals (p05-p95) and verdicts. Writes --out with the CPU (studies.machine) and prints
markdown tables.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import re
import resource
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

PARAMETERS = ("restitution", "sliding_friction", "rolling_friction", "bond_number")
QUANTILES = ("p05", "p25", "p50", "p75", "p95")
DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "isa_dependence.json"
#: Variables that force a library's kernels (removed for `native`).
ISA_VARIABLES = ("ATEN_CPU_CAPABILITY", "MKL_ENABLE_INSTRUCTIONS", "MKL_DEBUG_CPU_TYPE",
                 "OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "ONEDNN_MAX_CPU_ISA",
                 "DNNL_MAX_CPU_ISA")  # fmt: skip
#: name -> the ISA variables set (None: the environment as inherited).
VARIANTS = {
    "machine": None,
    "native": {},
    "avx2": {
        "ATEN_CPU_CAPABILITY": "avx2",
        "MKL_ENABLE_INSTRUCTIONS": "AVX2",
        "OPENBLAS_CORETYPE": "Haswell",
        "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    },
}
#: The pairs compared: (reference, other).
PAIRS = (("store", "machine"), ("store", "native"), ("native", "avx2"), ("machine", "avx2"))
#: Keys of timings in the JSON outputs (not compared).
TIMING = re.compile(r"time|seconds")
COINCIDE = 1e-6
PROBE = r"""
import hashlib, json, numpy as np, threadpoolctl, torch, scipy, sklearn
def h(a):
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()[:12]
torch.set_num_threads(1)
g = torch.Generator().manual_seed(0)
a, b = torch.randn(257, 131, generator=g), torch.randn(131, 97, generator=g)
v = torch.randn(100003, generator=g)
r = np.random.default_rng(0)
x, y = r.random((300, 200)), r.random((200, 150))
simd = np.show_config(mode="dicts")["SIMD Extensions"]
print(json.dumps({
    "versions": {"torch": torch.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
                 "sklearn": sklearn.__version__},
    "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
    "blas": [{k: i.get(k) for k in ("internal_api", "prefix", "version", "architecture")}
             for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"],
    "numpy_simd_found": simd["found"],
    "hashes": {"torch_sgemm": h((a @ b).numpy()), "torch_sum": h(v.sum().numpy()),
               "torch_tanh": h(torch.tanh(v).numpy()), "numpy_dgemm": h(x @ y),
               "numpy_cholesky": h(np.linalg.cholesky(x @ x.T + 300 * np.eye(300))),
               "numpy_exp": h(np.exp(x)), "numpy_sum": h(np.sum(x, axis=0))},
}))
"""


def _tool(store: Path, name: str) -> str:
    local = store / ".venv" / "bin" / name
    return str(local) if local.exists() else name


def run_config(store: Path) -> list[str]:
    """The run's `--config` items, from the `Command:` line of the store's time_v.txt."""
    path = store / "time_v.txt"
    text = path.read_text() if path.is_file() else ""
    match = re.search(r"Command(?: being timed)?: (.*)", text)
    words = shlex.split(match[1].strip('"')) if match else []
    if "--config" not in words:
        return []
    items = []
    for word in words[words.index("--config") + 1 :]:
        if word.startswith("-"):
            break
        items.append(word)
    return items


def _dry_run(store: Path, args: list[str]) -> list[list[str]]:
    """The `Shell command:` lines of a dry run, as argument lists without their redirection."""
    done = subprocess.run([_tool(store, "snakemake"), *args], cwd=store, capture_output=True,
                          text=True)  # fmt: skip
    if done.returncode:
        sys.exit(f"snakemake dry run failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    commands = []
    for line in (done.stdout + done.stderr).splitlines():
        if line.startswith("Shell command: demcal "):
            words = shlex.split(line.removeprefix("Shell command: "))
            commands.append(words[: words.index(">")] if ">" in words else words)
    return commands


def _value(words: list[str], option: str) -> str | None:
    return words[words.index(option) + 1] if option in words else None


def round0_commands(store: Path, material: str, config: list[str]) -> dict[str, list[str]]:
    """name -> the round-0 stage's command (train_nn, train_rf, candidates_nn, candidates_rf,
    posterior)."""
    extra = ["--config", *config] if config else []
    dry = ["-n", "-p", "--forcerun", "train_nn", "train_rf", "posterior", "--cores", "2"]
    commands = _dry_run(store, dry + extra)
    wave0 = f"results/{material}/posterior/wave_0/posterior.json"
    if not any(_value(c, "--out") == wave0 for c in commands):
        # posterior runs behind the reference checkpoint: plan its wave-0 output directly
        dry = [wave0, "-n", "-p", "--forcerun", "posterior", "--cores", "2"]
        commands += _dry_run(store, dry + extra)
    found: dict[str, list[str]] = {}
    for words in commands:
        stage = words[1]
        model_out, candidates_out = _value(words, "--out-model"), _value(words, "--out-candidates")
        if stage in ("train-nn", "train-rf") and Path(model_out or "").stem.endswith("_round0"):
            found[stage.replace("-", "_")] = words
        elif stage == "candidates" and Path(candidates_out or "").stem in (
            "nn_round0",
            "rf_round0",
        ):
            found[f"candidates_{_value(words, '--kind')}"] = words
        elif stage == "posterior" and _value(words, "--out") == wave0:
            found["posterior"] = words
    names = ("train_nn", "train_rf", "candidates_nn", "candidates_rf", "posterior")
    missing = [n for n in names if n not in found]
    if missing:
        sys.exit(f"the dry runs gave no command for {missing}")
    return {n: found[n] for n in names}


def check_seeds(store: Path, commands: dict[str, list[str]]) -> None:
    """Stop unless the commands' seeds are the ones the store's files record (a wrong --config
    gives other seeds)."""
    checks = [("train_nn", "--seed", "--out-metrics", "seed"),
              ("train_rf", "--seed", "--out-metrics", "seed"),
              ("candidates_nn", "--packing-seed", "--out-json", "packing_seed"),
              ("candidates_rf", "--packing-seed", "--out-json", "packing_seed")]  # fmt: skip
    for name, option, out, key in checks:
        path = store / _value(commands[name], out)
        recorded = json.loads(path.read_text()).get(key)
        if str(recorded) != _value(commands[name], option):
            sys.exit(f"{name}: {option} {_value(commands[name], option)} but the store has "
                     f"{recorded}; pass the run's own --config")  # fmt: skip


def rewrite(commands: dict[str, list[str]], folder: Path) -> dict[str, list[str]]:
    """The commands with every --out* path under `folder` (the store's relative layout) and the
    candidates reading the models trained here."""
    moved: dict[str, str] = {}
    result = {}
    for name, words in commands.items():
        words = list(words)
        for i, word in enumerate(words[:-1]):
            if word.startswith("--out"):
                target = folder / words[i + 1]
                target.parent.mkdir(parents=True, exist_ok=True)
                moved[words[i + 1]] = str(target)
                words[i + 1] = str(target)
        if "--model" in words:
            i = words.index("--model") + 1
            if words[i] not in moved:
                sys.exit(f"{name} reads {words[i]}, which this rerun does not train")
            words[i] = moved[words[i]]
        result[name] = words
    for name, words in result.items():
        if leaked := sorted(set(words) & set(moved)):
            sys.exit(f"{name} still names the store's outputs {leaked}")
    return result


def environment(variant: str, store: Path) -> dict[str, str]:
    env = dict(os.environ)
    settings = VARIANTS[variant]
    if settings is not None:
        for key in ISA_VARIABLES:
            env.pop(key, None)
        env.update(settings)
    env["PATH"] = f"{store / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    return env


def probe(store: Path, env: dict[str, str]) -> dict:
    done = subprocess.run([_tool(store, "python"), "-c", PROBE], cwd=store, env=env,
                          capture_output=True, text=True, check=True)  # fmt: skip
    return json.loads(done.stdout.splitlines()[-1])


def run_commands(store: Path, commands: dict[str, list[str]], env: dict[str, str],
                 logs: Path) -> dict[str, dict]:  # fmt: skip
    """Run each command from the store; CPU (user + sys of the reaped process tree) and wall
    seconds per command."""
    logs.mkdir(parents=True, exist_ok=True)
    costs = {}
    for name, words in commands.items():
        local = dict(env, NUMBA_NUM_THREADS=_value(words, "--threads") or "1")
        before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
        with open(logs / f"{name}.log", "w") as log:
            done = subprocess.run([_tool(store, "demcal"), *words[1:]], cwd=store, env=local,
                                  stdout=log, stderr=subprocess.STDOUT)  # fmt: skip
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode:
            tail = (logs / f"{name}.log").read_text()[-2000:]
            sys.exit(f"{name} failed ({done.returncode}):\n{tail}")
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        costs[name] = {"cpu_s": round(cpu, 2), "wall_s": round(time.perf_counter() - start, 2),
                       "numba_threads": int(local["NUMBA_NUM_THREADS"])}  # fmt: skip
        print(f"  {name}: {cpu:.1f} s CPU", flush=True)
    return costs


def snapshot(root: Path) -> dict[str, tuple[int, int]]:
    files = {}
    for folder, _, names in os.walk(root):
        for name in names:
            path = Path(folder) / name
            stat = path.lstat()
            files[str(path.relative_to(root))] = (stat.st_size, stat.st_mtime_ns)
    return files


def outputs(commands: dict[str, list[str]], root: Path) -> dict[str, Path]:
    """The files compared, by name."""
    c = commands
    out = {
        "nn_metrics": _value(c["train_nn"], "--out-metrics"),
        "rf_metrics": _value(c["train_rf"], "--out-metrics"),
        "posterior": _value(c["posterior"], "--out"),
        "posterior_draws": _value(c["posterior"], "--out-draws"),
    }
    for kind in ("nn", "rf"):
        for part in ("candidates", "samples", "json"):
            out[f"{kind}_{part}"] = _value(c[f"candidates_{kind}"], f"--out-{part}")
    return {k: root / v for k, v in out.items()}


def _numbers(doc, prefix: str = "") -> dict[str, float]:
    """The numeric leaves of a JSON document by path, timings left out."""
    found = {}
    items = (
        doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    )
    for key, value in items:
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(key, str) and TIMING.search(key):
            continue
        if isinstance(value, bool):
            continue
        if isinstance(value, int | float):
            found[path] = float(value)
        elif value is None:
            found[path] = math.nan
        else:
            found.update(_numbers(value, path))
    return found


def _same(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is b
    return a == b or (math.isnan(a) and math.isnan(b))


def compare_json(a: Path, b: Path) -> dict:
    na, nb = _numbers(json.loads(a.read_text())), _numbers(json.loads(b.read_text()))
    keys = sorted(set(na) | set(nb))
    differing = [k for k in keys if not _same(na.get(k), nb.get(k))]
    gaps = [abs(na[k] - nb[k]) for k in differing if k in na and k in nb]
    gaps = [g for g in gaps if not math.isnan(g)]
    return {"numbers": len(keys), "differing": len(differing), "differing_keys": differing[:30],
            "max_abs_difference": max(gaps, default=0.0)}  # fmt: skip


def compare_candidates(a: Path, b: Path) -> dict:
    ta, tb = pd.read_csv(a), pd.read_csv(b)
    pa, pb = ta[list(PARAMETERS)].to_numpy(), tb[list(PARAMETERS)].to_numpy()
    same_shape = pa.shape == pb.shape
    coincide = sum(bool(np.any(np.max(np.abs(pb - row), axis=1) <= COINCIDE)) for row in pa)
    return {
        "identical_file": a.read_bytes() == b.read_bytes(),
        "same_rows": same_shape and ta.equals(tb),
        "same_parameters": same_shape and bool(np.array_equal(pa, pb)),
        "max_abs_parameter_difference": float(np.max(np.abs(pa - pb))) if same_shape else None,
        "coinciding": f"{coincide} of {len(pa)}",
        "coinciding_count": coincide,
        "count": [len(pa), len(pb)],
    }


def compare_posterior(a: Path, b: Path) -> dict:
    da, db = json.loads(a.read_text()), json.loads(b.read_text())
    gaps = {p: max(abs(da["intervals"][p][q] - db["intervals"][p][q]) for q in QUANTILES)
            for p in PARAMETERS}  # fmt: skip
    va = {p: da["verdicts"][p]["verdict"] for p in PARAMETERS}
    vb = {p: db["verdicts"][p]["verdict"] for p in PARAMETERS}
    return {"max_abs_interval_difference": gaps, "verdicts_same": va == vb,
            "numbers": compare_json(a, b)}  # fmt: skip


def compare(files: dict[str, dict[str, Path]], first: str, second: str) -> dict:
    a, b = files[first], files[second]
    result = {key: compare_json(a[key], b[key]) for key in ("nn_metrics", "rf_metrics")}
    for kind in ("nn", "rf"):
        result[f"{kind}_candidates"] = compare_candidates(a[f"{kind}_candidates"],
                                                          b[f"{kind}_candidates"])  # fmt: skip
        result[f"{kind}_candidates"]["json"] = compare_json(a[f"{kind}_json"], b[f"{kind}_json"])
        result[f"{kind}_candidates"]["samples_identical"] = (
            a[f"{kind}_samples"].read_bytes() == b[f"{kind}_samples"].read_bytes()
        )
    result["posterior"] = compare_posterior(a["posterior"], b["posterior"])
    result["posterior"]["draws_identical"] = (
        a["posterior_draws"].read_bytes() == b["posterior_draws"].read_bytes()
    )
    return result


def figures(paths: dict[str, Path]) -> dict:
    """The figures of one set of outputs."""
    nn, rf = (
        json.loads(paths["nn_metrics"].read_text()),
        json.loads(paths["rf_metrics"].read_text()),
    )
    post = json.loads(paths["posterior"].read_text())
    keys = ("test_mae", "test_rmse", "validation_mae", "mae")
    doc = {
        "nn": {k: nn.get(k) for k in keys} | {"architecture": nn.get("architecture")},
        "rf": {k: rf.get(k) for k in keys},
        "intervals": {p: {q: post["intervals"][p][q] for q in QUANTILES} for p in PARAMETERS},
        "verdicts": {p: post["verdicts"][p]["verdict"] for p in PARAMETERS},
    }
    for kind in ("nn", "rf"):
        table = pd.read_csv(paths[f"{kind}_candidates"])
        doc[f"{kind}_candidates"] = table[list(PARAMETERS)].to_numpy().tolist()
    return doc


def _differ(c: dict) -> str:
    if not c["differing"]:
        return "identical"
    return f"{c['differing']} of {c['numbers']} differ, max {c['max_abs_difference']:.2g}"


def _cell(pair: dict, row: str) -> str:
    if row in ("nn_metrics", "rf_metrics"):
        return _differ(pair[row])
    if row.endswith("_candidates"):
        c = pair[row]
        gap = c["max_abs_parameter_difference"]
        gap = "-" if gap is None else "0" if gap == 0 else f"{gap:.3g}"
        return f"{c['coinciding']}; max diff {gap}"
    if row.endswith("_selection"):
        return _differ(pair[row.replace("selection", "candidates")]["json"])
    if row.endswith("_samples"):
        same = pair[row.replace("samples", "candidates")]["samples_identical"]
        return "identical" if same else "differ"
    post = pair["posterior"]
    if row == "posterior_numbers":
        return _differ(post["numbers"])
    gap = max(post["max_abs_interval_difference"].values())
    verdicts = "same verdicts" if post["verdicts_same"] else "other verdicts"
    return f"max diff {gap:.2g}; {verdicts}" if gap else f"identical; {verdicts}"


def print_tables(doc: dict) -> None:
    pairs = doc["comparisons"]
    print("\n| compared | " + " | ".join(pairs) + " |\n|---|" + "---|" * len(pairs))
    labels = {"nn_metrics": "NN metrics JSON (numbers)",
              "nn_candidates": "NN candidates coinciding within 1e-6",
              "nn_selection": "NN candidates JSON (numbers)",
              "nn_samples": "NN samples CSV (the DEM runs' inputs)",
              "rf_metrics": "RF metrics JSON (numbers)",
              "rf_candidates": "RF candidates coinciding within 1e-6",
              "rf_selection": "RF candidates JSON (numbers)",
              "rf_samples": "RF samples CSV (the DEM runs' inputs)",
              "posterior": "posterior p05-p95 (4 parameters), verdicts",
              "posterior_numbers": "posterior JSON (numbers)"}  # fmt: skip
    for row, label in labels.items():
        print(f"| {label} | " + " | ".join(_cell(p, row) for p in pairs.values()) + " |")
    runs = doc["runs"]
    print("\n| | " + " | ".join(runs) + " |\n|---|" + "---|" * len(runs))
    print("| ISA variables set | " + " | ".join(
        " ".join(f"{k}={v}" for k, v in r["isa_variables"].items()) or "none"
        for r in runs.values()) + " |")  # fmt: skip
    print("| torch capability | " + " | ".join(
        r["probe"]["torch_cpu_capability"] for r in runs.values()) + " |")  # fmt: skip
    print("| OpenBLAS core | " + " | ".join(
        "/".join(b["architecture"] or "?" for b in r["probe"]["blas"]) for r in runs.values())
        + " |")  # fmt: skip
    print("| numpy SIMD | " + " | ".join(
        " ".join(r["probe"]["numpy_simd_found"]) for r in runs.values()) + " |")  # fmt: skip
    print("| NN test MAE (deg) | " + " | ".join(
        f"{r['figures']['nn']['test_mae']!r}" for r in runs.values()) + " |")  # fmt: skip
    print("| RF test MAE (deg) | " + " | ".join(
        f"{r['figures']['rf']['test_mae']!r}" for r in runs.values()) + " |")  # fmt: skip
    for name in next(iter(runs.values()))["costs"]:
        print(f"| CPU s {name} | " + " | ".join(
            f"{r['costs'][name]['cpu_s']:.1f}" for r in runs.values()) + " |")  # fmt: skip


def _portable(words: list[str], folder: Path, variant: str) -> str:
    return shlex.join(w.replace(str(folder), f"<scratch>/{variant}") for w in words)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path, help="a finished run's clone")
    parser.add_argument("--material", default="limestone")
    parser.add_argument("--config", nargs="*", help="the run's --config (default: time_v.txt's)")
    parser.add_argument(
        "--scratch", type=Path, default=Path(tempfile.gettempdir()) / "isa_dependence"
    )
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--out", type=Path, default=DATA)
    parser.add_argument("--summary", type=Path, help="reprint the tables of this data file")
    args = parser.parse_args(argv)
    if args.summary is not None:
        print_tables(json.loads(args.summary.read_text()))
        return 0
    if args.store is None:
        parser.error("--store is required (unless --summary)")
    store = args.store.resolve()
    config = run_config(store) if args.config is None else args.config
    commands = round0_commands(store, args.material, config)
    check_seeds(store, commands)
    results = store / "results"
    before = snapshot(results)
    args.scratch.mkdir(parents=True, exist_ok=True)
    files = {"store": outputs(commands, store)}
    runs = {}
    for variant in args.variants:
        folder = Path(tempfile.mkdtemp(prefix=f"{variant}_", dir=args.scratch)).resolve()
        env = environment(variant, store)
        isa = {k: env[k] for k in ISA_VARIABLES if k in env}
        print(f"{variant}: {' '.join(f'{k}={v}' for k, v in isa.items()) or 'no ISA variables'}"
              f" -> {folder}", flush=True)  # fmt: skip
        rewritten = rewrite(commands, folder)
        report = probe(store, env)
        costs = run_commands(store, rewritten, env, folder / "logs")
        files[variant] = outputs(commands, folder)
        runs[variant] = {
            "isa_variables": isa,
            "probe": report,
            "costs": costs,
            "commands": {n: _portable(w, folder, variant) for n, w in rewritten.items()},
            "figures": figures(files[variant]),
        }
    after = snapshot(results)
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    pairs = [(a, b) for a, b in PAIRS if a in files and b in files]
    from studies.machine import cpu_record

    words = [store.name if Path(a).resolve() == store else a for a in argv]
    doc = {
        "command": "python -m studies.isa_dependence " + shlex.join(words),
        "date": datetime.date.today().isoformat(),
        "cpu": cpu_record(),
        "store": store.name,
        "material": args.material,
        "config": config,
        "store_results_unchanged": not changed,
        "store_results_changed": changed[:20],
        "commands": {n: shlex.join(w) for n, w in commands.items()},
        "store_figures": figures(files["store"]),
        "runs": runs,
        "comparisons": {f"{a} vs {b}": compare(files, a, b) for a, b in pairs},
    }
    # where the store and the scratch folders lay on the machine is not part of the evidence
    text = json.dumps(doc, indent=1, default=str) + "\n"
    text = text.replace(str(args.scratch.resolve()), "<scratch>").replace(str(store), store.name)
    args.out.write_text(text)
    print_tables(doc)
    if changed:
        print(f"WARNING: {len(changed)} files under the store's results changed", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
