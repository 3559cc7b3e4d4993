"""The design report: design.yaml (the document), design.md (tables and a verdict per candidate),
one figure (per candidate, the expected 90 % interval widths beside today's), and the line
calibrated.md gives the most informative next test."""

from __future__ import annotations

import io

import numpy as np

from demcal.parameters import PARAMETERS, SYMBOLS


def _pct(x: float) -> str:
    return f"{x:.0%}"


def next_measurement(doc: dict) -> str:
    """One sentence: the most informative candidate and what it is expected to do."""
    name = doc.get("most_informative")
    if name is None:
        return "Next measurement: no candidate test was assessed."
    c = doc["candidates"][name]
    e = c["expected"]
    widths = ", ".join(
        f"{SYMBOLS[p]} {e['width90_fraction'][p]['before']:.2f} -> "
        f"{e['width90_fraction'][p]['after']:.2f}"
        for p in PARAMETERS
    )
    text = (
        f"Next measurement: the drum at Froude {c['froude']:g} is expected to be the most "
        f"informative of {len(doc['candidates'])} candidates (expected information gain "
        f"{e['information_gain_bits']:.2f} bits): posterior volume "
        f"-{_pct(e['volume_reduction'])}, branches "
        f"separated in {_pct(e['separation_probability'])} of the simulated truths; 90 % "
        f"widths (fraction of the box) {widths} (design.md; the stage's DEM cost: "
        f"{doc['dem_cost']['runs']} drum runs, {doc['dem_cost']['wall_time_s']:.0f} s of DEM "
        "wall time)."
    )
    tied = doc.get("equally_informative", [name])[1:]
    if tied:
        margins = doc["gain_below_leader"]
        others = "; ".join(
            f"the drum at Froude {doc['candidates'][n]['froude']:g} "
            f"({margins[n]['bits']:.2f} +- {margins[n]['se']:.2f} bits less)"
            for n in tied
        )
        text += (
            f" Not told apart from it on {e['truths']} simulated truths (gain difference within "
            f"2 standard errors): {others}; any of these is as good a next test."
        )
    if not e["ess_ok"]:
        text += " Rough: the reweighted posterior's ESS is below the minimum."
    return text


