"""`calibrated.md`: the calibrated.yaml document for people (same content, same order).

With a drum (a heap + drum document) the page also gives the drum target, and the tables of
combinations a drum AoR column (mean +/- std and the seeds behind it) and the drum target."""

from __future__ import annotations

from demcal.parameters import PARAMETERS, SYMBOLS


def _v(x, spec: str = "g") -> str:
    return "-" if x is None else format(x, spec)


def _aor(entry: dict | None) -> str:
    if not entry or entry["aor_mean"] is None:
        return "-"
    std = "" if entry["aor_std"] is None else f" +/- {entry['aor_std']:.2f}"
    run = entry.get("seeds_run") or entry["seeds"]
    failed = "" if run == entry["seeds"] else f"; {run - entry['seeds']} of {run} failed"
    return f"{entry['aor_mean']:.2f}{std} (mean of {entry['seeds']} seeds{failed})"


def _yes(x) -> str:
    return "-" if x is None else "yes" if x else "no"


def _family_table(members, scales) -> list[str]:
    f_cal, f_ref = scales["calibration"], scales["reference"]
    head = " | ".join(SYMBOLS[p] for p in PARAMETERS)
    drum = any(
        m["calibration_scale"].get("drum") or (m["reference_scale"] or {}).get("drum")
        for m in members
    )
    drum_head = "drum AoR (deg) | drum target | larger error (deg) | " if drum else ""
    both = " (heap and drum)" if drum else ""
    lines = [
        f"| id | source | {head} | AoR f = {_v(f_cal)} (deg) | target f = {_v(f_cal)} | "
        f"{drum_head}valid f = {_v(f_cal)}{both} | AoR f = {_v(f_ref)} (deg) | "
        f"{'drum AoR, reference reruns (deg) | ' if drum else ''}"
        f"seeds f = {_v(f_ref)} | valid f = {_v(f_ref)}{both} |",
        "|---|---|"
        + "---|" * len(PARAMETERS)
        + "---|---|"
        + "---|---|---|" * drum
        + "---|---|"
        + "---|" * drum
        + "---|---|",
    ]
    for m in members:
        cal, ref = m["calibration_scale"], m["reference_scale"]
        values = " | ".join(_v(m["parameters"][p]) for p in PARAMETERS)
        cells = ""
        if drum:
            d = cal.get("drum") or {}
            cells = (
                f"{_aor(d or None)} | {_v(d.get('target'))} | "
                f"{_v(cal.get('ranking_error'), '.2f')} | "
            )
        lines.append(
            f"| {m['id']} | {m['source']} | {values} | {_aor(cal)} | {_v(cal['target'])} | "
            f"{cells}{_yes(cal['valid'])} | {_aor(ref)} | "
            f"{_aor((ref or {}).get('drum')) + ' | ' if drum else ''}"
            f"{ref['statuses'] if ref else '-'} | "
            f"{_yes(ref['valid']) if ref else 'not rerun'} |"
        )
    return lines


def _posterior(entries) -> list[str]:
    if not entries:
        return ["No GrainLearning posterior was given."]
    lines = []
    for e in entries:
        drum = "" if e.get("drum_target") is None else f", drum target {e['drum_target']:g} deg"
        lines += [
            f"**{e['study']}**, iteration {e['iteration']} "
            f"({'converged' if e['converged'] else 'not converged'}): calibration scale "
            f"f = {_v(e['scale'])}, target {_v(e['target'])} deg{drum}; {e['draws']} draws from "
            f"the posterior mixture (seed {e['seed']}). The intervals belong to that scale and "
            f"target{'s' if drum else ''}.",
            "",
            "| parameter | prior range | 5 % | 50 % | 95 % | 90 % width / range |",
            "|---|---|---|---|---|---|",
        ]
        for p in PARAMETERS:
            i, (lo, hi) = e["intervals"][p], e["prior_ranges"][p]
            lines.append(
                f"| {SYMBOLS[p]} | [{lo:g}, {hi:g}] | {i['p05']:g} | {i['p50']:g} | "
                f"{i['p95']:g} | {i['width_fraction']:.0%} |"
            )
        lines.append("")
    return lines


