"""The per-iteration filter state (JSON): what an iteration computed and what comes next."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.calibrate.grainlearning import FilterSettings, IterationResult, posterior_moments
from demcal.calibrate.mixture import Mixture
from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS, ParameterRanges

STATE_FORMAT = "demcal-gl-state/1"

_BRACKET_NOTES = {
    "inside": "ESS target met inside the bracket",
    "upper": "ESS target unreachable: even the upper bound gives a smaller ESS; upper bound taken",
    "lower": "ESS target unreachable: even sigma_min gives a larger ESS (the observables do not "
    "discriminate the samples); sigma_min taken, not counted as converged",
}


def _sample_record(table: pd.DataFrame, i: int, target: float, weight: float) -> dict:
    row = table.iloc[i]
    return {
        "run": int(row["run"]),
        "parameters": {p: float(row[p]) for p in PARAMETERS},
        "aor": float(row["aor"]),
        "abs_error": float(abs(row["aor"] - target)),
        "weight": float(weight),
    }


def build_state(
    *,
    material: str,
    attempt: str,
    iteration: int,
    table_path: str | os.PathLike,
    table: pd.DataFrame,
    target: float,
    ranges: ParameterRanges,
    settings: FilterSettings,
    result: IterationResult,
    seed: int,
    packing_seed: int,
    next_samples_path: str | os.PathLike,
) -> dict:
    """The JSON-ready state of iteration `iteration` (see docs/calibration.md for every key)."""
    theta = table[list(PARAMETERS)].to_numpy(dtype=float)
    ok = (table["status"] == "ok").to_numpy()
    w = result.weights
    mean, cov = posterior_moments(theta, w)
    error = np.where(ok, np.abs(table["aor"].to_numpy(dtype=float) - target), np.inf)
    failed = table.loc[~ok, ["run", "status", "reason"]]
    s = result.sigma
    return {
        "format": STATE_FORMAT,
        "material": material,
        "attempt": attempt,
        "iteration": iteration,
        "table": str(table_path),
        "target": {"aor": target},
        "ranges": ranges.as_dict(),
        "settings": {
            "ess_target": settings.ess_target,
            "sigma_max": settings.sigma_max,
            "sigma_min": settings.sigma_min,
            "sigma_tol": settings.sigma_tol,
            "max_components": settings.max_components,
            "seed": seed,
            "packing_seed": packing_seed,
        },
        "runs": table["run"].astype(int).tolist(),
        "weights": w.tolist(),
        "sigma": s.sigma,
        "ess": s.ess,
        "sigma_bracket": {
            "flag": s.bracket,
            "lower": s.lower,
            "upper": s.upper,
            "note": _BRACKET_NOTES[s.bracket],
        },
        "proposal": {
            "correction_requested": settings.proposal_correction,
            "correction_applied": result.correction_applied,
            "mode": "gmm" if result.correction_applied else "uniform",
        },
        "mixture": result.mixture.to_dict(ranges),
        "posterior": {"mean": mean, "cov": cov},
        "most_probable": _sample_record(table, int(np.argmax(w)), target, w[np.argmax(w)]),
        "best": _sample_record(table, int(np.argmin(error)), target, w[np.argmin(error)]),
        "counts": {"runs": len(table), "failed": int((~ok).sum())},
        "failed": [
            {"run": int(r), "status": st, "reason": re}
            for r, st, re in failed.itertuples(index=False)
        ],
        "converged": bool(result.converged),
        "next_samples": {"path": str(next_samples_path), "n": len(result.next_samples)},
    }


def read_state(path: str | os.PathLike) -> dict:
    """Load a state written by `build_state`; ConfigError naming the file if it is not one."""
    try:
        state = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(path, "<file>", type(exc).__name__, "a demcal GL state JSON") from exc
    if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
        value = state.get("format") if isinstance(state, dict) else type(state).__name__
        raise ConfigError(path, "format", value, STATE_FORMAT)
    for key in ("iteration", "sigma", "mixture", "ranges", "converged", "weights", "attempt"):
        if key not in state:
            raise ConfigError(path, key, None, "present (the state file is incomplete)")
    return state


def state_mixture(state: dict) -> Mixture:
    return Mixture.from_dict(state["mixture"])
