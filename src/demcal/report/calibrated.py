"""One answer per material: the recommended combination, the validated family, the
reference-scale posterior and what it identifies.

`calibrated_document` returns a plain dict (written as `calibrated.yaml`) with these keys:

- `format` ("demcal-calibrated/2"; /1 had the GrainLearning intervals as `posterior` and a
  family/mixture-based `identification`), `material`, `measured_aor`, `measurements` (one line
  per measurement: its value and where its uncertainty comes from, e.g. "heap_aor 33 deg: mean
  of 5 repeats, std 0.71 deg, standard error 0.32 deg"), `tolerance`,
  `scales {calibration, reference}` (size factors; null when unknown), `contact` (when the
  caller gives it: `bulk.contact.contact_record`, the law and the material constants the
  contact parameters are for, which `demcal export` reads),
  `calibration_target` and `correction {method, value_deg, round}` of the last reference round
  (null without one), `dem_runs` and `wall_time_dem` `{calibration_scale, reference_scale}`
  summed over reference rounds (each round records the runs it spent).
- `rule`: the recommendation rule in words; `recommended`: one family member or null;
  `recommendation`: a plain sentence; `closest`: up to 3 members (when nothing is recommended).
- `family`: every distinct replicate-validated combination, each with `id` (F1, F2, ...),
  `source`, `method`, `parameters {4}`, `calibration_scale {scale, target, aor_mean,
  aor_std, seeds, statuses, valid}` and `reference_scale {scale, round, target, aor_mean,
  aor_std, seeds, statuses, abs_error, valid}` (null when not rerun there); `seeds` = the number
  of seeds behind the mean; `large_heap {law, b, aor_limit, aor_limit_sd, seeds}`: the AoR in
  the large-heap limit by the scale law through the two scales' means (`report.large_heap`;
  null when not rerun at the reference scale). With the direct check at a large scale
  (config `check_scale`, docs/scale_transfer.md) `scales` gains `check` (its size factor) and
  every member `check_scale {scale, aor_mean, aor_std, seeds, seeds_run, statuses,
  minus_measured}` (null when not checked): direct heaps, measured, not extrapolated. When the
  measurement belongs to a larger heap (config heap.target_scale) `scales` gains `target` (its
  size factor, or 'limit') and each `reference_scale` entry `target_scale {scale, aor_mean,
  aor_sd, abs_error, model}`: the AoR there by the scale law continued from the member's two
  seed means, which its `abs_error` and `valid` are judged by.
- `priors` (only when the material file gives priors, after `scales`): the file's `priors:` as
  given, per parameter `{value: x}`, `{normal: {mean, std}}` or `{lognormal: {median, sigma}}`
  with `kind` and the `range` it is truncated to (config/README.md, "Priors: what you already
  know"). A fixed parameter is written as given wherever a combination or an interval names it
  (the family, the recommendation, the posterior's intervals: its value, not rounded), and its
  verdict is "fixed by the prior".
- `posterior`: the reference-scale posterior (`demcal posterior`, docs/posterior.md) in brief,
  null when none was given: `scale` (reference), `calibration_scale`, `box`, `error_model
  {observables {obs: {value, sigma_meas, sigma_seed, sigma_seed_scale, sigma_seed_source,
  n_meas}}, offset {law, b_mean, b_std, reference_combinations}, emulators {obs: {runs,
  holdout_mae, held_out_combinations}}}`, `sampling {method, ess, mc_error_fraction,
  converged}`, `intervals {p: {p05, p25, p50, p75, p95, width90_fraction, width50_fraction}}`,
  `sensitivity {obs: {p: {S1, ST}}}`, `draws` (see `demcal.report.posterior`).
- `identification`: from that posterior only: `{rule, parameters {p: {verdict, reason,
  width90_fraction, total_sobol}}, ridge_pairs [{parameters, r, meaning}], statement,
  family_basis, family_extent {p: {min, max, fraction}}, posterior_extent {p: {min, max,
  fraction}}}`; without a posterior no verdicts and a statement saying so.
- `filter_ensemble`: `{note, studies}`: GrainLearning's last mixture per study, the filter's
  ensemble at the calibration scale (not a posterior), `studies` = `[{study, iteration, scale,
  target, converged, draws, seed, prior_ranges, intervals {parameter: {p05, p50, p95,
  width_fraction}}, dem_runs}]`.

With `demcal calibrated --design design.yaml` (the design stage, docs/design.md) the document
ends with `next_measurement`: one sentence naming the most informative candidate test and its
expected effect, also a line of calibrated.md.

Heap + drum (validations with a `drum_target`, `demcal.validation`): after `tolerance` come
`observables` ([heap_aor, drum_aor]) and `drum_target` (the measured drum AoR the drum runs were
validated against); the rule gets RULE_DRUM; each family member's `calibration_scale` gets
`abs_error`, `drum {target, aor_mean, aor_std, seeds, seeds_run, statuses, abs_error}` and
`ranking_error` (`demcal.report.family`); a filter-ensemble study on heap + drum gets
`drum_target` after `target`. None of these keys exists in a heap-only document.

Numbers are rounded: parameters and posterior intervals to 4 significant digits, AoR to
0.01 deg, filter-ensemble width fractions to 0.001, Sobol indices and ridge correlations to 0.01.
"""

