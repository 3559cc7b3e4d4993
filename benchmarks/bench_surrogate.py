"""Surrogate benchmark: NN search and RF training time, grid prediction time and peak memory.

Synthetic AoR tables (AoR = 20 + 10 mu_s + 15 mu_r + 5 Bo - 2 e + N(0, 0.5^2)) of the given row
counts stand in for DEM results, split 70/15/15. Each grid evaluation runs in a fresh process so
its peak RSS (VmHWM after resetting it via /proc/self/clear_refs, minus the RSS after loading
the model) and tracemalloc peak (NumPy buffers) belong to the grid alone. The grid is screened
with the cheap prediction (NN: best ensemble member; RF: forest mean); the uncertainty (NN:
ensemble spread; RF: spread of the trees) is then computed on the kept points only.

    python -m benchmarks.bench_surrogate --rows 100 600 --search-size 12 --threads 1
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import tempfile
import time
import tracemalloc
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from demcal.parameters import ParameterRanges
from demcal.surrogate.dataset import Dataset, split_arrays
from demcal.surrogate.grid import evaluate_grid
from demcal.surrogate.models import load_surrogate
from demcal.surrogate.nn import search_nn
from demcal.surrogate.rf import train_rf
from demcal.surrogate.settings import NNSettings, RFSettings

RANGES = ParameterRanges((0.5, 1e-5, 1e-5, 1e-5), (1.0, 1.0, 1.0, 1.0))
EXTRA = {"lower": list(RANGES.lower), "upper": list(RANGES.upper)}


def synthetic(rows: int, seed: int = 0) -> Dataset:
    rng = np.random.default_rng(seed)
    x = rng.random((rows, 4))
    p = RANGES.from_unit(x)
    y = 20 + 10 * p[:, 1] + 15 * p[:, 2] + 5 * p[:, 3] - 2 * p[:, 0] + rng.normal(0, 0.5, rows)
    return Dataset(*split_arrays(x, y, seed), RANGES, {}, ())


def _rss_kb(field: str) -> float:
    """VmRSS (current) or VmHWM (peak since the last reset) of this process, in kB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return float(line.split()[1])
    return float("nan")


def _reset_peak_rss() -> None:
    """Linux: writing 5 to clear_refs resets VmHWM, so the peak that follows is the grid's."""
    Path("/proc/self/clear_refs").write_text("5")


def grid_job(kind: str, model_path: str, n: int, threads: int, keep: int) -> dict:
    """Runs in a child process: load the model, then evaluate the n^4 grid and score the kept
    points (mean and uncertainty)."""
    model, _, _ = load_surrogate(kind, model_path, threads)
    model.predict_with_std(np.zeros((2, 4)))  # warm-up allocations are not the grid's
    base_kb = _rss_kb("VmRSS")
    _reset_peak_rss()
    tracemalloc.start()
    grid = evaluate_grid(model.screen, n, 33.0, tolerances=[0.25, 0.5, 1.0, 2.0], keep=keep)
    t0 = time.perf_counter()
    model.predict_with_std(grid.points())
    scoring = time.perf_counter() - t0
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    peak_kb = _rss_kb("VmHWM")
    return {
        "kind": kind,
        "n": n,
        "points": grid.size,
        "seconds": grid.seconds,
        "kept": len(grid.index),
        "uncertainty_seconds": scoring,
        "rss_before_mb": base_kb / 1024,
        "rss_peak_mb": peak_kb / 1024,
        "rss_growth_mb": (peak_kb - base_kb) / 1024,
        "ru_maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "tracemalloc_peak_mb": traced_peak / 2**20,
        "within_1deg": grid.count_within(1.0),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, nargs="+", default=[100, 600])
    parser.add_argument("--search-size", type=int, default=12)
    parser.add_argument("--ensemble-size", type=int, default=5)
    parser.add_argument("--n-trees", type=int, default=200)
    parser.add_argument("--keep", type=int, default=50_000)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", help="JSON file for the numbers")
    args = parser.parse_args()
    results = {
        "date": time.strftime("%Y-%m-%d %H:%M %Z"),
        "machine": platform.platform(),
        "cpus": os.cpu_count(),
        "load_before": os.getloadavg(),
        "threads": args.threads,
        "runs": [],
    }
    spawn = get_context("spawn")
    with tempfile.TemporaryDirectory() as tmp:
        for rows in args.rows:
            data = synthetic(rows)
            nn_settings = NNSettings.from_values(
                {"search_size": args.search_size, "ensemble_size": args.ensemble_size}
            )
            nn_model, nn_metrics = search_nn(data, nn_settings, seed=0, threads=args.threads)
            rf_settings = RFSettings.from_values({"n_trees": args.n_trees})
            rf_model, rf_metrics = train_rf(data, rf_settings, seed=0, threads=args.threads)
            nn_path, rf_path = Path(tmp) / f"nn{rows}.pt", Path(tmp) / f"rf{rows}.joblib"
            nn_model.save(nn_path, EXTRA)
            rf_model.save(rf_path, EXTRA)
            per_model = [row["train_time"] for row in nn_metrics["search"]]
            grids = []
            for kind, path, n in (("nn", nn_path, 30), ("rf", rf_path, 38)):
                with ProcessPoolExecutor(1, mp_context=spawn) as pool:
                    grids.append(
                        pool.submit(grid_job, kind, str(path), n, args.threads, args.keep).result()
                    )
            run = {
                "rows": rows,
                "nn_search_size": args.search_size,
                "nn_search_seconds": nn_metrics["training_time"],
                "nn_per_model_mean_s": float(np.mean(per_model)),
                "nn_per_model_max_s": float(np.max(per_model)),
                "nn_best": nn_metrics["architecture"],
                "nn_ensemble": len(nn_model.members),
                "nn_test_mae": nn_metrics["test_mae"],
                "rf_trees": args.n_trees,
                "rf_train_seconds": rf_metrics["training_time"],
                "rf_test_mae": rf_metrics["test_mae"],
                "grids": grids,
            }
            results["runs"].append(run)
            print(json.dumps(run), flush=True)
    results["load_after"] = os.getloadavg()
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(json.dumps({k: v for k, v in results.items() if k != "runs"}))


if __name__ == "__main__":
    main()
