"""Method comparison: GrainLearning studies vs the NN and RF surrogates, as CSV, Markdown, PNG.

Per method: DEM runs spent (training + validation, or all iterations), runs failed, best
|AoR_DEM - target|, distinct validated combinations (of those tried), and wall time
= sum of the DEM run wall times + surrogate training time.
"""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.errors import ConfigError
from demcal.io import write_bytes_atomic, write_text_atomic

COLUMNS = [
    "method",
    "study",
    "dem_runs",
    "training_runs",
    "validation_runs",
    "failed_runs",
    "best_abs_error",
    "n_valid",
    "n_tried",
    "training_time",
    "wall_time",
]
GL_KEYS = (
    "method",
    "study",
    "dem_runs",
    "failed_runs",
    "best_abs_error",
    "n_within_tolerance",
    "wall_time_dem",
)


VALIDATION_KEYS = ("method", "dem_runs", "failed_runs", "n_valid", "n_candidates")


def read_json(path, key: str) -> dict:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(path, key, str(path), f"a readable JSON file ({exc})") from exc
    if not isinstance(data, dict):
        raise ConfigError(path, key, type(data).__name__, "a JSON object")
    return data


def gl_row(summary: dict, path: object = "<summary>") -> dict:
    """One row from a GrainLearning summary JSON (keys GL_KEYS)."""
    missing = [k for k in GL_KEYS if k not in summary]
    if missing:
        raise ConfigError(path, missing[0], None, f"a GrainLearning summary with {GL_KEYS}")
    return {
        "method": str(summary["method"]),
        "study": str(summary["study"]),
        "dem_runs": int(summary["dem_runs"]),
        "training_runs": int(summary["dem_runs"]),
        "validation_runs": 0,
        "failed_runs": int(summary["failed_runs"]),
        "best_abs_error": summary["best_abs_error"],
        "n_valid": int(summary["n_within_tolerance"]),
        "n_tried": int(summary["dem_runs"]),
        "training_time": 0.0,
        "wall_time": float(summary["wall_time_dem"]),
    }


def training_cost(tables: Sequence[str | Path]) -> dict:
    """DEM runs, failed runs and summed wall time of the surrogate training tables."""
    from demcal.surrogate.dataset import read_aor_table

    runs = failed = 0
    wall = 0.0
    for path in dict.fromkeys(map(str, tables)):  # a table listed twice is counted once
        table = read_aor_table(path, "--training-tables")
        runs += len(table)
        failed += int(((table["status"] != "ok") | ~np.isfinite(table["aor"])).sum())
        if "wall_time" in table:
            wall += float(pd.to_numeric(table["wall_time"], errors="coerce").sum(skipna=True))
    return {"runs": runs, "failed": failed, "wall_time": wall}


def surrogate_row(
    method: str, metrics: Sequence[dict], validations: Sequence[dict], training: dict
) -> dict:
    """One row for a surrogate: all its training rounds and validation rounds."""
    best = [v["best_abs_error"] for v in validations if v.get("best_abs_error") is not None]
    val_runs = sum(int(v["dem_runs"]) for v in validations)
    train_time = sum(float(m.get("training_time", 0.0)) for m in metrics)
    return {
        "method": method,
        "study": "surrogate",
        "dem_runs": training["runs"] + val_runs,
        "training_runs": training["runs"],
        "validation_runs": val_runs,
        "failed_runs": training["failed"] + sum(int(v["failed_runs"]) for v in validations),
        "best_abs_error": min(best) if best else None,
        "n_valid": sum(int(v["n_valid"]) for v in validations),
        "n_tried": sum(int(v["n_candidates"]) for v in validations),
        "training_time": train_time,
        "wall_time": training["wall_time"]
        + train_time
        + sum(float(v.get("wall_time_dem", 0.0)) for v in validations),
    }


