"""What one GrainLearning study delivers: best combinations, posterior, runs spent and failed."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np
import pandas as pd

from demcal.parameters import PARAMETERS, SYMBOLS

METHOD = "grainlearning"


def _combination(row: pd.Series, iteration: int, target: float) -> dict:
    return {
        "iteration": iteration,
        "run": int(row["run"]),
        "parameters": {p: float(row[p]) for p in PARAMETERS},
        "aor": float(row["aor"]),
        "abs_error": float(abs(row["aor"] - target)),
    }


def summarize(
    states: Sequence[dict],
    tables: Sequence[pd.DataFrame],
    target: float,
    tolerance: float,
    material: str,
    attempt: str,
) -> dict:
    """Summary of a study from its iteration states and tables (both in iteration order).

    `within_tolerance` lists every successful run with |AoR - target| <= tolerance over all
    iterations, sorted by that error; `best` is the run of smallest error (also if outside).
    """
    runs = pd.concat([t.assign(iteration=k) for k, t in enumerate(tables)], ignore_index=True)
    ok = runs[runs["status"] == "ok"].copy()
    ok["abs_error"] = (ok["aor"] - target).abs()
    ok = ok.sort_values(["abs_error", "iteration", "run"], kind="stable")
    hits = [
        _combination(r, int(r["iteration"]), target)
        for _, r in ok[ok["abs_error"] <= tolerance].iterrows()
    ]
    best = _combination(ok.iloc[0], int(ok.iloc[0]["iteration"]), target) if len(ok) else None
    failed = runs[runs["status"] != "ok"]
    reasons = Counter(
        f"{s}: {r}" if r else s for s, r in zip(failed["status"], failed["reason"], strict=True)
    )
    last = states[-1]
    return {
        "method": METHOD,
        "study": f"gl_{attempt}",
        "material": material,
        "attempt": attempt,
        "target_aor": target,
        "tolerance": tolerance,
        "iterations": len(states),
        "converged": bool(last["converged"]),
        "final_sigma": last["sigma"],
        "dem_runs": len(runs),
        "failed_runs": len(failed),
        "failed_by_status": dict(Counter(failed["status"])),
        "failed_by_reason": dict(reasons),
        "best_abs_error": None if best is None else best["abs_error"],
        "best": best,
        "n_within_tolerance": len(hits),
        "within_tolerance": hits,
        "posterior": last["posterior"],
        "wall_time_dem": float(np.nansum(runs["wall_time"].to_numpy(dtype=float))),
        "per_iteration": [
            {
                "iteration": s["iteration"],
                "sigma": s["sigma"],
                "ess": s["ess"],
                "sigma_bracket": s["sigma_bracket"]["flag"],
                "runs": s["counts"]["runs"],
                "failed": s["counts"]["failed"],
                "converged": s["converged"],
            }
            for s in states
        ],
    }


def _fmt(value: float | None, spec: str = ".4g") -> str:
    return "-" if value is None else format(value, spec)


def summary_markdown(summary: dict, max_rows: int = 20) -> str:
    """A human-readable Markdown page of `summarize`'s output."""
    head = " | ".join(SYMBOLS[p] for p in PARAMETERS)
    lines = [
        f"# GrainLearning calibration: {summary['material']} / {summary['attempt']}",
        "",
        f"- target AoR: {summary['target_aor']:g} deg, tolerance {summary['tolerance']:g} deg",
        f"- iterations: {summary['iterations']}, "
        f"converged: {'yes' if summary['converged'] else 'no'}"
        f" (final sigma {_fmt(summary['final_sigma'])})",
        f"- DEM runs: {summary['dem_runs']}, failed: {summary['failed_runs']}"
        f", DEM wall time: {summary['wall_time_dem']:.1f} s",
    ]
    lines += [f"  - {reason}: {n}" for reason, n in summary["failed_by_reason"].items()]
    best = summary["best"]
    if best is not None:
        lines.append(
            f"- best run: iteration {best['iteration']}, run {best['run']}, "
            f"AoR {best['aor']:.2f} deg (|error| {best['abs_error']:.2f} deg)"
        )
    lines += [
        "",
        "## Posterior of the last iteration",
        "",
        "| parameter | mean | CoV |",
        "|---|---|---|",
    ]
    lines += [
        f"| {SYMBOLS[p]} | {_fmt(summary['posterior']['mean'][p])} | "
        f"{_fmt(summary['posterior']['cov'][p], '.3f')} |"
        for p in PARAMETERS
    ]
    lines += [
        "",
        "## Iterations",
        "",
        "| iteration | sigma | ESS | bracket | runs | failed |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {it['iteration']} | {it['sigma']:.3e} | {it['ess']:.3f} | "
        f"{it['sigma_bracket']} | {it['runs']} | {it['failed']} |"
        for it in summary["per_iteration"]
    ]
    hits = summary["within_tolerance"]
    lines += [
        "",
        f"## Combinations within {summary['tolerance']:g} deg of the target "
        f"({len(hits)}; best {min(len(hits), max_rows)} shown)",
        "",
    ]
    if hits:
        lines += [
            f"| iteration | run | {head} | AoR | abs error |",
            "|---|---|" + "---|" * len(PARAMETERS) + "---|---|",
        ]
        for h in hits[:max_rows]:
            values = " | ".join(f"{h['parameters'][p]:.4f}" for p in PARAMETERS)
            lines.append(
                f"| {h['iteration']} | {h['run']} | {values} | {h['aor']:.2f} | "
                f"{h['abs_error']:.2f} |"
            )
    else:
        lines.append("None.")
    return "\n".join(lines) + "\n"
