"""The comparison as people read it: Markdown page, PNG figure, CSV, computed together.

A table with the drum columns (`demcal.report.comparison.DRUM_COLUMNS`, heap + drum inputs)
adds "drum failed" after "failed" and the drum's best |mean - drum target| after the heap's,
a note on what the drum numbers count, and the drum bars in the best-error panel; a heap-only
table gives the heap-only page and figure."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.parameters import PARAMETERS, SYMBOLS
from demcal.report.inputs import seeds_phrase


def _number_cell(value, spec: str = ".2f") -> str:
    return "-" if value is None or pd.isna(value) else format(value, spec)


def _count_cell(value) -> str:
    return "-" if value is None or pd.isna(value) else str(int(value))


def aor_cell(mean, std, n_ok, n_run=None) -> str:
    """'33.40 +/- 0.30 (mean of 3 seeds)', '... (mean of 2 seeds; 1 of 3 failed)'; '-' if none."""
    if mean is None or pd.isna(mean):
        return "-"
    spread = "" if std is None or pd.isna(std) else f" +/- {std:.2f}"
    failed = "" if not n_run or n_run == n_ok else f"; {n_run - n_ok} of {n_run} failed"
    return f"{mean:.2f}{spread} ({seeds_phrase(None if n_ok is None else int(n_ok))}{failed})"


def has_drum(table: pd.DataFrame) -> bool:
    return "drum_failed_runs" in table.columns


def counting_notes(table: pd.DataFrame, training_tables: Sequence = ()) -> list[str]:
    """What was counted, in words (the page header)."""
    sur = table[table["runs_training"].fillna(0) > 0]
    notes = [
        "How runs are counted: each DEM run is charged to the row that made it "
        "(calib. = GrainLearning iterations, train. = runs made to train the surrogates, "
        "valid. = replicate-validation reruns).",
    ]
    if len(sur) > 1:
        notes.append(
            f"NN and RF share the {int(sur['runs_training'].iloc[0])} training runs "
            f"({', '.join(map(str, training_tables)) or 'the training tables'}): both rows show "
            "them (marked *), the total row counts them once."
        )
    notes += [
        "reused = runs a surrogate trained on that another row made and is charged for "
        "(GrainLearning runs, the other model's validation runs); they are not charged again.",
        "single-seed hits = own single runs within tolerance of the target (one seed each, "
        "never rerun). distinct valid / tried, best |mean - target| and seed spread are over "
        "replicate means: valid = every seed ok and the mean within tolerance, the same rule "
        "for every method.",
        "wall time = summed DEM run wall times of the charged runs + surrogate training time.",
        "total: every run once, split by scale; its distinct valid / tried counts equal "
        "parameters once over the calibration-scale validations of all methods (reference "
        "rounds rerun those combinations at the reference scale and are not added).",
    ]
    drum = has_drum(table)
    if drum:
        notes.append(
            "Heap + drum: each DEM run counted here is a heap run made together with one drum "
            "run of the same parameters and seed (the drum runs are beside, not in, the counts). "
            "failed = failed heap runs, drum failed = failed drum runs; valid needs both tests "
            "(every seed ok in both, both means within the tolerance); best drum |mean - "
            "drum target| is over candidates whose seeds all finished in both tests, the "
            "same seeds as the heap's. wall time includes the drum runs."
        )
    for r in table[table["method"] != "total"].itertuples():
        if r.replicates:
            target = f"target {_number_cell(r.target)} deg"
            if drum and not pd.isna(r.drum_target):
                target += f", drum target {_number_cell(r.drum_target)} deg"
            notes.append(
                f"- {r.method} {r.study}: f = {_count_cell(r.scale)}, {target}, "
                f"validation AoR = {seeds_phrase(int(str(r.replicates).split('-')[-1]))}"
            )
    return notes


def methods_table(table: pd.DataFrame) -> list[str]:
    drum = has_drum(table)
    head = [
        "method",
        "study",
        "f",
        "DEM runs: calib. + train. + valid. = total",
        "reused (not charged)",
        "failed",
        "single-seed hits",
        "distinct valid / tried",
        "hit rate",
        "best \\|mean - target\\| (deg)",
        "seed spread (deg)",
        "wall time (min)",
    ]
    if drum:
        head.insert(head.index("failed") + 1, "drum failed")
        head.insert(head.index("seed spread (deg)"), "best drum \\|mean - drum target\\| (deg)")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table.itertuples():
        shared = "*" if r.training_shared_with else ""
        runs = (
            f"{r.runs_calibration} + {r.runs_training}{shared} + {r.runs_validation} = {r.dem_runs}"
        )
        if r.method == "total":
            runs += f" (f_cal {r.runs_calibration_scale}, f_ref {r.runs_reference_scale})"
        hits = _count_cell(r.single_seed_hits)
        if r.distinct_single_seed_hits is not None and not pd.isna(r.distinct_single_seed_hits):
            hits += f" ({int(r.distinct_single_seed_hits)} distinct)"
        rate = "-" if r.hit_rate is None or pd.isna(r.hit_rate) else f"{r.hit_rate:.0%}"
        failed, best = _count_cell(r.failed_runs), _number_cell(r.best_abs_error, ".3f")
        if drum:
            failed += f" | {_count_cell(r.drum_failed_runs)}"
            best += f" | {_number_cell(r.best_drum_abs_error, '.3f')}"
        lines.append(
            f"| {r.method} | {r.study} | {_count_cell(r.scale)} | {runs} | "
            f"{_count_cell(r.runs_reused)} | "
            f"{failed} | {hits} | {_count_cell(r.n_valid)} / {_count_cell(r.n_tried)} | {rate} | "
            f"{best} | {_number_cell(r.seed_spread)} | "
            f"{_number_cell(r.wall_time / 60, '.1f')} |"
        )
    return lines


def reference_section(references: Sequence[dict]) -> list[str]:
    """Both scales: target, correction, runs per scale per round, and every rerun combination."""
    if not references:
        return [
            "## Scales",
            "",
            "No reference-scale reruns were given: every AoR on this page is at the "
            "calibration scale, and nothing here says what the heap reads at the reference scale.",
        ]
    f_cal, f_ref = references[0]["calibration_scale"], references[0]["reference_scale"]
    lines = [
        "## Scales and correction",
        "",
        f"Calibration scale f = {f_cal} (cheap runs, against a shifted target); reference "
        f"scale f = {f_ref} (the answer), against the measured AoR.",
        "",
        f"| round | measured AoR (f = {f_ref}) | correction | calibration target (f = {f_cal}) "
        f"| DEM runs f = {f_cal} / f = {f_ref} (recorded) | valid at f = {f_ref} / rerun "
        "| converged | next calibration target |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for ref in references:
        c, v = ref["correction"], ref["validation"]
        lines.append(
            f"| {ref['round']} | {ref['measured_aor']:g} | {c['method']}, "
            f"{c['value_deg']:+.2f} deg | {ref['calibration_target']:.2f} | "
            f"{ref['dem_runs']['calibration_scale']} / {ref['dem_runs']['reference_scale']} | "
            f"{v['n_valid']} / {v['n_candidates']} | {ref.get('converged', '-')} | "
            f"{_number_cell(ref.get('next_calibration_target'))} |"
        )
    head = " | ".join(SYMBOLS[p] for p in PARAMETERS)
    lines += [
        "",
        "## Combinations at both scales",
        "",
        f"| round | source | {head} | AoR f = {f_cal} (deg) | AoR f = {f_ref} (deg) | "
        f"seeds at f = {f_ref} | valid at f = {f_ref} |",
        "|---|---|" + "---|" * len(PARAMETERS) + "---|---|---|---|",
    ]
    for ref in references:
        for c in ref["combinations"]:
            values = " | ".join(f"{float(c[p]):.4g}" for p in PARAMETERS)
            cal = aor_cell(
                c["calibration_aor_mean"], c["calibration_aor_std"], c["calibration_replicates"]
            )
            n_ok = str(c["reference_statuses"]).split(";").count("ok")
            big = aor_cell(
                c["reference_aor_mean"], c["reference_aor_std"], n_ok, c["reference_replicates"]
            )
            lines.append(
                f"| {ref['round']} | {c['source']} | {values} | {cal} | {big} | "
                f"{c['reference_statuses']} | {'yes' if c['valid'] else 'no'} |"
            )
    return lines


def to_markdown(
    table: pd.DataFrame,
    header: Sequence[str] = (),
    references: Sequence[dict] = (),
    training_tables: Sequence = (),
) -> str:
    lines = [*header, *counting_notes(table, training_tables), "", *methods_table(table), ""]
    lines += reference_section(references)
    return "\n".join(lines) + "\n"


def comparison_figure(table: pd.DataFrame, references: Sequence[dict] = ()) -> bytes:
    """Runs by purpose, distinct valid / tried, best replicate-mean error, wall time, and the
    AoR of the rerun combinations at both scales; PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = table[table["method"] != "total"]
    labels = [f"{m}\n{s}" for m, s in zip(rows["method"], rows["study"], strict=True)]
    x = np.arange(len(rows))
    fig, axes = plt.subplots(1, 5, figsize=(19, 4.0))
    bottom = np.zeros(len(rows))
    for column, colour in (
        ("runs_calibration", "tab:blue"),
        ("runs_training", "tab:orange"),
        ("runs_validation", "tab:green"),
    ):
        values = rows[column].fillna(0).to_numpy(dtype=float)
        axes[0].bar(x, values, bottom=bottom, color=colour, label=column.split("_")[1])
        bottom += values
    axes[0].legend(fontsize=7)
    axes[0].set_title("DEM runs by purpose (shared training in both)", fontsize=9)
    axes[1].bar(x - 0.2, rows["n_tried"].fillna(0), 0.4, color="0.7", label="tried")
    axes[1].bar(x + 0.2, rows["n_valid"].fillna(0), 0.4, color="tab:green", label="valid")
    axes[1].legend(fontsize=7)
    axes[1].set_title("distinct candidates (replicate-validated)", fontsize=9)
    best = pd.to_numeric(rows["best_abs_error"], errors="coerce").fillna(0.0)
    if has_drum(table):
        drum = pd.to_numeric(rows["best_drum_abs_error"], errors="coerce").fillna(0.0)
        axes[2].bar(x - 0.2, best, 0.4, color="tab:purple", label="heap")
        axes[2].bar(x + 0.2, drum, 0.4, color="tab:olive", label="drum")
        axes[2].legend(fontsize=7)
        axes[2].set_title("best |replicate mean - target| (deg), heap and drum", fontsize=9)
    else:
        axes[2].bar(x, best, color="tab:purple")
        axes[2].set_title("best |replicate mean - target| (deg)", fontsize=9)
    axes[3].bar(x, rows["wall_time"].fillna(0.0) / 60, color="tab:gray")
    axes[3].set_title("wall time (min)", fontsize=9)
    for ax in axes[:4]:
        ax.set_xticks(x, labels, fontsize=7)
    _scales_panel(axes[4], references)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    return buffer.getvalue()


