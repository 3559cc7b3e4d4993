"""Surrogate figures: parity plots of the held-out set, and candidates vs their DEM AoR."""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from demcal.errors import ConfigError
from demcal.io import write_bytes_atomic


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


def candidates_figure(validations: Sequence[dict]) -> bytes:
    """Per candidate: predicted AoR, DEM AoR per replicate and mean, and the target band.

    One group of candidates per validation file (model and round), labelled with its hit rate.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    x0, ticks, tick_labels = 0, [], []
    styles = {
        "predicted": {"marker": "x", "color": "0.3"},
        "DEM replicate": {"s": 8, "color": "tab:blue", "alpha": 0.5},
        "DEM mean, valid": {"s": 30, "color": "tab:green"},
        "DEM mean, invalid": {"s": 30, "color": "tab:red"},
    }
    points: dict[str, list[tuple[float, float]]] = {name: [] for name in styles}
    for val in validations:
        rows = val["rows"]
        for x, r in enumerate(rows, start=x0):
            points["predicted"].append((x, r["predicted_aor"]))
            points["DEM replicate"] += [
                (x, v) for k, v in r.items() if k.startswith("aor_seed_") and v is not None
            ]
            if r["dem_aor_mean"] is not None:
                kind = "DEM mean, valid" if r["valid"] else "DEM mean, invalid"
                points[kind].append((x, r["dem_aor_mean"]))
            ticks.append(x)
            tick_labels.append(str(r["candidate"]))
        name = Path(val.get("candidates_file", val["method"])).stem
        ax.annotate(
            f"{name}: {val['n_valid']}/{val['n_candidates']} valid",
            (x0 + (len(rows) - 1) / 2, 0.02),
            xycoords=("data", "axes fraction"),
            ha="center",
            fontsize=8,
        )
        x0 += len(rows) + 1
    for name, xy in points.items():
        if xy:
            ax.scatter(*zip(*xy, strict=True), label=name, **styles[name])
    if validations:
        target, tol = validations[0]["target"], validations[0]["tolerance"]
        ax.axhspan(
            target - tol, target + tol, color="tab:green", alpha=0.12, label="target +/- tolerance"
        )
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.set_xticks(ticks, tick_labels, fontsize=7)
    else:
        ax.text(0.5, 0.5, "no validation runs yet", ha="center", transform=ax.transAxes)
    ax.set_xlabel("candidate (per model and round)")
    ax.set_ylabel("AoR (deg)")
    fig.tight_layout()
    return _png(fig)


def write_surrogate_figures(
    metrics_files: Sequence[str | Path], validation_files: Sequence[str | Path], out_dir: str | Path
) -> list[Path]:
    """parity_<method>.png per metrics file and candidates.png; returns the paths written."""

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
    for path, data in figures.items():
        write_bytes_atomic(path, data)
    return list(figures)
