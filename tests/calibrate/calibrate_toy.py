"""Calibration test helpers: a toy forward model in place of the DEM, contract-valid results."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.tables.samples import read_sample_file

TARGET = 33.0
DEFAULT_BOX = ParameterRanges((0.5, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0))


def toy_aor(theta: np.ndarray) -> np.ndarray:
    """AoR = 20 + 10 mu_s + 15 mu_r; AoR = 33 holds on the ridge 10 mu_s + 15 mu_r = 13."""
    theta = np.atleast_2d(theta)
    return 20.0 + 10.0 * theta[:, 1] + 15.0 * theta[:, 2]


def result_record(
    params: dict, seed: int, aor: float | None, status: str = "ok", reason: str = ""
) -> dict:
    ok = status == "ok"
    return {
        "format": "demcal-heap-result/1",
        "status": status,
        "reason": reason,
        "phase": "done" if ok else "settle",
        "parameters": {p: float(params[p]) for p in PARAMETERS},
        "seed": int(seed),
        "aor": aor if ok else None,
        "aor_first": aor if ok else None,
        "aor_profile": (aor - 0.5) if ok else None,
        "particles_inserted": 300,
        "particles_kept": 250 if ok else 0,
        "sim_time": {"fill": 0.1, "settle": 0.05, "measure": 0.02, "total": 0.17},
        "wall_time": 1.5,
        "particle_timesteps_per_second": 1e6,
        "material": {"name": "toy", "path": "toy.yaml"},
        "heap_config": {"size_factor": 1},
        "demcal_version": "0.1.0",
    }


def run_toy(samples_csv: Path, out_dir: Path, fail_runs: tuple[int, ...] = ()) -> list[Path]:
    """'Run' each sample row with the toy model and write one result file per row."""
    samples = read_sample_file(samples_csv)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for _, row in samples.iterrows():
        run = int(row["run"])
        aor = float(toy_aor(row[list(PARAMETERS)].to_numpy(dtype=float))[0])
        record = (
            result_record(row, int(row["seed"]), None, "unstable", "overlap > 0.5 d")
            if run in fail_runs
            else result_record(row, int(row["seed"]), aor)
        )
        path = out_dir / f"run_{run}.json"
        path.write_text(json.dumps(record))
        paths.append(path)
    return paths


def table_frame(theta: np.ndarray, aor: np.ndarray) -> pd.DataFrame:
    """Minimal in-memory table (as read_table returns) for the core functions."""
    frame = pd.DataFrame(theta, columns=list(PARAMETERS))
    frame.insert(0, "run", np.arange(len(theta)))
    frame["status"] = np.where(np.isfinite(aor), "ok", "unstable")
    frame["reason"] = np.where(np.isfinite(aor), "", "overlap > 0.5 d")
    frame["aor"] = aor
    return frame
