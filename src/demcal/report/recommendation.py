"""The recommended combination: the rule, its application, and the plain sentences.

Heap + drum (choice): a combination must hit both targets, so where a scale entry carries a
drum block it is ranked by the larger of |heap mean - heap target| and |drum mean - drum
target| (`family.ranking_error`), not by the heap error alone and not by a sum: the worse of
the two decides, in the same degrees as the one tolerance both must meet. This orders the
family (F1 first), the closest combinations and the recommendation (RULE_DRUM is added to the
rule). Heap-only entries are ranked by the heap error exactly as before.
"""

from __future__ import annotations

from collections.abc import Sequence

from demcal.parameters import PARAMETERS, SYMBOLS
from demcal.report.family import ranking_error

RULE = (
    "Among the combinations rerun at the reference scale whose every seed finished ok (all "
    "{replicates} seeds) and whose seed mean lies within {tolerance:g} deg of the measured AoR, "
    "the one with the smallest |mean - measured AoR| (compared at 0.01 deg); ties go to the "
    "smaller seed spread. Validity is recomputed here from each seed's status and the mean, not "
    "taken from the file. Without such a combination nothing is recommended. When the "
    "measurement belongs to a larger target scale (heap.target_scale), the mean compared is the "
    "combination's AoR there, continued by the scale law from its two seed means."
)
RULE_DRUM = (
    " Heap + drum: a combination is valid only when every seed finished ok in both tests and "
    "both seed means lie within {tolerance:g} deg of their targets (heap and drum), and its "
    "error is the larger of |heap mean - heap target| and |drum mean - drum target|: the family "
    "is ordered, and the closest and recommended combinations chosen, by that error."
)


def recommend(members: Sequence[dict]) -> dict | None:
    """RULE: the valid-at-reference member of smallest error (0.01 deg; with a drum the larger
    of the two errors, `ranking_error`), then smaller spread."""
    valid = [m for m in members if m["reference_scale"] and m["reference_scale"]["valid"]]
    if not valid:
        return None

    def key(m):
        ref = m["reference_scale"]
        spread = ref["aor_std"] if ref["aor_std"] is not None else float("inf")
        return (round(ranking_error(ref), 2), spread, int(m["id"][1:]))

    return min(valid, key=key)


def closest(members: Sequence[dict], n: int = 3) -> list[dict]:
    """Nearest misses: reference reruns by failed seeds then error; else calibration-scale."""
    rerun = [m for m in members if m["reference_scale"]]
    if rerun:

        def key(m):
            ref = m["reference_scale"]
            failed = sum(s != "ok" for s in str(ref["statuses"]).split(";"))
            return (failed, ranking_error(ref))

        return sorted(rerun, key=key)[:n]
    return list(members[:n])


def describe(m: dict) -> str:
    values = ", ".join(f"{SYMBOLS[p]} = {m['parameters'][p]:g}" for p in PARAMETERS)
    cal, ref = m["calibration_scale"], m["reference_scale"]
    text = f"{m['id']} ({m['source']}): {values}; AoR {cal['aor_mean']} deg at f = {cal['scale']}"
    text += f" (mean of {cal['seeds']} seeds, target {cal['target']})"
    drum = cal.get("drum")
    if drum:
        text += (
            f", drum AoR {drum['aor_mean']} +/- {drum['aor_std']} deg (mean of {drum['seeds']} "
            f"seeds, drum target {drum['target']})"
        )
    if ref:
        text += (
            f", {ref['aor_mean']} +/- {ref['aor_std']} deg at f = {ref['scale']} (mean of "
            f"{ref['seeds']} of {ref['seeds_run']} seeds, statuses {ref['statuses']})"
        )
        at_target = ref.get("target_scale")
        if at_target and at_target["aor_mean"] is not None:
            text += (
                f", {at_target['aor_mean']} +/- {at_target['aor_sd']} deg at the target scale "
                f"f = {at_target['scale']} (the scale law continued from both means)"
            )
        if ref.get("drum"):
            d = ref["drum"]
            text += (
                f" with drum AoR {d['aor_mean']} +/- {d['aor_std']} deg in those reruns (mean of "
                f"{d['seeds']} of {d['seeds_run']} seeds)"
            )
    return text


def recommendation_sentence(chosen, members, references, scales) -> str:
    where = (
        f"the reference scale f = {scales['reference']}"
        if scales.get("target") is None
        else f"the target scale f = {scales['target']}"
    )
    if chosen is not None:
        return f"Recommended for {where}: {describe(chosen)}."
    if references:
        n = sum(1 for m in members if m["reference_scale"])
        return (
            f"No combination is valid at {where}: none of the {n} combinations rerun at the "
            "reference scale had every seed ok and a mean (carried to the target scale, when "
            "there is one) within the tolerance of the measured AoR. Nothing is recommended; "
            "the closest are listed."
        )
    return (
        "No reference-scale reruns were given, so nothing is recommended: the validated "
        f"combinations hit their target only at the calibration scale f = {scales['calibration']},"
        " where a small heap reads several degrees higher than a large one."
    )