def _scales_panel(ax, references: Sequence[dict]) -> None:
    if not references:
        ax.text(0.5, 0.5, "no reference-scale reruns", ha="center", transform=ax.transAxes)
        ax.set_axis_off()
        return
    ref = references[-1]
    combos = [c for r in references for c in r["combinations"]]
    cal = np.array([c["calibration_aor_mean"] or np.nan for c in combos], dtype=float)
    big = np.array([c["reference_aor_mean"] or np.nan for c in combos], dtype=float)
    valid = np.array([bool(c["valid"]) for c in combos])
    ax.scatter(cal[valid], big[valid], color="tab:green", label="valid at f_ref")
    ax.scatter(cal[~valid], big[~valid], color="tab:red", marker="x", label="not valid")
    ax.axhline(ref["measured_aor"], color="k", ls="--", lw=1, label="measured AoR")
    tol = float(ref["tolerance"])
    ax.axhspan(ref["measured_aor"] - tol, ref["measured_aor"] + tol, color="tab:green", alpha=0.1)
    ax.axvline(ref["calibration_target"], color="0.5", ls=":", lw=1, label="calibration target")
    ax.set_xlabel(f"AoR at f = {ref['calibration_scale']} (deg, replicate mean)")
    ax.set_ylabel(f"AoR at f = {ref['reference_scale']} (deg, mean of {ref['replicates']} seeds)")
    ax.set_title("the same combinations at both scales", fontsize=9)
    ax.legend(fontsize=7)


def comparison_files(
    table: pd.DataFrame,
    out_dir: str | Path,
    header: Sequence[str] = (),
    references: Sequence[dict] = (),
    training_tables: Sequence = (),
) -> dict[Path, str | bytes]:
    """DIR/comparison.csv, comparison.md, comparison.png: path -> text or PNG bytes."""
    out = Path(out_dir)
    figure = comparison_figure(table, references)
    markdown = to_markdown(table, header, references, training_tables)
    return {
        out / "comparison.csv": table.to_csv(index=False),
        out / "comparison.md": markdown,
        out / "comparison.png": figure,
    }