def design_markdown(doc: dict, material: str, figure: str | None = None) -> str:
    cur, s = doc["current"], doc["settings"]
    meas = ", ".join(f"{m['name']} {m['value']:g} deg" for m in doc["measurements"])
    branches = cur["branches"]
    lines = [
        f"# Which measurement next: {material}",
        "",
        next_measurement(doc),
        "",
        f"Current posterior: measured {meas}; ESS {cur['ess']:.0f} over "
        f'{2 * cur["n_points"]} points. Each candidate: {s["truths"]} "true" parameter sets '
        f"drawn from it, one simulated measurement each (emulator mean + N(0, sigma_meas^2 + "
        f"sigma_seed^2/{s['n_meas']} + s_emulator^2), sigma_meas = "
        f"{s['candidate_uncertainty']:g} deg), the posterior reweighted by its likelihood "
        "(docs/design.md). Ranked by the expected information gain (+- its Monte Carlo "
        "standard error over the truths; below the first: the paired difference on the same "
        "truths).",
        "",
        "| candidate | Froude | information gain (bits) | below the first (bits) | volume "
        "reduction | P(branches separated) | ESS after (median) | drum runs (ok) | DEM wall "
        "time (s) |",
        "|---|--:|--:|--:|--:|--:|--:|--:|--:|",
    ]
    margins = doc.get("gain_below_leader", {})
    for name in doc["ranking"]:
        c = doc["candidates"][name]
        e, cost = c["expected"], c["dem_cost"]
        flag = "" if e["ess_ok"] else " (low)"
        below = (
            f"{margins[name]['bits']:.2f} +- {margins[name]['se']:.2f}" if name in margins else "-"
        )
        lines.append(
            f"| {name} | {c['froude']:g} | {e['information_gain_bits']:.2f} +- "
            f"{e['information_gain_se']:.2f} | {below} | "
            f"{_pct(e['volume_reduction'])} | {_pct(e['separation_probability'])} | "
            f"{e['ess_after']['median']:.0f}{flag} | {cost['runs']} ({cost['ok']}) | "
            f"{cost['wall_time_s']:.0f} |"
        )
    total = doc["dem_cost"]
    lines += [
        "",
        f"DEM cost of the stage: {total['runs']} drum runs ({total['ok']} ok), "
        f"{total['wall_time_s']:.0f} s of DEM wall time (the runs' own times; a run reused "
        f"from the run cache counts its original time); analysis {doc['seconds']:.0f} s.",
        "",
        "## Expected 90 % interval widths (fraction of the box)",
        "",
        "Today's and, per candidate, the mean over the simulated truths (10-90 % of them).",
        "",
        "| parameter | today | " + " | ".join(doc["ranking"]) + " |",
        "|---|--:|" + "--:|" * len(doc["ranking"]),
    ]
    for p in PARAMETERS:
        first = doc["candidates"][doc["ranking"][0]]["expected"] if doc["ranking"] else None
        today = first["width90_fraction"][p]["before"] if first else float("nan")
        cells = []
        for name in doc["ranking"]:
            w = doc["candidates"][name]["expected"]["width90_fraction"][p]
            cells.append(f"{w['after']:.2f} ({w['after_p10']:.2f}-{w['after_p90']:.2f})")
        lines.append(f"| {SYMBOLS[p]} | {today:.2f} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Branches of the current solution set",
        "",
        f"{len(branches['branches'])} branches along the ridge of "
        f"{', '.join(SYMBOLS[p] for p in branches['parameters'])} ({branches['method']}); "
        f"separated = the posterior after the test puts >= {_pct(s['separated_mass'])} of its "
        "mass on the simulated truth's branch.",
        "",
        "| branch | mass today | " + " | ".join(f"median {SYMBOLS[p]}" for p in PARAMETERS) + " |",
        "|--:|--:|" + "--:|" * len(PARAMETERS),
    ]
    for b, branch in enumerate(branches["branches"]):
        med = " | ".join(f"{branch['median'][p]:.3g}" for p in PARAMETERS)
        lines.append(f"| {b} | {_pct(branch['mass'])} | {med} |")
    lines += [
        "",
        "## Candidate emulators",
        "",
        "Spread over the box: the std of the emulator's mean over the prior box; the Sobol "
        "indices S_T share out that spread, so they mean little when it is near the seed noise.",
        "",
    ]
    lines += [
        "| candidate | runs used | seed noise (deg) | hold-out MAE (deg) | spread over the box "
        "(deg) | " + " | ".join(f"S_T {SYMBOLS[p]}" for p in PARAMETERS) + " |",
        "|---|--:|--:|--:|--:|" + "--:|" * len(PARAMETERS),
    ]
    for name in doc["ranking"]:
        c = doc["candidates"][name]
        em, st = c["emulator"], c["sensitivity"]
        mae = em.get("holdout", {}).get("mae")
        lines.append(
            f"| {name} | {em['rows']} | {em['seed_noise']:.2f} | "
            f"{'-' if mae is None else format(mae, '.2f')} | {c['response_std']:.2f} | "
            + " | ".join(f"{st[p]['ST']:.2f}" for p in PARAMETERS)
            + " |"
        )
    low = [n for n in doc["ranking"] if not doc["candidates"][n]["expected"]["ess_ok"]]
    if low:
        lines += [
            "",
            f"ESS too low for {', '.join(low)}: the reweighted posterior rests on fewer than "
            f"{doc['candidates'][low[0]]['expected']['min_ess']:.0f} effective points for at "
            "least half the truths; its widths are rough (more posterior.points would help).",
        ]
    if figure:
        lines += ["", f"Figure: `{figure}`."]
    return "\n".join(lines) + "\n"


def design_figure(doc: dict) -> bytes:
    """Grouped bars per parameter: today's 90 % width and each candidate's expected one (error
    bars: 10-90 % over the simulated truths)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = doc["ranking"]
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    n = len(names) + 1
    x = np.arange(len(PARAMETERS))
    step = 0.8 / n
    first = doc["candidates"][names[0]]["expected"] if names else None
    today = [first["width90_fraction"][p]["before"] if first else np.nan for p in PARAMETERS]
    ax.bar(x - 0.4 + step / 2, today, step, color="0.6", label="today")
    for k, name in enumerate(names, start=1):
        w = doc["candidates"][name]["expected"]["width90_fraction"]
        after = np.array([w[p]["after"] for p in PARAMETERS])
        err = np.array(
            [
                [w[p]["after"] - w[p]["after_p10"], w[p]["after_p90"] - w[p]["after"]]
                for p in PARAMETERS
            ]
        ).T
        ax.bar(x - 0.4 + step * (k + 0.5), after, step, yerr=err, capsize=2, label=f"+ {name}")
    ax.set_xticks(x, [SYMBOLS[p] for p in PARAMETERS])
    ax.set_ylabel("90 % interval width / box width")
    ax.set_ylim(0, 1)
    ax.set_title("Expected posterior widths after adding each candidate test")
    ax.legend(fontsize=8, ncol=min(n, 5), loc="upper center", bbox_to_anchor=(0.5, -0.08))
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    plt.close(fig)
    return buffer.getvalue()
