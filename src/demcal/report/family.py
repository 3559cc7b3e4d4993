"""The family of validated combinations: every distinct replicate-validated combination of
every method, with its AoR at the calibration scale and, where rerun, at the reference scale.

A member is `{source, method, parameters {4}, calibration_scale {scale, target, aor_mean,
aor_std, seeds, seeds_run, statuses, valid}, reference_scale {scale, round, target, aor_mean,
aor_std, seeds, seeds_run, statuses, abs_error, valid} | None}`; `seeds` counts the seeds behind
the mean (those that finished ok), `seeds_run` the seeds run.

Heap + drum validations (a `drum_target` in the validation JSON, drum fields in its rows): the
member's `calibration_scale` also has `abs_error` (|heap mean - target|), `drum {target,
aor_mean, aor_std, seeds, seeds_run, statuses, abs_error}` and `ranking_error`, the larger of
the two errors, by which the family is ordered (`ranking_error`, also the recommendation's).
`valid` is the validation's, i.e. both tests (every seed ok in both, both means within the
tolerance). Without a drum these keys are absent and nothing changes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from demcal.parameters import PARAMETERS
from demcal.report.inputs import parameter_vector, replicates_of, same_parameters
from demcal.report.large_heap import check_entry
from demcal.report.numbers import significant, two_decimals

GL_METHODS = ("grainlearning", "gl")


def source_label(validation: dict) -> str:
    """Where a validated combination came from: the GL study, or '<method>_round<r>'."""
    if validation["method"] in GL_METHODS:
        return str(validation.get("study", "grainlearning"))
    round_index = validation.get("round")
    method = validation["method"]
    return method if round_index is None else f"{method}_round{round_index}"


def method_of(source: str) -> str:
    """The method family of a reference combination's `source` ('nn_round1' -> 'nn')."""
    for prefix, method in (("gl", "grainlearning"), ("grainlearning", "grainlearning")):
        if source.startswith(prefix):
            return method
    return source.split("_round")[0] if "_round" in source else source


def _rounded_parameters(x: np.ndarray) -> dict:
    return {p: significant(v) for p, v in zip(PARAMETERS, x, strict=True)}


def ranking_error(entry: dict | None) -> float:
    """What members are ranked by at one scale: |mean - target|, or with a drum block the larger
    of the heap's and the drum's |mean - target| (a combination must hit both); inf when a mean
    is missing."""
    if not entry:
        return float("inf")
    heap = entry.get("abs_error")
    if "abs_error" not in entry and entry.get("aor_mean") is not None:
        heap = abs(entry["aor_mean"] - entry["target"])  # a heap-only calibration entry
    if heap is None:
        return float("inf")
    drum = entry.get("drum")
    if drum is None:
        return heap
    return max(heap, float("inf") if drum["abs_error"] is None else drum["abs_error"])


def has_drum(validation: dict) -> bool:
    """A heap + drum validation (demcal.validation.validation_table with a drum target)."""
    return validation.get("drum_target") is not None


def _drum_entry(validation: dict, row: dict) -> dict:
    statuses = row.get("drum_statuses")
    run = len(str(statuses).split(";")) if statuses else replicates_of(validation) or 0
    return {
        "target": two_decimals(validation["drum_target"]),
        "aor_mean": two_decimals(row.get("drum_aor_mean")),
        "aor_std": two_decimals(row.get("drum_aor_std")),
        "seeds": run - int(row.get("drum_n_failed") or 0),
        "seeds_run": run,
        "statuses": statuses,
        "abs_error": two_decimals(row.get("drum_abs_error")),
    }


def _calibration_entry(validation: dict, row: dict, f_cal) -> dict:
    entry = _heap_calibration_entry(validation, row, f_cal)
    if not has_drum(validation):
        return entry
    entry["abs_error"] = two_decimals(row.get("abs_error"))
    entry["drum"] = _drum_entry(validation, row)
    entry["ranking_error"] = two_decimals(ranking_error(entry))
    return entry


def _heap_calibration_entry(validation: dict, row: dict, f_cal) -> dict:
    return {
        "scale": validation.get("scale", f_cal),
        "target": two_decimals(validation["target"]),
        "aor_mean": two_decimals(row.get("dem_aor_mean")),
        "aor_std": two_decimals(row.get("dem_aor_std")),
        "seeds": int(row.get("n_ok", replicates_of(validation) or 0)),
        "seeds_run": int(row.get("n_ok", 0)) + int(row.get("n_failed", 0))
        or replicates_of(validation),
        "statuses": row.get("statuses"),
        "valid": bool(row["valid"]),
    }


def valid_seeds(statuses: Sequence[str], ref: dict) -> bool:
    """Every one of the round's replicates ran and finished ok."""
    return len(statuses) == int(ref["replicates"]) and all(s == "ok" for s in statuses)


def target_entry(ref: dict, combo: dict) -> dict:
    """A combination's AoR at the target scale of a round judged there: the scale law continued
    from its seed means at the calibration and the reference scale (`TargetScale.from_means`;
    sd from their seed errors and the law's exponent)."""
    law = ref["target_scale"]
    mean = combo.get("target_aor_mean")
    return {
        "scale": law["target_scale"],
        "aor_mean": two_decimals(mean),
        "aor_sd": two_decimals(combo.get("target_aor_sd")),
        "abs_error": None if mean is None else two_decimals(abs(mean - ref["measured_aor"])),
        "model": f"{law['law']} (exponent p = {law['exponent']:g} +- {law['exponent_std']:g})",
    }