from collections.abc import Sequence

import numpy as np
import yaml

from demcal.parameters import PARAMETERS
from demcal.report.family import family, has_drum
from demcal.report.inputs import state_drum_target
from demcal.report.large_heap import large_heap
from demcal.report.numbers import significant, two_decimals
from demcal.report.posterior import FILTER_NOTE, identification, not_computed, posterior_summary
from demcal.report.recommendation import (
    RULE,
    RULE_DRUM,
    closest,
    recommend,
    recommendation_sentence,
)

FORMAT = "demcal-calibrated/2"
INTERVALS = (5, 50, 95)


def intervals(
    states: Sequence[dict], draws: Sequence[np.ndarray], f_cal, seed: int = 0
) -> list[dict]:
    out = []
    for state, x in zip(states, draws, strict=True):
        lo = np.array([state["ranges"][p][0] for p in PARAMETERS], dtype=float)
        hi = np.array([state["ranges"][p][1] for p in PARAMETERS], dtype=float)
        q = np.percentile(x, INTERVALS, axis=0)
        width = np.where(hi > lo, hi - lo, 1.0)
        drum = state_drum_target(state)
        out.append(
            {
                "study": f"gl_{state['attempt']}",
                "iteration": int(state["iteration"]),
                "scale": f_cal,
                "target": two_decimals(state.get("target", {}).get("aor")),
                **({} if drum is None else {"drum_target": two_decimals(drum)}),
                "converged": bool(state["converged"]),
                "draws": len(x),
                "seed": seed,
                "prior_ranges": {
                    p: [significant(a), significant(b)]
                    for p, a, b in zip(PARAMETERS, lo, hi, strict=True)
                },
                "intervals": {
                    p: {
                        "p05": significant(q[0, i]),
                        "p50": significant(q[1, i]),
                        "p95": significant(q[2, i]),
                        "width_fraction": round(float((q[2, i] - q[0, i]) / width[i]), 3),
                    }
                    for i, p in enumerate(PARAMETERS)
                },
            }
        )
    return out


