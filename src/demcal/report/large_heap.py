"""What a combination's AoR is in a heap larger than the reference scale: a lab's heap is
hundreds of grains across, the reference heap 15 (docs/heap_test.md, "Large heaps").

`large_heap(member)` extrapolates a family member's two seed means, at the calibration and the
reference scale, by the scale law tan AoR = a + b / f to the large-heap limit f -> infinity
(`demcal.scale.law`), its standard deviation from the seed errors of the two means. The law
through two scales is exact, so the figure is an extrapolation, and an upper one: direct heaps
at f = 20 and 30 came out 0.4-2.1 deg below the two-point law's prediction for every set of
docs/heap_test.md ("Large heaps"; `python -m studies.scale_study --two-point-check`).

`check_entry` is a member's direct check at the large scale (`check_scale`, when the workflow
ran it: `demcal.scale.check`), measured, not extrapolated; `scale_sentence` puts both near the
top of calibrated.md.
"""

from __future__ import annotations

import math

from demcal.report.numbers import two_decimals
from demcal.scale.law import ScalePoint, fit_law, seed_error

LAW = "tan AoR = a + b / f through the seed means at the calibration and reference scales"


def large_heap(member: dict) -> dict | None:
    """`{law, b, aor_limit, aor_limit_sd, seeds {calibration, reference}}` of a member rerun at
    the reference scale (None otherwise, or when a scale has no mean); aor_limit_sd is None when
    a mean rests on one seed."""
    cal, ref = member["calibration_scale"], member.get("reference_scale")
    if not ref or cal.get("aor_mean") is None or ref.get("aor_mean") is None:
        return None
    if cal.get("scale") is None or ref.get("scale") is None or cal["scale"] == ref["scale"]:
        return None
    points = [
        ScalePoint(float(s["scale"]), float(s["aor_mean"]), seed_error(s["aor_std"], s["seeds"]))
        for s in (cal, ref)
    ]
    law = fit_law(points)
    limit, sd = law.predict(math.inf)
    if any(p.se is None for p in points):
        sd = None
    return {
        "law": LAW,
        "b": round(law.b, 3),
        "aor_limit": two_decimals(limit),
        "aor_limit_sd": None if sd is None else two_decimals(sd),
        "seeds": {"calibration": int(cal["seeds"]), "reference": int(ref["seeds"])},
    }


def check_entry(check: dict, measured: float) -> dict:
    """`{scale, aor_mean, aor_std, seeds, seeds_run, statuses, minus_measured}` of one checked
    combination (`demcal.scale.check.checked_aor`): its direct heaps at the check scale."""
    mean = check["aor_mean"]
    return {
        "scale": check["scale"],
        "aor_mean": two_decimals(mean),
        "aor_std": two_decimals(check["aor_std"]),
        "seeds": int(check["seeds"]),
        "seeds_run": int(check["seeds_run"]),
        "statuses": check["statuses"],
        "minus_measured": None if mean is None else two_decimals(mean - measured),
    }


def _direct(recommended: dict | None) -> str:
    """The sentence on the recommended combination's direct check ('' without one)."""
    check = (recommended or {}).get("check_scale")
    if not check:
        return ""
    if check["aor_mean"] is None:
        return (
            f" Its direct heaps at f = {check['scale']:g} did not finish "
            f"(statuses {check['statuses']})."
        )
    sd = "" if check["aor_std"] is None else f" +/- {check['aor_std']:.2f}"
    failed = check["seeds_run"] - check["seeds"]
    note = f"; {failed} of {check['seeds_run']} failed" if failed else ""
    return (
        f" Direct heaps at f = {check['scale']:g} give {check['aor_mean']:.2f}{sd} deg "
        f"({check['seeds']} seeds{note}), {check['minus_measured']:+.2f} deg from the measured AoR."
    )


def _target_sentence(recommended: dict | None, scales: dict) -> str:
    """calibrated.md's scale line when the measurement belongs to a target scale."""
    f_t, f_ref = scales["target"], scales.get("reference")
    where = "the large-heap limit" if f_t == "limit" else f"a heap at f = {f_t:g}"
    head = (
        f"**Scale: the measurement is for {where} (heap.target_scale), and the combinations "
        f"are judged there."
    )
    ref = (recommended or {}).get("reference_scale") or {}
    block = ref.get("target_scale")
    if not block or block["aor_mean"] is None:
        return head + f"{_direct(recommended)}**"
    sd = "" if block["aor_sd"] is None else f" +/- {block['aor_sd']:.2f}"
    return (
        f"{head} The recommended combination gives {ref['aor_mean']:.2f} deg at f = {f_ref:g} "
        f"({ref['seeds']} seeds) and {block['aor_mean']:.2f}{sd} deg at the target: "
        f'{block["model"]}, an extrapolation (docs/scale_transfer.md, "Target scale").'
        f"{_direct(recommended)}**"
    )


def scale_sentence(recommended: dict | None, scales: dict) -> str:
    """calibrated.md's line on the scale, near its top, so that nobody takes the reference
    scale's AoR for a lab heap's."""
    if scales.get("target") is not None:
        return _target_sentence(recommended, scales)
    f_ref = scales.get("reference")
    where = (
        f"a heap of pedestal radius f = {f_ref:g} number-median diameters"
        if f_ref
        else ("the reference heap")
    )
    block = (recommended or {}).get("large_heap")
    if not block:
        return (
            f"**Scale: the answer holds in {where}. A larger heap (a lab's, hundreds of grains "
            "across) gives a lower AoR with the same parameters (docs/heap_test.md)."
            f"{_direct(recommended)}**"
        )
    ref = recommended["reference_scale"]
    sd = "" if block["aor_limit_sd"] is None else f" +/- {block['aor_limit_sd']:.1f}"
    return (
        f"**Scale: the answer holds in {where}, where the recommended combination gives "
        f"{ref['aor_mean']:.2f} deg ({ref['seeds']} seeds). In a large heap (a lab's, hundreds "
        f"of grains across) it gives about {block['aor_limit']:.1f}{sd} deg or less: the scale "
        f"law {block['law']} (b = {block['b']:.2f}), extrapolated to f -> infinity, an upper "
        "estimate, since direct heaps at f = 20 and 30 lie below this law's prediction for every "
        f'parameter set measured (docs/heap_test.md, "Large heaps").{_direct(recommended)}**'
    )