def reference_entry(ref: dict, combo: dict) -> dict:
    """The combination at the reference scale, valid by RULE (recomputed from the seeds)."""
    statuses = str(combo["reference_statuses"]).split(";")
    mean = combo["reference_aor_mean"]
    error = None if mean is None else abs(float(mean) - float(ref["measured_aor"]))
    valid = valid_seeds(statuses, ref) and error is not None and error <= float(ref["tolerance"])
    entry = {
        "scale": ref["reference_scale"],
        "round": int(ref["round"]),
        "target": two_decimals(ref["measured_aor"]),
        "aor_mean": two_decimals(mean),
        "aor_std": two_decimals(combo["reference_aor_std"]),
        "seeds": sum(st == "ok" for st in statuses),
        "seeds_run": int(combo["reference_replicates"]),
        "statuses": combo["reference_statuses"],
        "abs_error": two_decimals(error),
        "valid": bool(valid),
    }
    if ref.get("target_scale"):  # the measurement belongs to a larger heap: judged there
        at_target = target_entry(ref, combo)
        entry["target_scale"] = at_target
        entry["abs_error"] = at_target["abs_error"]
        entry["valid"] = bool(
            valid_seeds(statuses, ref)
            and at_target["abs_error"] is not None
            and at_target["abs_error"] <= float(ref["tolerance"])
        )
    if ref.get("drum_target") is None:
        return entry
    valid = entry["valid"]
    # heap + drum: the round reran the drum too; valid only when its seeds meet the drum target
    drum_statuses = str(combo["drum_statuses"]).split(";")
    drum_mean = combo["drum_aor_mean"]
    drum_error = None if drum_mean is None else abs(float(drum_mean) - float(ref["drum_target"]))
    entry["drum"] = {
        "target": two_decimals(ref["drum_target"]),
        "aor_mean": two_decimals(drum_mean),
        "aor_std": two_decimals(combo["drum_aor_std"]),
        "seeds": sum(st == "ok" for st in drum_statuses),
        "seeds_run": len(drum_statuses),
        "statuses": combo["drum_statuses"],
        "abs_error": two_decimals(drum_error),
    }
    entry["valid"] = bool(
        valid
        and all(st == "ok" for st in drum_statuses)
        and drum_error is not None
        and drum_error <= float(ref["tolerance"])
    )
    entry["ranking_error"] = two_decimals(ranking_error(entry))
    return entry


def family(
    validations: Sequence[dict],
    references: Sequence[dict],
    f_cal=None,
    checks: Sequence[dict] = (),
) -> list[dict]:
    """Distinct replicate-validated combinations across methods (equal parameters once: the
    first validation wins at the calibration scale, the latest round at the reference scale).
    With `checks` (`demcal.scale.check.checked_aor`: the direct check at a large scale) every
    member gets `check_scale`, its check (`large_heap.check_entry`) or None."""
    members: list[tuple[np.ndarray, dict]] = []

    def member_with(x):
        return next((member for y, member in members if same_parameters(x, y)), None)

    for validation in validations:
        method = validation["method"]
        for row in validation["rows"]:
            x = parameter_vector(row)
            if row["valid"] and member_with(x) is None:
                member = {
                    "source": source_label(validation),
                    "method": "grainlearning" if method in GL_METHODS else method,
                    "parameters": _rounded_parameters(x),
                    "calibration_scale": _calibration_entry(validation, row, f_cal),
                    "reference_scale": None,
                }
                members.append((x, member))
    for ref in sorted(references, key=lambda r: int(r["round"])):
        for combo in ref["combinations"]:
            x = parameter_vector(combo)
            member = member_with(x)
            if member is None:
                member = {
                    "source": str(combo["source"]),
                    "method": method_of(str(combo["source"])),
                    "parameters": _rounded_parameters(x),
                    "calibration_scale": {
                        "scale": ref["calibration_scale"],
                        "target": two_decimals(ref["calibration_target"]),
                        "aor_mean": two_decimals(combo["calibration_aor_mean"]),
                        "aor_std": two_decimals(combo["calibration_aor_std"]),
                        "seeds": int(combo["calibration_replicates"]),
                        "seeds_run": int(combo["calibration_replicates"]),
                        "statuses": None,
                        "valid": None,
                    },
                }
                members.append((x, member))
            member["reference_scale"] = reference_entry(ref, combo)
    if checks and references:
        measured = float(references[-1]["measured_aor"])
        for x, member in members:
            check = next(
                (c for c in checks if same_parameters(x, parameter_vector(c["parameters"]))), None
            )
            member["check_scale"] = None if check is None else check_entry(check, measured)
    ordered = sorted((member for _, member in members), key=_family_order)
    return [{"id": f"F{i + 1}", **member} for i, member in enumerate(ordered)]


def _family_order(member: dict):
    """Valid at the reference scale first, then rerun there, then the rest; within each, by
    the reference-scale error, the calibration-scale error, the source and the parameters."""
    reference = member["reference_scale"]
    return (
        0 if reference and reference["valid"] else 1 if reference else 2,
        ranking_error(reference),
        ranking_error(member["calibration_scale"]),
        member["source"],
        tuple(member["parameters"][p] for p in PARAMETERS),
    )
