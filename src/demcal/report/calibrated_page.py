"""`calibrated.md`: the calibrated.yaml document for people (same content, same order): the
recommendation, the validated family, the reference-scale posterior with its verdicts, ridges,
error model and sampling diagnostics, and GrainLearning's filter ensemble, labelled as such.

With a drum (a heap + drum document) the page also gives the drum target, and the tables of
combinations a drum AoR column (mean +/- std and the seeds behind it) and the drum target."""

from __future__ import annotations

from demcal.parameters import PARAMETERS, SYMBOLS
from demcal.report.check import check_lines, refinement_runs
from demcal.report.large_heap import scale_sentence


def _v(x, spec: str = "g") -> str:
    return "-" if x is None else x if isinstance(x, str) else format(x, spec)


def _aor(entry: dict | None) -> str:
    if not entry or entry["aor_mean"] is None:
        return "-"
    std = "" if entry["aor_std"] is None else f" +/- {entry['aor_std']:.2f}"
    run = entry.get("seeds_run") or entry["seeds"]
    failed = "" if run == entry["seeds"] else f"; {run - entry['seeds']} of {run} failed"
    return f"{entry['aor_mean']:.2f}{std} (mean of {entry['seeds']} seeds{failed})"


def _large(block: dict | None) -> str:
    if not block:
        return "-"
    sd = "" if block["aor_limit_sd"] is None else f" +/- {block['aor_limit_sd']:.2f}"
    return f"{block['aor_limit']:.2f}{sd}"


def _yes(x) -> str:
    return "-" if x is None else "yes" if x else "no"


def _target_aor(block: dict | None) -> str:
    """A member's AoR at the target scale (the scale law's continuation) +- its sd."""
    if not block or block["aor_mean"] is None:
        return "-"
    sd = "" if block["aor_sd"] is None else f" +- {block['aor_sd']:.2f}"
    return f"{block['aor_mean']:.2f}{sd}"


def _family_table(members, scales) -> list[str]:
    f_cal, f_ref, f_check = scales["calibration"], scales["reference"], scales.get("check")
    f_target = scales.get("target")  # the measurement's scale, beyond the reference one
    judged = f" (judged at f = {_v(f_target)})" if f_target is not None else ""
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
        f"seeds f = {_v(f_ref)} | valid{judged or f' f = {_v(f_ref)}'}{both} | "
        + (f"AoR f = {_v(f_target)} (deg, scale law) | " if judged else "")
        + "large heap (deg, extrapolated) |"
        + (f" AoR f = {_v(f_check)} (deg, direct) |" if f_check else ""),
        "|---|---|"
        + "---|" * len(PARAMETERS)
        + "---|---|"
        + "---|---|---|" * drum
        + "---|---|"
        + "---|" * drum
        + "---|---|---|"
        + "---|" * bool(judged)
        + "---|" * bool(f_check),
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
            f"{_yes(ref['valid']) if ref else 'not rerun'} | "
            + (f"{_target_aor((ref or {}).get('target_scale'))} | " if judged else "")
            + f"{_large(m.get('large_heap'))} |"
            + (f" {_aor(m.get('check_scale'))} |" if f_check else "")
        )
    return lines