def _identification(ident) -> list[str]:
    lines = [
        ident["statement"],
        "",
        "| parameter | posterior 90 % width / box | validated family range / box | verdict |",
        "|---|---|---|---|",
    ]
    for p, e in ident["parameters"].items():
        post, fam = e["posterior_width_fraction"], e["family_range_fraction"]
        lines.append(
            f"| {SYMBOLS[p]} | {'-' if post is None else f'{post:.0%}'} | "
            f"{'-' if fam is None else f'{fam:.0%}'} | {e['verdict'] or '-'} |"
        )
    lines += [
        "",
        "| pair | r (posterior draws) | r (validated family) | ridge |",
        "|---|---|---|---|",
    ]
    for c in ident["correlations"]:
        a, b = (SYMBOLS[p] for p in c["pair"])
        lines.append(
            f"| {a} - {b} | {_v(c['posterior_r'], '+.2f')} | {_v(c['family_r'], '+.2f')} | "
            f"{'yes' if c['pair'] in ident['ridge_pairs'] else ''} |"
        )
    lines += ["", f"Rule: {ident['rule']}."]
    return lines


def calibrated_markdown(doc: dict, figure: str | None = None) -> str:
    scales = doc["scales"]
    lines = [f"# Calibrated contact parameters: {doc['material']}", ""]
    lines.append(
        f"Measured AoR {doc['measured_aor']:g} deg (tolerance {_v(doc['tolerance'])} deg). "
        f"Reference scale (the answer) f = {_v(scales['reference'])}; calibration scale "
        f"(cheap runs) f = {_v(scales['calibration'])}."
    )
    if doc.get("drum_target") is not None:
        lines.append(
            f"Heap + drum: drum AoR target {doc['drum_target']:g} deg (the measured drum AoR), "
            "the same tolerance; a combination is valid only when both tests are and is ranked "
            "by the larger of its two errors."
        )
    if doc["correction"]:
        c = doc["correction"]
        lines.append(
            f"Calibration target {doc['calibration_target']:g} deg = measured AoR "
            f"{c['value_deg']:+.2f} deg ({c['method']}, round {c['round']})."
        )
    if doc["dem_runs"]:
        runs, wall = doc["dem_runs"], doc["wall_time_dem"] or {}
        lines.append(
            f"DEM runs: {runs['calibration_scale']:g} at f = {_v(scales['calibration'])}, "
            f"{runs['reference_scale']:g} at f = {_v(scales['reference'])} (DEM wall time "
            f"{_v(wall.get('calibration_scale'))} s and {_v(wall.get('reference_scale'))} s)."
        )
    lines += ["", "## Recommended combination", "", doc["recommendation"], ""]
    if doc["recommended"]:
        lines += ["| parameter | value |", "|---|---|"]
        lines += [f"| {SYMBOLS[p]} | {doc['recommended']['parameters'][p]:g} |" for p in PARAMETERS]
        lines.append("")
    lines += [f"Rule: {doc['rule']}", ""]
    if doc["closest"]:
        lines += ["Closest combinations:", ""]
        lines += _family_table(doc["closest"], scales) + [""]
    lines += [
        f"## Validated combinations ({len(doc['family'])})",
        "",
        "Every distinct combination that passed replicate validation (every seed ok, seed mean "
        "within tolerance"
        + (", in the heap and in the drum" if doc.get("drum_target") is not None else "")
        + ") at some scale, and every combination rerun at the reference scale.",
        "",
        *_family_table(doc["family"], scales),
        "",
        "## Credible intervals (GrainLearning posterior)",
        "",
        *_posterior(doc["posterior"]),
        "## What the heap and drum AoR identify"
        if doc.get("drum_target") is not None
        else "## What one AoR identifies",
        "",
        *_identification(doc["identification"]),
    ]
    if figure:
        lines += ["", f"Corner plot: `{figure}`."]
    return "\n".join(lines) + "\n"
