"""Method comparison: one row per GrainLearning study, per surrogate, per reference-scale round.

Every column means the same for every row:

- runs by purpose: `runs_calibration` (GrainLearning iterations), `runs_training` (runs made
  to train a surrogate: the `--training-tables`, i.e. the LHS set), `runs_validation`
  (replicate-validation reruns); `dem_runs` is their sum, split by scale into
  `runs_calibration_scale` and `runs_reference_scale`.
- a run is charged to the row that made it. NN and RF share the LHS set: both rows show it
  (`training_shared_with`), the `total` row counts it once. Runs a surrogate trained on that
  another row made (GrainLearning runs, the other model's validation runs) are `runs_reused`
  and not charged again; a model's own earlier validation runs are already in its
  `runs_validation`.
- `single_seed_hits`: own single-seed runs within tolerance of the target (GL: iteration runs;
  surrogates: the shared training runs; never replicate-validated; none for reference rounds).
- `n_valid` / `n_tried`: distinct candidates rerun with replicate seeds and valid (every seed
  ok and the replicate mean within tolerance; `demcal.validation`), `hit_rate` their ratio,
  `best_abs_error` the smallest |replicate mean - target| over candidates whose seeds all
  finished, `seed_spread` the mean replicate std, `replicates` the seeds per candidate.
- `wall_time`: summed DEM run wall times (s) of the charged runs plus surrogate training time.

Heap + drum (a GL summary or a validation with a `drum_target`): three columns more, each next
to its heap column (DRUM_COLUMNS): `drum_target` after `target`, `drum_failed_runs` after
`failed_runs`, `best_drum_abs_error` after `best_abs_error`. A run row is then one heap run and
one drum run with the same parameters and seed: the run counts count the rows (heap runs, with
as many drum runs beside them), `failed_runs` the failed heap runs and `drum_failed_runs` the
failed drum runs (a GL summary's from its `failed_by_test`, `tables.failed_by_test`);
`best_drum_abs_error` is the smallest |drum replicate mean - drum target| over candidates whose
seeds all finished in both tests (`demcal.validation`), a row without drum runs has none. A
heap-only input gives the heap-only COLUMNS.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.report.inputs import (
    parameter_vector,
    read_json,
    read_reference,
    read_validation,
    replicates_of,
    same_parameters,
)

COLUMNS = [
    "method",
    "study",
    "scale",
    "target",
    "runs_calibration",
    "runs_training",
    "runs_validation",
    "dem_runs",
    "runs_calibration_scale",
    "runs_reference_scale",
    "runs_reused",
    "training_shared_with",
    "failed_runs",
    "single_seed_hits",
    "distinct_single_seed_hits",
    "n_valid",
    "n_tried",
    "hit_rate",
    "replicates",
    "best_abs_error",
    "seed_spread",
    "training_time",
    "wall_time",
]
#: heap + drum only: (column, the heap column it follows)
DRUM_COLUMNS = (
    ("drum_target", "target"),
    ("drum_failed_runs", "failed_runs"),
    ("best_drum_abs_error", "best_abs_error"),
)
_COUNTS = ("scale", "dem_runs", "failed_runs", "single_seed_hits", "distinct_single_seed_hits")
INT_COLUMNS = [c for c in COLUMNS if c.startswith(("runs_", "n_")) or c in _COUNTS]
GL_METHODS = ("grainlearning", "gl")
REFERENCE = "reference"


def columns(drum: bool) -> list[str]:
    """COLUMNS, with the drum columns each after its heap column when `drum`."""
    if not drum:
        return list(COLUMNS)
    after = {heap: name for name, heap in DRUM_COLUMNS}
    return [x for c in COLUMNS for x in (c, after.get(c)) if x is not None]


def _drum_of(vals: Sequence[dict]) -> bool:
    return any(v.get("drum_target") is not None for v in vals)


def _key(path) -> str:
    return str(Path(path).resolve())


def table_stats(
    paths: Sequence,
    target: float | None = None,
    tolerance: float | None = None,
    drum_target: float | None = None,
):
    """Runs, failed runs (heap, and drum in a two-test table), summed wall time and runs within
    tolerance of AoR tables (each path once; with `drum_target` within tolerance of both
    targets); None if a table is missing (a run count must not be guessed)."""
    from demcal.tables import failed_by_test, observable_matrix, read_table

    runs = failed = hits = drum_failed = 0
    wall = 0.0
    for path in dict.fromkeys(map(_key, paths)):
        if not Path(path).is_file():
            return None
        table = read_table(path)
        runs += len(table)
        by_test = failed_by_test(table)
        failed += by_test["heap_aor"]
        drum_failed += by_test.get("drum_aor", 0)
        if target is not None and tolerance is not None:
            names = ["heap_aor"] + (["drum_aor"] if "drum_aor" in by_test and drum_target else [])
            goals = [target, drum_target][: len(names)]
            deviation = np.abs(observable_matrix(table, names) - goals).max(axis=1)
            hits += int((deviation <= tolerance).sum())  # NaN (a failed test) is no hit
        if "wall_time" in table:
            wall += float(pd.to_numeric(table["wall_time"], errors="coerce").sum(skipna=True))
    return {
        "runs": runs,
        "failed": failed,
        "wall_time": wall,
        "hits": hits,
        "drum_failed": drum_failed,
    }


def _validation_stats(vals: Sequence[dict]) -> dict:
    rows = [r for v in vals for r in v["rows"]]
    spread = [
        r["dem_aor_std"]
        for r in rows
        if r.get("n_failed", 0) == 0 and r.get("dem_aor_std") is not None
    ]
    best = [v["best_abs_error"] for v in vals if v.get("best_abs_error") is not None]
    best_drum = [v["best_drum_abs_error"] for v in vals if v.get("best_drum_abs_error") is not None]
    reps = sorted({replicates_of(v) for v in vals} - {None})
    n_valid = sum(int(v["n_valid"]) for v in vals)
    n_tried = sum(int(v["n_candidates"]) for v in vals)
    return {
        "n_valid": n_valid,
        "n_tried": n_tried,
        "hit_rate": n_valid / n_tried if n_tried else None,
        "replicates": "-".join(dict.fromkeys(map(str, (reps[:1] + reps[-1:])))) or None,
        "best_abs_error": min(best) if best else None,
        "best_drum_abs_error": min(best_drum) if best_drum else None,
        "seed_spread": float(np.mean(spread)) if spread else None,
    }


def _row(method, study, scale, target, vals=(), *, at_reference=False, **runs) -> dict:
    own = runs.get("calibration", 0) + runs.get("training", 0) + runs.get("validation", 0)
    return {
        "method": method,
        "study": study,
        "scale": scale,
        "target": target,
        "drum_target": runs.get("drum_target"),
        "runs_calibration": runs.get("calibration", 0),
        "runs_training": runs.get("training", 0),
        "runs_validation": runs.get("validation", 0),
        "dem_runs": own,
        "runs_calibration_scale": 0 if at_reference else own,
        "runs_reference_scale": own if at_reference else 0,
        "runs_reused": runs.get("reused", 0),
        "training_shared_with": runs.get("shared", ""),
        "failed_runs": runs.get("failed", 0),
        "drum_failed_runs": runs.get("drum_failed"),
        "single_seed_hits": runs.get("single"),
        "distinct_single_seed_hits": runs.get("distinct"),
        **_validation_stats(vals),
        "training_time": runs.get("training_time", 0.0),
        "wall_time": runs.get("wall", 0.0) + runs.get("training_time", 0.0),
    }


def _val_sum(vals, key: str) -> float:
    return sum(float(v.get(key) or 0) for v in vals)


def _gl_rows(summaries, vals, default_scale) -> list[dict]:
    """GL rows; a validation belongs to the summary of its `study` (or, without a `study` key,
    to the only GL study). A GL validation without its summary gets a row of its own."""
    rows, used = [], set()
    for s in summaries:
        mine = [
            v
            for v in vals
            if v.get("study") == s["study"]
            or ("study" not in v and v["method"] in GL_METHODS and len(summaries) == 1)
        ]
        used.update(map(id, mine))
        scale = s.get("scale") or next((v["scale"] for v in mine if v.get("scale")), None)
        drum = s.get("drum_target") is not None or _drum_of(mine)
        # a heap + drum summary counts its failed samples by test
        by_test = s.get("failed_by_test", {"heap_aor": int(s["failed_runs"])})
        heap_failed, drum_failed = by_test["heap_aor"], by_test.get("drum_aor", 0)
        rows.append(
            _row(
                "grainlearning",
                s["study"],
                scale or default_scale,
                s.get("target", s.get("target_aor")),
                mine,
                calibration=int(s["dem_runs"]),
                validation=int(_val_sum(mine, "dem_runs")),
                failed=heap_failed + int(_val_sum(mine, "failed_runs")),
                drum_target=s.get("drum_target", next(_drum_targets(mine), None)),
                drum_failed=drum_failed + int(_val_sum(mine, "drum_failed_runs")) if drum else None,
                single=int(s.get("n_single_seed_hits", s["n_within_tolerance"])),
                distinct=s.get("n_distinct_hits"),
                wall=float(s["wall_time_dem"]) + _val_sum(mine, "wall_time_dem"),
            )
        )
    for v in vals:
        if v["method"] in GL_METHODS and id(v) not in used:
            rows.append(
                _row(
                    "grainlearning",
                    v.get("study", "?"),
                    v.get("scale") or default_scale,
                    v["target"],
                    [v],
                    validation=int(v["dem_runs"]),
                    failed=int(v["failed_runs"]),
                    drum_target=v.get("drum_target"),
                    drum_failed=int(v["drum_failed_runs"]) if _drum_of([v]) else None,
                    wall=float(v.get("wall_time_dem") or 0.0),
                )
            )
    return rows


def _drum_targets(vals: Sequence[dict]):
    return (v["drum_target"] for v in vals if v.get("drum_target") is not None)


def comparison_table(
    gl_summaries: Sequence,
    surrogate_metrics: Sequence,
    validations: Sequence,
    training_tables: Sequence,
    references: Sequence = (),
) -> pd.DataFrame:
    """The comparison rows (COLUMNS) from the files given, then a `total` row (each run once).

    `training_tables` are the runs made to train the surrogates (shared by NN and RF); a table
    that is a validation JSON's `table` is a validation run and is not charged as training.
    """
    from demcal.report.inputs import read_gl_summary

    summaries = [read_gl_summary(p) for p in gl_summaries]
    metrics = [read_json(p, "--surrogate-metrics") for p in surrogate_metrics]
    vals = [read_validation(p) for p in validations]
    refs = sorted((read_reference(p) for p in references), key=lambda r: int(r["round"]))
    cal_scale = refs[0]["calibration_scale"] if refs else None

    rows = _gl_rows(summaries, vals, cal_scale)
    sur_vals = [v for v in vals if v["method"] not in (*GL_METHODS, REFERENCE)]
    val_tables = {_key(v["table"]) for v in vals if v.get("table")}
    own_tables = [t for t in training_tables if _key(t) not in val_tables]
    first = next(iter(sur_vals), {})
    lhs = table_stats(
        own_tables, first.get("target"), first.get("tolerance"), first.get("drum_target")
    ) or {
        "runs": 0,
        "failed": 0,
        "wall_time": 0.0,
        "hits": 0,
        "drum_failed": 0,
    }
    methods = list(dict.fromkeys([m.get("method", "unknown") for m in metrics]))
    methods += [m for m in dict.fromkeys(v["method"] for v in sur_vals) if m not in methods]
    for method in methods:
        mine = [v for v in sur_vals if v["method"] == method]
        models = [m for m in metrics if m.get("method") == method]
        sources = {_key(t) for m in models for t in m.get("tables", [])}
        own_val = {_key(v["table"]) for v in mine if v.get("table")}
        reused = table_stats(sorted(sources - {_key(t) for t in own_tables} - own_val))
        rows.append(
            _row(
                method,
                "surrogate",
                next((v["scale"] for v in mine if v.get("scale")), cal_scale),
                first.get("target"),
                mine,
                training=lhs["runs"],
                validation=int(_val_sum(mine, "dem_runs")),
                reused=None if reused is None else reused["runs"],
                shared="+".join(m for m in methods if m != method) if len(methods) > 1 else "",
                failed=lhs["failed"] + int(_val_sum(mine, "failed_runs")),
                drum_target=next(_drum_targets(mine), None),
                drum_failed=lhs["drum_failed"] + int(_val_sum(mine, "drum_failed_runs"))
                if _drum_of(mine)
                else None,
                single=lhs["hits"] if own_tables and first else None,
                training_time=sum(float(m.get("training_time", 0.0)) for m in models),
                wall=lhs["wall_time"] + _val_sum(mine, "wall_time_dem"),
            )
        )
    for ref in refs:
        v = ref["validation"]
        rows.append(
            _row(
                REFERENCE,
                f"round {ref['round']}",
                ref["reference_scale"],
                ref["measured_aor"],
                [v],
                at_reference=True,
                validation=int(v["dem_runs"]),
                failed=int(v["failed_runs"]),
                drum_target=v.get("drum_target"),
                drum_failed=int(v["drum_failed_runs"]) if _drum_of([v]) else None,
                wall=float(v.get("wall_time_dem") or 0.0),
            )
        )
    drum = _drum_of(vals) or any(s.get("drum_target") is not None for s in summaries)
    rows.append(_total(rows, [v for v in vals if v["method"] != REFERENCE], lhs, drum))
    frame = pd.DataFrame(rows, columns=columns(drum))
    ints = [*INT_COLUMNS, *(["drum_failed_runs"] if drum else [])]
    for column in ints:  # counts stay integers next to the missing ones
        frame[column] = pd.array(frame[column].astype(float), dtype="Int64")
    return frame


def _distinct(vals: Sequence[dict], valid_only: bool) -> int:
    """Distinct parameter combinations over validation rows (equal parameters count once)."""
    seen: list[np.ndarray] = []
    for row in (r for v in vals for r in v["rows"] if r["valid"] or not valid_only):
        x = parameter_vector(row)
        if not any(same_parameters(x, y) for y in seen):
            seen.append(x)
    return len(seen)


def _total(rows: list[dict], vals: Sequence[dict], lhs: dict, drum: bool = False) -> dict:
    """Every run once: the shared training set once; candidates distinct across methods at the
    calibration scale (reference rounds rerun candidates at another scale: not added)."""
    frame = pd.DataFrame(rows, columns=columns(drum))
    sur = frame["runs_training"] > 0
    n_tried = _distinct(vals, valid_only=False)
    total = {c: None for c in columns(drum)} | {
        "method": "total",
        "study": "each run once",
        "training_shared_with": "",
        "runs_reused": 0,
        "training_time": float(frame["training_time"].sum()),
        "n_valid": _distinct(vals, valid_only=True),
        "n_tried": n_tried,
    }
    for c in ("runs_calibration", "runs_validation", "failed_runs", "wall_time"):
        total[c] = frame[c].sum()
    total["runs_training"] = lhs["runs"] if sur.any() else 0
    total["failed_runs"] -= lhs["failed"] * max(int(sur.sum()) - 1, 0)
    total["wall_time"] -= lhs["wall_time"] * max(int(sur.sum()) - 1, 0)
    if drum:
        drum_failed = pd.to_numeric(frame["drum_failed_runs"], errors="coerce")
        total["drum_failed_runs"] = int(drum_failed.fillna(0).sum()) - lhs["drum_failed"] * max(
            int((sur & drum_failed.notna()).sum()) - 1, 0
        )
    total["dem_runs"] = sum(total[f"runs_{c}"] for c in ("calibration", "training", "validation"))
    at_ref = int(frame["runs_reference_scale"].sum())
    total["runs_reference_scale"] = at_ref
    total["runs_calibration_scale"] = total["dem_runs"] - at_ref
    total["hit_rate"] = total["n_valid"] / n_tried if n_tried else None
    return total
