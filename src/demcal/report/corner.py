"""Corner (pair) plot: the reference-scale posterior's draws with the validated combinations on
top; without a posterior, GrainLearning's filter ensemble (calibration scale) in their place,
labelled so.

Lower triangle: every pair of parameters (draws as grey dots); validated combinations by
method (marker) and by their reference-scale verdict (colour); the recommended one as a star.
Diagonal: marginal histograms of the draws. Upper triangle: the correlation of the draws.
Axes: the posterior's prior box (else the filter ensemble's prior ranges), widened to every
member shown.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np

from demcal.parameters import PARAMETERS, SYMBOLS

MARKERS = {"grainlearning": "o", "nn": "^", "rf": "s"}
COLOURS = {True: "tab:green", False: "tab:red", None: "tab:blue"}
VERDICTS = {True: "valid at f_ref", False: "not valid at f_ref", None: "not rerun at f_ref"}


def _limits(doc: dict, pooled: np.ndarray) -> dict[str, tuple[float, float]]:
    boxes = []
    if doc["posterior"] is not None:
        boxes.append(doc["posterior"]["box"])
    else:
        boxes += [s["prior_ranges"] for s in doc["filter_ensemble"]["studies"]]
    boxes += [{p: [v, v] for p, v in m["parameters"].items()} for m in doc["family"]]
    if len(pooled):
        low, high = pooled.min(axis=0), pooled.max(axis=0)
        boxes.append({p: [low[j], high[j]] for j, p in enumerate(PARAMETERS)})
    out = {}
    for p in PARAMETERS:
        lo, hi = min(b[p][0] for b in boxes), max(b[p][1] for b in boxes)
        out[p] = (lo, hi) if hi > lo else (lo - 0.5, hi + 0.5)
    return out


def _title(doc: dict, n_draws: int) -> str:
    scales = doc["scales"]
    n_ref = next(
        (m["reference_scale"]["seeds"] for m in doc["family"] if m["reference_scale"]), None
    )
    if doc["posterior"] is not None:
        post = doc["posterior"]
        what = (
            f"posterior at the reference scale f = {post['scale']:g} (grey, {n_draws} draws; "
            f"ESS {post['sampling']['ess']:.0f})"
        )
    else:
        what = (
            f"GrainLearning's filter ensemble (grey, {n_draws} draws; calibration scale "
            f"f = {scales['calibration']}; not a posterior)"
        )
    return (
        f"{doc['material']}: {what}\nand the validated combinations (calibration-scale AoR = "
        f"replicate mean; colour: reference scale f = {scales['reference']}"
        f"{'' if n_ref is None else f', mean of {n_ref} seeds'})"
    )


def corner_figure(
    doc: dict,
    draws: Sequence[np.ndarray],
    posterior_draws: np.ndarray | None = None,
    max_points: int = 3000,
) -> bytes:
    """The figure (PNG bytes): `posterior_draws` (the reference-scale posterior's, with
    doc["posterior"]) when given, else the filter-ensemble `draws` of each GL study pooled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = len(PARAMETERS)
    if posterior_draws is not None:
        pooled = np.asarray(posterior_draws, dtype=float).reshape(-1, d)
    else:
        pooled = np.concatenate(draws) if len(draws) else np.empty((0, d))
    n_draws = len(pooled)
    if len(pooled) > max_points:  # a fixed thinning keeps the figure light and reproducible
        pooled = pooled[:: int(np.ceil(len(pooled) / max_points))]
    box = _limits(doc, pooled)
    fig, axes = plt.subplots(d, d, figsize=(10, 10))
    for i in range(d):
        for j in range(d):
            ax = axes[i, j]
            lim_x = box[PARAMETERS[j]]
            if i < j:
                _upper(ax, pooled, i, j)
                continue
            if i == j:
                if len(pooled):
                    ax.hist(pooled[:, i], bins=30, range=lim_x, color="0.6")
                ax.set_yticks([])
            else:
                _pair(ax, doc, pooled, i, j)
                ax.set_ylim(*box[PARAMETERS[i]])
            ax.set_xlim(*lim_x)
            if i == d - 1:
                ax.set_xlabel(SYMBOLS[PARAMETERS[j]])
            if j == 0 and i > 0:
                ax.set_ylabel(SYMBOLS[PARAMETERS[i]])
    _legend(fig, doc)
    fig.suptitle(_title(doc, n_draws), fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    plt.close(fig)
    return buffer.getvalue()


def _pair(ax, doc, pooled, i, j) -> None:
    if len(pooled):
        ax.scatter(pooled[:, j], pooled[:, i], s=2, color="0.75", rasterized=True)
    for m in doc["family"]:
        ref = m["reference_scale"]
        verdict = None if ref is None else ref["valid"]
        ax.scatter(
            m["parameters"][PARAMETERS[j]],
            m["parameters"][PARAMETERS[i]],
            s=30,
            marker=MARKERS.get(m["method"], "D"),
            color=COLOURS[verdict],
            edgecolor="k",
            linewidth=0.4,
        )
    chosen = doc["recommended"]
    if chosen:
        ax.scatter(
            chosen["parameters"][PARAMETERS[j]],
            chosen["parameters"][PARAMETERS[i]],
            s=160,
            marker="*",
            color="gold",
            edgecolor="k",
            zorder=5,
        )


def _upper(ax, pooled, i, j) -> None:
    ax.set_axis_off()
    if len(pooled) > 2 and np.std(pooled[:, i]) > 0 and np.std(pooled[:, j]) > 0:
        r = np.corrcoef(pooled[:, i], pooled[:, j])[0, 1]
        ax.text(0.5, 0.5, f"r = {r:+.2f}", ha="center", va="center", fontsize=9 + 6 * abs(r))


def _legend(fig, doc) -> None:
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], ls="", marker=MARKERS.get(m, "D"), color="0.3", label=m)
        for m in dict.fromkeys(f["method"] for f in doc["family"])
    ]
    handles += [
        Line2D([], [], ls="", marker="o", color=c, label=VERDICTS[v]) for v, c in COLOURS.items()
    ]
    handles.append(Line2D([], [], ls="", marker="*", color="gold", ms=12, label="recommended"))
    # above the grid: any panel would hide a correlation or points
    fig.legend(
        handles=handles,
        loc="upper center",
        ncol=len(handles),
        fontsize=8,
        frameon=False,
        bbox_to_anchor=(0.5, 0.925),
    )
