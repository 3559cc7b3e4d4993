"""The per-iteration filter state (JSON): what an iteration computed and what comes next.

Also the posterior as numbers a report can quote: `posterior_draws` samples the state's
mixture (the proposal fitted to the weighted ensemble) inside the attempt's box, and
`posterior_intervals` quotes their medians and credible intervals (`demcal.stats`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.calibrate.grainlearning import FilterSettings, IterationResult, posterior_moments
from demcal.calibrate.mixture import Mixture, draw_inside
from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.stats import weighted_quantiles
from demcal.tables import all_ok, failure_labels, observable_matrix

STATE_FORMAT = "demcal-gl-state/1"

_BRACKET_NOTES = {
    "inside": "ESS target met inside the bracket",
    "upper": "ESS target unreachable: even the upper bound gives a smaller ESS; upper bound taken",
    "lower": "ESS target unreachable: even sigma_min gives a larger ESS (the observables do not "
    "discriminate the samples); sigma_min taken, not counted as converged",
}


def _sample_record(
    table: pd.DataFrame, i: int, target: float, weight: float, error: float | None = None
) -> dict:
    """One run of the state: `abs_error` is |AoR - target| (heap only), else `error` (the
    largest |observable - its target| of a two-test study)."""
    row = table.iloc[i]
    record = {
        "run": int(row["run"]),
        "parameters": {p: float(row[p]) for p in PARAMETERS},
        "aor": float(row["aor"]),
        "abs_error": float(abs(row["aor"] - target)) if error is None else float(error),
        "weight": float(weight),
    }
    if "drum_aor" in table.columns:
        record["drum_aor"] = float(row["drum_aor"])
    return record


def _failed_runs(table: pd.DataFrame, ok: np.ndarray) -> list[dict]:
    """run, status, reason of every failed sample (`tables.failure_labels`)."""
    failed = table[~ok]
    statuses, reasons = failure_labels(failed)
    return [
        {"run": int(run), "status": status, "reason": reason}
        for run, status, reason in zip(failed["run"], statuses, reasons, strict=True)
    ]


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
    measured_aor: float | None = None,
    observables: dict | None = None,
    priors: dict | None = None,
) -> dict:
    """The JSON-ready state of iteration `iteration` (see docs/calibration.md for every key).

    `target` is the AoR the filter used; `measured_aor` the material's (default: the target),
    so `target.scale_correction` = target - measured_aor. `observables` (names, targets y,
    weights, observation_weights W as given to the filter) is recorded as is; with more than
    the heap, a run's error is the largest |observable - target| and a run with any failed
    test counts as failed. `priors` (the material's `priors:` as given) is recorded under
    `priors` when there are any (`posterior_draws` holds the fixed ones).
    """
    measured = float(target if measured_aor is None else measured_aor)
    theta = table[list(PARAMETERS)].to_numpy(dtype=float)
    ok = all_ok(table)
    w = result.weights
    mean, cov = posterior_moments(theta, w)
    names = tuple(observables["names"]) if observables else ("heap_aor",)
    y = np.asarray(observables["targets"] if observables else [target], dtype=float)
    x = observable_matrix(table, names)
    error = np.where(ok, np.max(np.abs(x - y), axis=1), np.inf)
    multi = len(names) > 1
    failed = _failed_runs(table, ok)

    def record(i: int) -> dict:
        return _sample_record(table, i, target, w[i], error[i] if multi else None)

    s = result.sigma
    return {
        "format": STATE_FORMAT,
        "material": material,
        "attempt": attempt,
        "iteration": iteration,
        "table": str(table_path),
        "target": {
            "aor": float(target),
            "measured_aor": measured,
            "scale_correction": float(target) - measured,
        },
        "observables": (
            observables
            if observables
            else {
                "names": ["heap_aor"],
                "targets": [float(target)],
                "weights": [1.0],
                "observation_weights": [1.0],
            }
        ),
        "ranges": ranges.as_dict(),
        **({"priors": priors} if priors else {}),
        "settings": {
            "ess_target": settings.ess_target,
            "sigma_max": settings.sigma_max,
            "sigma_min": settings.sigma_min,
            "sigma_tol": settings.sigma_tol,
            "max_components": settings.max_components,
            "proposal_correction": settings.proposal_correction,
            "aor_noise": settings.aor_noise,
            "drum_noise": settings.drum_noise,
            "seed": seed,
            "packing_seed": packing_seed,
        },
        "runs": table["run"].astype(int).tolist(),
        "weights": w.tolist(),
        "sigma": s.sigma,
        "sigma_solved": s.sigma,
        "sigma_floor": result.sigma_floor,
        "sigma_used": result.sigma_used,
        "floor_applied": result.floor_applied,
        "ess": s.ess,
        "ess_used": result.ess_used,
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
        "most_probable": record(int(np.argmax(w))),
        "best": record(int(np.argmin(error))),
        "counts": {"runs": len(table), "failed": int((~ok).sum())},
        "failed": failed,
        "converged": bool(result.converged),
        "converged_by": result.converged_by,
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


def state_ranges(state: dict) -> ParameterRanges:
    """The attempt box a state was computed in."""
    return ParameterRanges.from_mapping(state["ranges"], "<state>", "ranges")


def posterior_draws(state: dict, n: int, seed: int) -> np.ndarray:
    """n draws (n, 4), physical units, from the state's mixture, strictly inside its box.

    The mixture is the Gaussian mixture fitted to the iteration's weighted ensemble (at the
    floored sigma); draws outside the attempt's bounds are rejected (`draw_inside`), so the
    result is the mixture truncated to the box. Zero-width ranges are held at their value, and
    so are the parameters the state's `priors` fix. Deterministic given (state, n, seed).
    """
    if n < 1:
        raise ConfigError("<arguments>", "n", n, "an integer >= 1")
    ranges = state_ranges(state)
    free = ranges.upper_array > ranges.lower_array
    fixed = state_fixed(state)
    for name in fixed:
        free[PARAMETERS.index(name)] = False
    draws = ranges.from_unit(draw_inside(state_mixture(state), n, seed, free))
    for name, value in fixed.items():
        draws[:, PARAMETERS.index(name)] = value
    return draws


def state_fixed(state: dict) -> dict[str, float]:
    """{parameter: value} of the parameters the state's priors fix ({} without priors)."""
    return {
        name: float(given["value"])
        for name, given in (state.get("priors") or {}).items()
        if "value" in given
    }


def posterior_intervals(
    state: dict, level: float = 0.95, n: int = 4000, seed: int = 0
) -> dict[str, dict[str, float]]:
    """Per parameter: median and the central `level` credible interval of `posterior_draws`.

    Returns {parameter: {"median", "lower", "upper"}} in physical units.
    """
    if not 0.0 < level < 1.0:
        raise ConfigError("<arguments>", "level", level, "a number in (0, 1)")
    draws = posterior_draws(state, n, seed)
    tail = 0.5 * (1.0 - level)
    q = weighted_quantiles(draws, None, [0.5, tail, 1.0 - tail])
    return {
        p: {"median": float(q[0, i]), "lower": float(q[1, i]), "upper": float(q[2, i])}
        for i, p in enumerate(PARAMETERS)
    }