def calibrated_document(
    material,
    states: Sequence[dict],
    draws: Sequence[np.ndarray],
    validations: Sequence[dict],
    references: Sequence[dict],
    seed: int = 0,
    summaries: dict | None = None,
    posterior: dict | None = None,
    posterior_draws: np.ndarray | None = None,
    contact: dict | None = None,
    checks: Sequence[dict] = (),
) -> dict:
    """The calibrated.yaml content (module docstring); `draws[i]` are draws of the filter
    ensemble of `states[i]` (physical units), `validations` the calibration-scale validation
    summaries, `summaries` the GrainLearning summaries by study (for the runs behind each
    ensemble), `posterior` the `demcal-posterior/1` document (or None) and `posterior_draws`
    its resampled draws, `checks` the direct check at a large scale
    (`demcal.scale.check.checked_aor`; none when the workflow did not run it)."""
    refs = sorted(references, key=lambda r: int(r["round"]))
    last = refs[-1] if refs else None
    f_cal = (
        last["calibration_scale"]
        if last
        else next((v["scale"] for v in validations if v.get("scale")), None)
    )
    scales = {"calibration": f_cal, "reference": last["reference_scale"] if last else None}
    if checks:
        scales["check"] = checks[0]["scale"]
    if last and last.get("target_scale"):  # the measurement's own scale, beyond the reference
        scales["target"] = last["target_scale"]["target_scale"]
    members = family(validations, refs, f_cal, checks)
    for member in members:
        member["large_heap"] = large_heap(member)
    chosen = recommend(members)
    tolerance = next(
        (float(x["tolerance"]) for x in (*refs[::-1], *validations)), None
    )  # the latest reference round's, else the validations'
    replicates = int(last["replicates"]) if last else None
    drum_target = next((float(v["drum_target"]) for v in validations if has_drum(v)), None)
    if drum_target is None:
        drum_target = next((t for t in map(state_drum_target, states) if t is not None), None)
    rule = RULE.format(replicates=replicates or "R", tolerance=tolerance or 0)
    if drum_target is not None:
        rule += RULE_DRUM.format(tolerance=tolerance or 0)

    def per_scale(key, cast):
        if not refs:
            return None
        return {
            s: cast(sum(float((r.get(key) or {}).get(s) or 0) for r in refs))
            for s in ("calibration_scale", "reference_scale")
        }

    # the prior box of the posterior (its own box when given): what the family's extent is a
    # fraction of
    box = (material.surrogate_ranges.lower_array, material.surrogate_ranges.upper_array)
    ensemble = intervals(states, draws, f_cal, seed)
    # a stage that had too few runs wrote why instead of a posterior: no posterior, its reason
    absent = not_computed(posterior)
    if absent is not None:
        posterior = posterior_draws = None
    n_draws = None if posterior_draws is None else len(posterior_draws)
    for entry in ensemble:
        entry["dem_runs"] = (summaries or {}).get(entry["study"], {}).get("dem_runs")
    fixed = material.fixed_parameters()
    summary = None if posterior is None else posterior_summary(posterior, n_draws)
    _write_fixed_as_given(fixed, members, summary, ensemble)
    return {
        "format": FORMAT,
        "material": material.name,
        "measured_aor": two_decimals(material.measured_aor),
        "measurements": [m.describe() for m in material.measurements],
        "tolerance": tolerance,
        **(
            {}
            if drum_target is None
            else {"observables": ["heap_aor", "drum_aor"], "drum_target": two_decimals(drum_target)}
        ),
        "scales": scales,
        **({"priors": priors_block(material)} if material.priors else {}),
        **({} if contact is None else {"contact": contact}),
        "calibration_target": two_decimals(last["calibration_target"]) if last else None,
        "correction": None
        if last is None
        else {
            "method": last["correction"]["method"],
            "value_deg": two_decimals(last["correction"]["value_deg"]),
            "round": int(last["round"]),
        },
        "dem_runs": per_scale("dem_runs", int),
        "wall_time_dem": per_scale("wall_time_dem", lambda x: round(x, 1)),
        "rule": rule,
        "recommended": chosen,
        "recommendation": recommendation_sentence(chosen, members, refs, scales),
        "closest": [] if chosen else closest(members),
        "family": members,
        "posterior": summary,
        "identification": identification(posterior, members, box, absent),
        "filter_ensemble": {"note": FILTER_NOTE, "studies": ensemble},
    }


def priors_block(material) -> dict:
    """The material's priors as given, with their kind and the range (surrogate_ranges) the
    posterior truncates them to."""
    ranges = material.surrogate_ranges.as_dict()
    return {
        p: {"kind": prior.kind, **prior.as_given(), "range": ranges[p]}
        for p, prior in material.priors.items()
    }


def _write_fixed_as_given(fixed: dict, members, summary: dict | None, ensemble) -> None:
    """Every place a fixed parameter appears (rounded to 4 significant digits, as every
    parameter is) gets its value as given, unrounded. A place whose value is not the fixed one
    (a run made before the prior was set) is left as it is."""

    def as_given(mapping: dict, key: str, value: float) -> None:
        if mapping.get(key) == significant(value):
            mapping[key] = value

    for name, value in fixed.items():
        for member in members:
            as_given(member["parameters"], name, value)
        if summary is not None:
            for key in ("p05", "p25", "p50", "p75", "p95"):
                as_given(summary["intervals"][name], key, value)
        for entry in ensemble:
            for key in ("p05", "p50", "p95"):
                as_given(entry["intervals"][name], key, value)


class _Dumper(yaml.SafeDumper):
    """Plain YAML: a member listed twice (recommended and in the family) is written twice,
    never as an anchor and alias."""

    def ignore_aliases(self, data) -> bool:
        return True


def to_yaml(doc: dict) -> str:
    return yaml.dump(doc, Dumper=_Dumper, sort_keys=False, width=100, allow_unicode=False)