def _filter_ensemble(block: dict) -> list[str]:
    entries = block["studies"]
    if not entries:
        return [block["note"], "", "No GrainLearning study was given.", ""]
    lines = [block["note"], ""]
    for e in entries:
        drum = "" if e.get("drum_target") is None else f", drum target {e['drum_target']:g} deg"
        runs = "" if e.get("dem_runs") is None else f", {e['dem_runs']} DEM runs"
        lines += [
            f"**{e['study']}**, iteration {e['iteration']} "
            f"({'converged' if e['converged'] else 'not converged'}{runs}): calibration scale "
            f"f = {_v(e['scale'])}, target {_v(e['target'])} deg{drum}; {e['draws']} draws from "
            f"the filter's last mixture (seed {e['seed']}). The ranges belong to that scale and "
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


def _pct(x) -> str:
    return "-" if x is None else f"{x:.0%}"


def _error_model(post: dict) -> list[str]:
    em = post["error_model"]
    parts = []
    for name, o in em["observables"].items():
        parts.append(
            f"{name} {_v(o['value'])} deg: measurement uncertainty {_v(o['sigma_meas'])} deg, "
            f"seed noise {_v(o['sigma_seed'], '.2f')} deg at the {o['sigma_seed_scale']} scale "
            f"({o['sigma_seed_source']}), measured on {o['n_meas']} "
            f"packing{'s' if o['n_meas'] != 1 else ''}"
        )
    lines = [f"Error model: {'; '.join(parts)}."]
    off, emulators = em["offset"], em["emulators"]
    sentence = []
    if off is not None:
        sentence.append(
            f"Scale transfer f = {_v(post['calibration_scale'])} -> f = {_v(post['scale'])}: "
            f"{off['law']} with b ~ N({off['b_mean']:g}, {off['b_std']:g}^2), conditioned on the "
            f"measured offsets of {off['reference_combinations']} combinations run at both scales"
        )
    for name, e in emulators.items():
        held = e.get("held_out_combinations")
        sentence.append(
            f"{name} emulator on {_v(e['runs'])} DEM runs at f = {_v(post['calibration_scale'])}, "
            f"hold-out MAE {_v(e['holdout_mae'], '.2f')} deg"
            + ("" if not held else f" ({held} combinations held out)")
        )
    if sentence:
        lines += ["", "; ".join(sentence) + "."]
    return lines


def _prior_cell(entry: dict | None) -> str:
    """The prior of one parameter in a few words (calibrated.yaml's `priors` entry)."""
    if not entry:
        return "uniform"
    if entry["kind"] == "fixed":
        return f"fixed at {entry['value']:g}"
    if entry["kind"] == "normal":
        return f"normal({entry['normal']['mean']:g}, {entry['normal']['std']:g})"
    spec = entry["lognormal"]
    return f"lognormal(median {spec['median']:g}, sigma {spec['sigma']:g})"


def _reference_posterior(post: dict | None, ident: dict, priors: dict | None = None) -> list[str]:
    if post is None:
        lines = [ident["statement"], ""]
        if ident["family_extent"]:
            lines += [
                f"The validated family ({ident['family_basis']}) reaches, as fractions of the "
                "prior box (no verdict follows from it):",
                "",
                "| parameter | family min - max | range / box |",
                "|---|---|---|",
            ]
            for p, e in ident["family_extent"].items():
                lines.append(
                    f"| {SYMBOLS[p]} | {e['min']:g} - {e['max']:g} | {_pct(e['fraction'])} |"
                )
            lines.append("")
        return lines
    sampling, draws = post["sampling"], post["draws"]
    sens = post["sensitivity"]
    prior_words = (
        "over a uniform prior on the box below"
        if not priors
        else "over the prior below (the material file's priors, truncated to the box; uniform on "
        "the box where none is given; a fixed parameter is not calibrated)"
    )
    lines = [
        f"The posterior of the parameters at the reference scale f = {_v(post['scale'])} given "
        f"the measurement{'s' if len(post['error_model']['observables']) > 1 else ''} "
        f"({', '.join(post['error_model']['observables'])}), {prior_words}; every DEM run of "
        "the material informs it (cheap runs through the emulator, "
        "reference reruns through the scale-transfer offset). S_T: the largest total Sobol index "
        f"over {', '.join(sens)} (how much the test responds to the parameter at all).",
        "",
        f"| parameter | box | {'prior | ' if priors else ''}5 % | 50 % | 95 % | 90 % width / box "
        "| S_T | verdict |",
        "|---|---|" + "---|" * bool(priors) + "---|---|---|---|---|---|",
    ]
    for p in PARAMETERS:
        i, (lo, hi), v = post["intervals"][p], post["box"][p], ident["parameters"][p]
        prior = f"{_prior_cell(priors.get(p))} | " if priors else ""
        lines.append(
            f"| {SYMBOLS[p]} | [{lo:g}, {hi:g}] | {prior}{i['p05']:g} | {i['p50']:g} | "
            f"{i['p95']:g} | {_pct(i['width90_fraction'])} | {_v(v['total_sobol'], '.2f')} | "
            f"{v['verdict']} |"
        )
    lines += ["", ident["statement"], ""]
    if ident["ridge_pairs"]:
        lines += ["Ridges (weighted posterior rank correlation):", ""]
        for r in ident["ridge_pairs"]:
            a, b = (SYMBOLS[p] for p in r["parameters"])
            lines.append(f"- {a} - {b}: r = {r['r']:+.2f}; {r['meaning']}.")
        lines.append("")
    else:
        lines += ["No pair of parameters lies on a ridge (rule below).", ""]
    fam = ident["family_extent"] or {}
    lines += [
        f"How far the solutions reach: the posterior's 5-95 % interval beside the validated "
        f"family ({ident['family_basis']}), both as fractions of the box.",
        "",
        "| parameter | posterior 5 - 95 % | / box | family min - max | / box |",
        "|---|---|---|---|---|",
    ]
    for p in PARAMETERS:
        e, f = ident["posterior_extent"][p], fam.get(p)
        family = "-" if f is None else f"{f['min']:g} - {f['max']:g}"
        lines.append(
            f"| {SYMBOLS[p]} | {e['min']:g} - {e['max']:g} | {_pct(e['fraction'])} | {family} | "
            f"{_pct(None if f is None else f['fraction'])} |"
        )
    lines += ["", *_error_model(post), ""]
    mc = sampling["mc_error_fraction"]
    lines += [
        f"Sampling: {sampling['method']}; ESS {sampling['ess']:.0f}, Monte Carlo error "
        f"{'-' if mc is None else f'{mc:.2%}'} of the box (largest difference of an interval end "
        "between the two scrambles) "
        f"({'converged' if sampling['converged'] else 'NOT converged'})"
        + ("" if draws is None else f"; {draws} resampled draws in the corner plot")
        + ".",
        "",
        f"Rule: {ident['rule']}",
        "",
    ]
    return lines


def calibrated_markdown(doc: dict, figure: str | None = None) -> str:
    scales = doc["scales"]
    lines = [f"# Calibrated contact parameters: {doc['material']}", ""]
    answer = (
        f"Reference scale (the answer) f = {_v(scales['reference'])}"
        if scales.get("target") is None
        else f"Target scale (the answer, the measurement's) f = {_v(scales['target'])}; "
        f"reference scale f = {_v(scales['reference'])}"
    )
    lines.append(
        f"Measured AoR {doc['measured_aor']:g} deg (tolerance {_v(doc['tolerance'])} deg). "
        f"{answer}; calibration scale (cheap runs) f = {_v(scales['calibration'])}."
    )
    if doc.get("measurements"):  # where each measured value and its uncertainty come from
        lines.append(f"Measurements: {'; '.join(doc['measurements'])}.")
    lines.append(scale_sentence(doc["recommended"], scales))
    if doc.get("drum_target") is not None:
        lines.append(
            f"Heap + drum: drum AoR target {doc['drum_target']:g} deg (the measured drum AoR), "
            "the same tolerance; a combination is valid only when both tests are and is ranked "
            "by the larger of its two errors."
        )
    if doc.get("priors"):
        known = "; ".join(f"{SYMBOLS[p]} {_prior_cell(e)}" for p, e in doc["priors"].items())
        lines.append(
            f"Priors from the material file: {known} (the others uniform on their range); a "
            "fixed parameter is not calibrated and every combination below holds its value."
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
            + refinement_runs(
                doc.get("predictive_check"), _v(scales["calibration"]), _v(scales["reference"])
            )
        )
    if doc.get("next_measurement"):
        lines.append(doc["next_measurement"])
    lines += ["", "## Recommended combination", "", doc["recommendation"], ""]
    if doc["recommended"]:
        lines += ["| parameter | value |", "|---|---|"]
        lines += [f"| {SYMBOLS[p]} | {doc['recommended']['parameters'][p]:g} |" for p in PARAMETERS]
        lines.append("")
    lines += [f"Rule: {doc['rule']}", ""]
    lines += check_lines(doc.get("predictive_check"))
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
        "## Posterior at the reference scale",
        "",
        *_reference_posterior(doc["posterior"], doc["identification"], doc.get("priors")),
        "## GrainLearning's filter ensemble (calibration scale; not a posterior)",
        "",
        *_filter_ensemble(doc["filter_ensemble"]),
    ]
    if figure:
        lines += ["", f"Corner plot: `{figure}`."]
    return "\n".join(lines) + "\n"
