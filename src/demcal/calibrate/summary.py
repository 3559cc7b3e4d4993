"""What one GrainLearning study delivers: best combinations, posterior, runs spent and failed."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np
import pandas as pd

from demcal.calibrate.candidates import METHOD, distinct_rows, ranked_ok_runs, study_runs
from demcal.parameters import PARAMETERS, SYMBOLS, ParameterRanges
from demcal.tables import all_ok, failed_by_test, failure_labels


def _combination(row: pd.Series) -> dict:
    return {
        "iteration": int(row["iteration"]),
        "run": int(row["run"]),
        "source": str(row["source"]),
        "parameters": {p: float(row[p]) for p in PARAMETERS},
        "aor": float(row["aor"]),
        **({"drum_aor": float(row["drum_aor"])} if "drum_aor" in row.index else {}),
        "abs_error": float(row["abs_error"]),
    }


def _drum_target(state: dict) -> float | None:
    """The drum target the filter used (a heap + drum study's state records it), else None."""
    observables = state.get("observables") or {}
    names = list(observables.get("names", []))
    return float(observables["targets"][names.index("drum_aor")]) if "drum_aor" in names else None


def summarize(
    states: Sequence[dict],
    tables: Sequence[pd.DataFrame],
    target: float,
    tolerance: float,
    material: str,
    attempt: str,
    *,
    measured_aor: float | None = None,
    distinct_box: ParameterRanges | None = None,
    min_distance: float = 0.0,
) -> dict:
    """Summary of a study from its iteration states and tables (both in iteration order).

    `within_tolerance` lists every successful run with |AoR - target| <= tolerance over all
    iterations (single-seed hits), sorted by that error; `distinct_hits` are those hits that
    the distinctness rule keeps (`candidates.distinct_rows`, unit box of `distinct_box`, the
    material's surrogate_ranges); `best` is the run of smallest error (also if outside). In a
    heap + drum study (the states record the drum target) a run is ok only when both tests
    are, and its error is the larger of the two (`candidates.ranked_ok_runs`).
    """
    study = f"gl_{attempt}"
    measured = float(target if measured_aor is None else measured_aor)
    runs = study_runs(tables, study)
    drum_target = _drum_target(states[-1])
    ok = ranked_ok_runs(runs, target, drum_target)
    inside = ok[ok["abs_error"] <= tolerance]
    hits = [_combination(row) for _, row in inside.iterrows()]
    if distinct_box is None:
        distinct_box = ParameterRanges.from_mapping(states[-1]["ranges"], "<state>")
    kept = distinct_rows(inside, inside["abs_error"], distinct_box, tolerance, min_distance)
    distinct = [hits[i] for i in kept]
    best = _combination(ok.iloc[0]) if len(ok) else None
    failed = runs[~all_ok(runs)]
    statuses, details = failure_labels(failed)
    reasons = Counter(
        f"{status}: {detail}" if detail else status
        for status, detail in zip(statuses, details, strict=True)
    )
    last = states[-1]
    return {
        "method": METHOD,
        "study": study,
        "material": material,
        "attempt": attempt,
        "target_aor": float(target),
        "target": float(target),
        "measured_aor": measured,
        "scale_correction": float(target) - measured,
        "tolerance": tolerance,
        **(
            {}
            if drum_target is None
            else {
                "observables": ["heap_aor", "drum_aor"],
                "drum_target": drum_target,
                # failed samples by test (a sample that failed both counts in both)
                "failed_by_test": failed_by_test(runs),
            }
        ),
        "iterations": len(states),
        "converged": bool(last["converged"]),
        "converged_by": last.get("converged_by"),
        "final_sigma": last["sigma"],
        "final_sigma_used": last.get("sigma_used", last["sigma"]),
        "sigma_floor": last.get("sigma_floor", 0.0),
        "dem_runs": len(runs),
        "runs_by_purpose": {"calibration": len(runs)},
        "failed_runs": len(failed),
        "failed_by_status": dict(Counter(statuses)),
        "failed_by_reason": dict(reasons),
        "best_abs_error": None if best is None else best["abs_error"],
        "best": best,
        "n_within_tolerance": len(hits),
        "n_single_seed_hits": len(hits),
        "within_tolerance": hits,
        "n_distinct_hits": len(distinct),
        "distinct_hits": distinct,
        "distinct_rule": {
            "min_distance": float(min_distance),
            "box": distinct_box.as_dict(),
        },
        "posterior": last["posterior"],
        "wall_time_dem": float(
            np.nansum(runs["wall_time"].to_numpy(dtype=float))
            + (np.nansum(runs["drum_wall_time"].to_numpy(float)) if drum_target else 0.0)
        ),
        "per_iteration": [
            {
                "iteration": state["iteration"],
                "target": state["target"]["aor"],
                "sigma": state["sigma"],
                "sigma_used": state.get("sigma_used", state["sigma"]),
                "sigma_floor": state.get("sigma_floor", 0.0),
                "ess": state["ess"],
                "ess_used": state.get("ess_used", state["ess"]),
                "sigma_bracket": state["sigma_bracket"]["flag"],
                "runs": state["counts"]["runs"],
                "failed": state["counts"]["failed"],
                "converged": state["converged"],
            }
            for state in states
        ],
    }


def _formatted(value: float | None, spec: str = ".4g") -> str:
    return "-" if value is None else format(value, spec)


def summary_markdown(summary: dict, max_rows: int = 20) -> str:
    """A human-readable Markdown page of `summarize`'s output."""
    head = " | ".join(SYMBOLS[p] for p in PARAMETERS)
    lines = [
        f"# GrainLearning calibration: {summary['material']} / {summary['attempt']}",
        "",
        f"- target AoR: {summary['target']:g} deg (measured {summary['measured_aor']:g} deg, "
        f"scale correction {summary['scale_correction']:+g} deg), "
        f"tolerance {summary['tolerance']:g} deg",
        f"- iterations: {summary['iterations']}, "
        f"converged: {'yes' if summary['converged'] else 'no'}"
        f" (final sigma {_formatted(summary['final_sigma'])}, used "
        f"{_formatted(summary['final_sigma_used'])}, "
        f"noise floor {_formatted(summary['sigma_floor'])})",
        f"- DEM runs: {summary['dem_runs']}, failed: {summary['failed_runs']}"
        f", DEM wall time: {summary['wall_time_dem']:.1f} s",
        f"- single-seed hits: {summary['n_single_seed_hits']}, distinct: "
        f"{summary['n_distinct_hits']} (at least {summary['distinct_rule']['min_distance']:g} "
        "apart in the unit box of the surrogate ranges)",
    ]
    if "drum_target" in summary:
        lines.insert(
            3,
            f"- drum AoR target: {summary['drum_target']:g} deg (heap + drum: a run's error is "
            "the larger of its two errors; a sample with a failed test counts as failed)",
        )
    lines += [f"  - {reason}: {n}" for reason, n in summary["failed_by_reason"].items()]
    best = summary["best"]
    if best is not None:
        drum = f", drum AoR {best['drum_aor']:.2f} deg" if "drum_aor" in best else ""
        lines.append(
            f"- best run: iteration {best['iteration']}, run {best['run']}, "
            f"AoR {best['aor']:.2f} deg{drum} (|error| {best['abs_error']:.2f} deg)"
        )
    lines += [
        "",
        "## The filter's ensemble after the last iteration",
        "",
        "Weighted mean and coefficient of variation of the filter's samples at the calibration "
        "scale: an optimiser's last samples, not a posterior (the reference-scale posterior is "
        "in calibrated.yaml, docs/posterior.md).",
        "",
        "| parameter | mean | CoV |",
        "|---|---|---|",
    ]
    lines += [
        f"| {SYMBOLS[p]} | {_formatted(summary['posterior']['mean'][p])} | "
        f"{_formatted(summary['posterior']['cov'][p], '.3f')} |"
        for p in PARAMETERS
    ]
    lines += [
        "",
        "## Iterations",
        "",
        "| iteration | target | sigma | sigma used | ESS | ESS used | bracket | runs | failed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {row['iteration']} | {row['target']:g} | {row['sigma']:.3e} | "
        f"{row['sigma_used']:.3e} | {row['ess']:.3f} | {row['ess_used']:.3f} | "
        f"{row['sigma_bracket']} | {row['runs']} | {row['failed']} |"
        for row in summary["per_iteration"]
    ]
    hits = summary["within_tolerance"]
    lines += [
        "",
        f"## Combinations within {summary['tolerance']:g} deg of the target "
        f"({len(hits)}; best {min(len(hits), max_rows)} shown)",
        "",
    ]
    if hits:
        distinct = {(hit["iteration"], hit["run"]) for hit in summary["distinct_hits"]}
        lines += [
            f"| iteration | run | {head} | AoR | abs error | distinct |",
            "|---|---|" + "---|" * len(PARAMETERS) + "---|---|---|",
        ]
        for hit in hits[:max_rows]:
            values = " | ".join(f"{hit['parameters'][p]:.4f}" for p in PARAMETERS)
            mark = "yes" if (hit["iteration"], hit["run"]) in distinct else ""
            lines.append(
                f"| {hit['iteration']} | {hit['run']} | {values} | {hit['aor']:.2f} | "
                f"{hit['abs_error']:.2f} | {mark} |"
            )
    else:
        lines.append("None.")
    return "\n".join(lines) + "\n"
