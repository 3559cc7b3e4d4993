"""Corner (pair) plot: posterior draws with the validated combinations on top.

Lower triangle: every pair of parameters (draws as grey dots); validated combinations by
method (marker) and by their reference-scale verdict (colour); the recommended one as a star.
Diagonal: marginal histograms of the draws. Upper triangle: the correlation of the draws.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np

from demcal.parameters import PARAMETERS, SYMBOLS

MARKERS = {"grainlearning": "o", "nn": "^", "rf": "s"}
COLOURS = {True: "tab:green", False: "tab:red", None: "tab:blue"}
VERDICTS = {True: "valid at f_ref", False: "not valid at f_ref", None: "not rerun at f_ref"}


def corner_figure(doc: dict, draws: Sequence[np.ndarray], max_points: int = 3000) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = len(PARAMETERS)
    pooled = np.concatenate(draws) if len(draws) else np.empty((0, d))
    if len(pooled) > max_points:  # a fixed thinning keeps the figure light and reproducible
        pooled = pooled[:: int(np.ceil(len(pooled) / max_points))]
    box = doc["identification"]["box"]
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
    scales = doc["scales"]
    n_ref = next(
        (m["reference_scale"]["seeds"] for m in doc["family"] if m["reference_scale"]), None
    )
    fig.suptitle(
        f"{doc['material']}: posterior draws (grey, calibration scale f = {scales['calibration']}) "
        f"and validated combinations\n(calibration-scale AoR = replicate mean; colour: "
        f"reference scale f = {scales['reference']}"
        f"{'' if n_ref is None else f', mean of {n_ref} seeds'})",
        fontsize=10,
    )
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