def pure_training_tables(
    training_tables: Sequence[str | Path], validations: Sequence[dict]
) -> list[str]:
    """The training tables that are not a validation JSON's DEM table: validation tables pooled
    into later training rounds are counted once, as validation runs of their own method."""
    validated = {str(Path(v["table"]).resolve()) for v in validations if "table" in v}
    return [str(t) for t in training_tables if str(Path(t).resolve()) not in validated]


def comparison_table(
    gl_summaries: Sequence[str | Path],
    surrogate_metrics: Sequence[str | Path],
    validations: Sequence[str | Path],
    training_tables: Sequence[str | Path],
) -> pd.DataFrame:
    """The comparison rows: one per GrainLearning study, then one per surrogate method.

    Training runs are the `training_tables` that are not the DEM table of a validation JSON;
    each surrogate method is charged all of them (both are trained on the same runs).
    """
    rows = [gl_row(read_json(p, "--gl-summaries"), p) for p in gl_summaries]
    metrics = [read_json(p, "--surrogate-metrics") for p in surrogate_metrics]
    vals = [read_json(p, "--validations") for p in validations]
    for path, val in zip(validations, vals, strict=True):
        missing = [k for k in VALIDATION_KEYS if k not in val]
        if missing:
            raise ConfigError(path, missing[0], None, "a JSON written by demcal validation-table")
    methods = list(
        dict.fromkeys(
            [m.get("method", "unknown") for m in metrics]
            + [v.get("method", "unknown") for v in vals]
        )
    )
    training = training_cost(pure_training_tables(training_tables, vals))
    for method in methods:
        rows.append(
            surrogate_row(
                method,
                [m for m in metrics if m.get("method") == method],
                [v for v in vals if v.get("method") == method],
                training,
            )
        )
    return pd.DataFrame(rows, columns=COLUMNS)


def to_markdown(table: pd.DataFrame, header: Sequence[str] = ()) -> str:
    """A GitHub Markdown table (no extra dependency), after the `header` lines."""
    head = [
        "method",
        "study",
        "DEM runs (train + valid.)",
        "failed",
        "best \\|AoR - target\\| (deg)",
        "distinct valid / tried",
        "wall time (min)",
    ]
    lines = [*header, "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table.itertuples():
        best = (
            "-"
            if r.best_abs_error is None or pd.isna(r.best_abs_error)
            else f"{r.best_abs_error:.3f}"
        )
        lines.append(
            f"| {r.method} | {r.study} | {r.dem_runs} ({r.training_runs} + "
            f"{r.validation_runs}) | {r.failed_runs} | {best} | {r.n_valid} / "
            f"{r.n_tried} | {r.wall_time / 60:.1f} |"
        )
    return "\n".join(lines) + "\n"


def comparison_figure(table: pd.DataFrame) -> bytes:
    """Bar charts of runs, best error, distinct valid combinations and wall time; PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [f"{m}\n{s}" for m, s in zip(table["method"], table["study"], strict=True)]
    panels = [
        ("dem_runs", "DEM runs"),
        ("best_abs_error", "best |AoR - target| (deg)"),
        ("n_valid", "distinct valid combinations"),
        ("wall_time", "wall time (min)"),
    ]
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.6))
    for ax, (column, title) in zip(axes, panels, strict=True):
        values = pd.to_numeric(table[column], errors="coerce").fillna(0.0).to_numpy()
        if column == "wall_time":
            values = values / 60
        ax.bar(range(len(values)), values, color="tab:blue")
        ax.set_xticks(range(len(values)), labels, fontsize=7)
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    plt.close(fig)
    return buffer.getvalue()


def write_comparison(
    table: pd.DataFrame, out_dir: str | Path, header: Sequence[str] = ()
) -> list[Path]:
    """DIR/comparison.csv, comparison.md (with `header` lines), comparison.png."""
    out = Path(out_dir)
    figure = comparison_figure(table)
    paths = [out / "comparison.csv", out / "comparison.md", out / "comparison.png"]
    write_text_atomic(paths[0], table.to_csv(index=False))
    write_text_atomic(paths[1], to_markdown(table, header))
    write_bytes_atomic(paths[2], figure)
    return paths
