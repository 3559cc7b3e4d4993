"""Surrogate figures: parity plots of the held-out set, and candidates vs their DEM AoR."""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from demcal.errors import ConfigError


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    _pyplot().close(fig)
    return buffer.getvalue()


def parity_figure(metrics: dict) -> bytes:
    """Held-out DEM AoR vs surrogate prediction, with the identity line and MAE / RMSE."""
    plt = _pyplot()
    true = np.asarray(metrics["parity"]["true"], dtype=float)
    pred = np.asarray(metrics["parity"]["predicted"], dtype=float)
    fig, ax = plt.subplots(figsize=(4.2, 4.2))
    lo, hi = float(min(true.min(), pred.min())), float(max(true.max(), pred.max()))
    ax.plot([lo, hi], [lo, hi], color="0.5", lw=1)
    ax.scatter(true, pred, s=12, alpha=0.8)
    ax.set_xlabel("DEM AoR (deg)")
    ax.set_ylabel(f"{metrics['method'].upper()} predicted AoR (deg)")
    ax.set_title(
        f"MAE {metrics['mae']:.2f} deg, RMSE {metrics['rmse']:.2f} deg (n = {len(true)})",
        fontsize=9,
    )
    fig.tight_layout()
    return _png(fig)


#: Per observable: (predicted column, replicate values, replicate mean, target key) of a
#: validation row
OBSERVABLE_FIELDS = (
    ("predicted_aor", "aor_replicates", "dem_aor_mean", "target"),
    ("predicted_drum_aor", "drum_aor_replicates", "drum_aor_mean", "drum_target"),
)
STYLES = {
    "predicted": {"marker": "x", "color": "0.3"},
    "DEM replicate (1 seed)": {"s": 8, "color": "tab:blue", "alpha": 0.5},
    "DEM mean, valid": {"s": 30, "color": "tab:green"},
    "DEM mean, invalid": {"s": 30, "color": "tab:red"},
}


def _seed_values(text) -> list[float]:
    """The replicate values of a validation row ('33.1;;32.9': empty where a seed failed)."""
    return [float(v) for v in str(text or "").split(";") if v not in ("", "None", "nan")]


def candidate_points(validations: Sequence[dict], fields=OBSERVABLE_FIELDS[0]) -> dict:
    """The points of one observable's panel, {style name: [(x, AoR)]}: per candidate (one group
    per validation file, a gap between groups) its prediction, every ok seed and the mean."""
    predicted, replicates, mean = fields[:3]
    points: dict[str, list[tuple[float, float]]] = {name: [] for name in STYLES}
    x0 = 0
    for val in validations:
        for x, r in enumerate(val["rows"], start=x0):
            if r.get(predicted) is not None:
                points["predicted"].append((x, r[predicted]))
            points["DEM replicate (1 seed)"] += [(x, v) for v in _seed_values(r.get(replicates))]
            if r.get(mean) is not None:
                kind = "DEM mean, valid" if r["valid"] else "DEM mean, invalid"
                points[kind].append((x, r[mean]))
        x0 += len(val["rows"]) + 1
    return points


def _candidates_axis(ax, validations: Sequence[dict], fields, label: str) -> None:
    x0, ticks, tick_labels = 0, [], []
    for val in validations:
        rows = val["rows"]
        ticks += list(range(x0, x0 + len(rows)))
        tick_labels += [str(r["candidate"]) for r in rows]
        name = Path(val.get("candidates_file", val["method"])).stem
        ax.annotate(
            f"{name}: {val['n_valid']}/{val['n_candidates']} valid",
            (x0 + (len(rows) - 1) / 2, 0.02),
            xycoords=("data", "axes fraction"),
            ha="center",
            fontsize=8,
        )
        x0 += len(rows) + 1
    for name, xy in candidate_points(validations, fields).items():
        if xy:
            ax.scatter(*zip(*xy, strict=True), label=name, **STYLES[name])
    target, tol = validations[0][fields[3]], validations[0]["tolerance"]
    ax.axhspan(
        target - tol, target + tol, color="tab:green", alpha=0.12, label="target +/- tolerance"
    )
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_xticks(ticks, tick_labels, fontsize=7)
    seeds = validations[0].get("replicates")
    ax.set_ylabel(label if seeds is None else f"{label}\nmean of {seeds} seeds")


def candidates_figure(validations: Sequence[dict]) -> bytes:
    """Per candidate: predicted AoR, DEM AoR per replicate and mean, and the target band.

    One group of candidates per validation file (model and round), labelled with its hit rate.
    With a drum (validations with a drum target) a second row does the same for the drum AoR;
    'valid' then means valid in both tests.
    """
    plt = _pyplot()
    drum = bool(validations) and validations[0].get("drum_target") is not None
    fig, axes = plt.subplots(2 if drum else 1, 1, figsize=(9, 7 if drum else 4), squeeze=False)
    if validations:
        labels = ("heap AoR (deg)", "drum AoR (deg)") if drum else ("AoR (deg)",)
        for ax, fields, label in zip(axes[:, 0], OBSERVABLE_FIELDS, labels, strict=False):
            _candidates_axis(ax, validations, fields, label)
    else:
        axes[0, 0].text(
            0.5, 0.5, "no validation runs yet", ha="center", transform=axes[0, 0].transAxes
        )
        axes[0, 0].set_ylabel("AoR (deg)")
    axes[-1, 0].set_xlabel("candidate (per model and round)")
    fig.tight_layout()
    return _png(fig)


def surrogate_figure_files(
    metrics_files: Sequence[str | Path], validation_files: Sequence[str | Path], out_dir: str | Path
) -> dict[Path, bytes]:
    """parity_<method>.png per metrics file and candidates.png: path -> PNG bytes."""

    def read(path, key):
        try:
            return json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ConfigError(path, key, str(path), f"a readable JSON file ({exc})") from exc

    metrics = [read(p, "--metrics") for p in metrics_files]
    vals = [read(p, "--validations") for p in validation_files]
    for path, m in zip(metrics_files, metrics, strict=True):
        if "parity" not in m or "method" not in m:
            raise ConfigError(path, "parity", None, "a metrics JSON from train-nn / train-rf")
    figures = {Path(out_dir) / f"parity_{m['method']}.png": parity_figure(m) for m in metrics}
    figures[Path(out_dir) / "candidates.png"] = candidates_figure(vals)
    return figures
