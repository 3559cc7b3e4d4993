"""Figures of one GrainLearning study (matplotlib, Agg backend), returned as PNG bytes.

A heap + drum study (tables with the drum columns) gets a second row of panels in
parameters_vs_aor.png: each parameter against the drum AoR, with the drum target."""

from __future__ import annotations

import io
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from demcal.parameters import PARAMETERS, SYMBOLS, ParameterRanges  # noqa: E402

FIGURE_NAMES = ("parameters_vs_aor.png", "sigma_ess.png", "posterior.png")
_LABELS = {p: f"${s.replace('mu_', chr(92) + 'mu_')}$" for p, s in SYMBOLS.items()}


def _png(fig: plt.Figure) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=120)
    plt.close(fig)
    return buffer.getvalue()


def parameters_vs_aor(
    tables: Sequence[pd.DataFrame],
    target: float,
    ranges: ParameterRanges,
    title: str = "",
    drum_target: float | None = None,
) -> bytes:
    """Each parameter against the simulated AoR, points coloured by iteration, target as a line;
    with drum columns in the tables `parameters_vs_observables` (heap and drum rows)."""
    if any("drum_aor" in t.columns for t in tables):
        return _png(parameters_vs_observables(tables, target, ranges, title, drum_target))
    fig, axes = plt.subplots(2, 2, figsize=(9, 7), sharey=True, constrained_layout=True)
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, max(len(tables), 1)))
    for ax, name, lo, hi in zip(axes.flat, PARAMETERS, ranges.lower, ranges.upper, strict=True):
        for k, table in enumerate(tables):
            ok = table[table["status"] == "ok"]
            ax.scatter(ok[name], ok["aor"], s=18, color=colours[k], label=f"iteration {k}")
        ax.axhline(target, color="crimson", lw=1.2, ls="--", label=f"target {target:g} deg")
        ax.set_xlim(lo - 0.02 * (hi - lo), hi + 0.02 * (hi - lo))
        ax.set_xlabel(_LABELS[name])
        ax.set_ylabel("AoR (deg)")
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(f"{title}: parameters against angle of repose")
    return _png(fig)


DRUM_ROWS = (
    ("aor", "status", "heap AoR"),
    ("drum_aor", "drum_status", "drum AoR"),
)


def parameters_vs_observables(
    tables: Sequence[pd.DataFrame],
    target: float,
    ranges: ParameterRanges,
    title: str = "",
    drum_target: float | None = None,
) -> plt.Figure:
    """Heap + drum: row 0 each parameter against the heap AoR (heap target), row 1 against the
    drum AoR (drum target); one point per run (one seed), points of a failed test left out."""
    fig, axes = plt.subplots(
        2, len(PARAMETERS), figsize=(16, 7), sharey="row", constrained_layout=True
    )
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, max(len(tables), 1)))
    for row, ((column, status, label), line) in enumerate(
        zip(DRUM_ROWS, (target, drum_target), strict=True)
    ):
        for ax, name, lo, hi in zip(axes[row], PARAMETERS, ranges.lower, ranges.upper, strict=True):
            for k, table in enumerate(tables):
                ok = table[table[status] == "ok"]
                ax.scatter(ok[name], ok[column], s=18, color=colours[k], label=f"iteration {k}")
            if line is not None:
                ax.axhline(line, color="crimson", lw=1.2, ls="--", label=f"target {line:g} deg")
            ax.set_xlim(lo - 0.02 * (hi - lo), hi + 0.02 * (hi - lo))
            ax.set_xlabel(_LABELS[name])
            ax.set_ylabel(f"{label} (deg, 1 seed per point)")
        axes[row, 0].legend(fontsize=8)
    fig.suptitle(f"{title}: parameters against the heap and the drum angle of repose")
    return fig


def sigma_ess(states: Sequence[dict], title: str = "") -> bytes:
    """sigma (log scale, with sigma_tol) and ESS (with its target) per iteration."""
    k = [s["iteration"] for s in states]
    fig, (ax_s, ax_e) = plt.subplots(1, 2, figsize=(9, 3.8), constrained_layout=True)
    ax_s.semilogy(k, [s["sigma"] for s in states], "o-")
    ax_s.axhline(states[-1]["settings"]["sigma_tol"], color="grey", ls=":", label="sigma_tol")
    ax_s.set_xlabel("iteration")
    ax_s.set_ylabel("sigma (relative variance)")
    ax_s.legend(fontsize=8)
    ax_e.plot(k, [s["ess"] for s in states], "o-")
    ax_e.axhline(states[-1]["settings"]["ess_target"], color="grey", ls=":", label="ESS target")
    ax_e.set_ylim(0.0, 1.05)
    ax_e.set_xlabel("iteration")
    ax_e.set_ylabel("effective sample size")
    ax_e.legend(fontsize=8)
    for ax in (ax_s, ax_e):
        ax.set_xticks(k)
    fig.suptitle(f"{title}: sigma and ESS")
    return _png(fig)


def posterior(state: dict, table: pd.DataFrame, ranges: ParameterRanges, title: str = "") -> bytes:
    """Marginal posterior of each parameter: weighted histogram of the last iteration.

    The bins span the samples of that iteration, which have usually contracted far inside the
    box; the axis label gives the configured range for scale.
    """
    weights = np.asarray(state["weights"], dtype=float)
    fig, axes = plt.subplots(2, 2, figsize=(9, 7), constrained_layout=True)
    for ax, name, lo, hi in zip(axes.flat, PARAMETERS, ranges.lower, ranges.upper, strict=True):
        values = table[name].to_numpy(dtype=float)
        v_lo, v_hi = values.min(), values.max()
        edges = np.linspace(v_lo, v_hi, 21) if v_hi > v_lo else np.array([v_lo, v_lo + 1e-9])
        ax.hist(values, bins=edges, weights=weights, color="steelblue", edgecolor="white")
        ax.axvline(state["posterior"]["mean"][name], color="crimson", ls="--", label="mean")
        ax.set_xlabel(f"{_LABELS[name]}  (range [{lo:g}, {hi:g}])")
        ax.set_ylabel("filter weight")
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(
        f"{title}: the filter's weighted ensemble (not a posterior), iteration {state['iteration']}"
    )
    return _png(fig)


def render_figures(
    states: Sequence[dict],
    tables: Sequence[pd.DataFrame],
    target: float,
    ranges: ParameterRanges,
    title: str = "",
    drum_target: float | None = None,
) -> dict[str, bytes]:
    """All figures of a study, keyed by FIGURE_NAMES (`drum_target`: a heap + drum study's)."""
    return {
        "parameters_vs_aor.png": parameters_vs_aor(tables, target, ranges, title, drum_target),
        "sigma_ess.png": sigma_ess(states, title),
        "posterior.png": posterior(states[-1], tables[-1], ranges, title),
    }
