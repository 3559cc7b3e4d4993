"""Heap + drum report inputs, written by the real stage code (`run_iteration` on two observables,
`build_state`, `summarize`, `validation_table` with a drum target).

The heap is the toy of `world.py` (target T_CAL at f = 8); a toy drum reads
DRUM_AOR = 30 + 6 mu_s + 8 mu_r + Bo (+ seed noise). The validations are hand-made so that the
heap error alone and the larger of both errors rank their candidates differently.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from demcal.calibrate.stages import ObservableTargets
from demcal.parameters import PARAMETERS
from demcal.tables import TABLE_COLUMNS, by_observable, write_table
from demcal.validation import validation_samples, validation_table
from tests.report.world import F_CAL, T_CAL, TOL, gl_study, table, toy_aor, write_json

DRUM = 38.5  # drum target (the measured drum AoR; no scale shift)
T = T_CAL

# GL validation, 2 seeds each: (heap AoR per seed, drum AoR per seed); None = timed out
GL_CANDIDATES = {
    "A": ([T + 0.0, T + 0.1], [DRUM + 0.7, DRUM + 0.9]),  # heap 0.05, drum 0.80 -> 0.80
    "B": ([T + 0.2, T + 0.4], [DRUM + 0.2, DRUM + 0.4]),  # 0.30, 0.30 -> 0.30
    "C": ([T + 0.5, T + 0.5], [DRUM - 0.2, DRUM + 0.0]),  # 0.50, 0.10 -> 0.50
    "D": ([T + 0.1, T + 0.1], [DRUM + 1.4, DRUM + 1.6]),  # drum off by 1.5: not valid
    "E": ([T + 0.0, T + 0.0], [DRUM + 0.0, None]),  # a drum seed timed out: not valid
}
# NN validation (the surrogates' validations will carry the same drum fields)
NN_CANDIDATES = {
    "N0": ([T + 0.1, T + 0.1], [DRUM - 0.3, DRUM - 0.1]),  # 0.10, 0.20 -> 0.20: the best
    "N1": ([T + 0.0, None], [DRUM + 0.0, DRUM + 0.1]),  # a heap seed timed out
    "N2": ([T + 0.2, T + 0.3], [None, None]),  # both drum seeds timed out
}


def toy_drum(theta: np.ndarray, seeds) -> np.ndarray:
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    clean = 30 + 6 * theta[:, 1] + 8 * theta[:, 2] + theta[:, 3]
    noise = [
        np.random.default_rng([int(s), 7, int(1e6 * t.sum())]).normal(0, 0.3)
        for t, s in zip(theta, seeds, strict=True)
    ]
    return clean + np.asarray(noise)


def drum_table(theta, seeds, aor, drum_aor, failed=(), drum_failed=()) -> pd.DataFrame:
    """An AoR table of heap and drum runs; `failed` heap runs and `drum_failed` drum runs time
    out (an AoR of None / NaN is a timeout too)."""
    frame = table(theta, seeds, aor, failed)
    n = len(frame)
    drum = np.array([np.nan if a is None else a for a in drum_aor], dtype=float)
    bad = np.isin(np.arange(n), drum_failed) | ~np.isfinite(drum)
    frame["drum_status"] = np.where(bad, "timeout", "ok")
    frame["drum_reason"] = np.where(bad, "max_sim_time reached", "")
    drum = np.where(bad, np.nan, drum)
    frame["drum_aor"], frame["drum_aor_std"] = drum, np.where(bad, np.nan, 0.4)
    frame["drum_aor_profile"] = drum - 0.3
    frame["drum_sim_time"], frame["drum_wall_time"] = 5.0, 13.5
    return frame.loc[:, [*TABLE_COLUMNS, *by_observable("drum_aor").table_columns]]


def gl_drum_study(root: Path, iterations: int = 2, n: int = 12) -> dict:
    """A heap + drum GrainLearning study: iteration 0 has a heap timeout (run 5) and a drum
    timeout (run 7), iteration 1 a run that timed out in both tests (run 3)."""
    obs = ObservableTargets(("heap_aor", "drum_aor"), np.array([T_CAL, DRUM]), np.ones(2))
    failures = [((5,), (7,)), ((3,), (3,))]

    def make_table(k, theta, seeds):
        heap_failed, drum_failed = failures[k]
        aor, drum = toy_aor(theta, seeds), toy_drum(theta, seeds)
        return drum_table(theta, seeds, aor, drum, heap_failed, drum_failed)

    return gl_study(root, iterations, n, make_table, obs)


def candidates(names, mu_s0: float) -> pd.DataFrame:
    """Distinct candidates, one per name (mu_s steps of 0.05 from mu_s0)."""
    k = len(names)
    return pd.DataFrame(
        {
            "candidate": np.arange(k),
            "restitution": 0.8,
            "sliding_friction": mu_s0 + 0.05 * np.arange(k),
            "rolling_friction": 0.2,
            "bond_number": 0.3,
            "name": list(names),
        }
    )


def drum_validation(path: Path, spec: dict, method: str, mu_s0: float, extra: dict, seed0: int):
    """validation_table (drum target DRUM) of the hand-made runs `spec`: table CSV + JSON."""
    cands = candidates(spec, mu_s0)
    samples = validation_samples(cands, 2, seed0)
    heap = [a for h, _ in spec.values() for a in h]
    drum = [a for _, d in spec.values() for a in d]
    heap = np.array([np.nan if a is None else a for a in heap], dtype=float)
    t = drum_table(samples[list(PARAMETERS)].to_numpy(), samples["seed"], heap, drum)
    table_path = path.parent.parent / "tables" / f"{path.stem}.csv"
    write_table(table_path, t)
    _, summary = validation_table(cands, t, T_CAL, TOL, method, drum_target=DRUM)
    data = summary | {"scale": F_CAL, "table": str(table_path), **extra}
    return write_json(path, data), data


def build_drum_world(root: Path) -> dict:
    m = root / "results" / "limestone_drum"
    gl = gl_drum_study(m)
    gl_val, gl_val_data = drum_validation(
        m / "gl_default" / "validation" / "validation.json",
        GL_CANDIDATES,
        "grainlearning",
        0.3,
        {"study": "gl_default"},
        2000,
    )
    nn_val, nn_val_data = drum_validation(
        m / "surrogate" / "validation" / "nn_round0.json",
        NN_CANDIDATES,
        "nn",
        0.7,
        {"study": "surrogate", "round": 0},
        3000,
    )
    return {
        "root": root,
        "gl": gl,
        "gl_validation": gl_val,
        "gl_validation_data": gl_val_data,
        "nn_validation": nn_val,
        "nn_validation_data": nn_val_data,
    }
