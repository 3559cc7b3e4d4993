"""The posterior predictive check and the refinement waves in calibrated.yaml / .md.

`check_summary` turns the `demcal-posterior-check/1` document (demcal.posterior.refine) into
the `predictive_check` entry of calibrated.yaml; `check_lines` renders it for calibrated.md.
"""

from __future__ import annotations

from demcal.parameters import PARAMETERS
from demcal.report.numbers import significant

FORMAT = "demcal-posterior-check/1"


def _r(x, digits=2):
    return None if x is None else round(float(x), digits)


def check_summary(doc: dict) -> dict:
    """The predictive check (reference scale) and the waves' history, rounded for reading."""
    out = {"status": doc["status"]}
    if "runs" in doc:
        out.update(
            {
                "scale": doc["scale"],
                "draws": doc["runs"],
                "ok": doc["ok"],
                "failed": doc["failed"],
                "measured": doc["measured"],
                "tolerance": doc["tolerance"],
                "passed": doc["passed"],
                "dem_wall_time": _r(doc.get("dem_wall_time"), 1),
                "statement": statement(doc),
            }
        )
        if doc["ok"]:
            out.update(
                {
                    "within_tolerance": doc["within_tolerance"],
                    "mean": _r(doc["mean"]),
                    "std": _r(doc["std"]),
                    "mean_se": _r(doc.get("mean_se")),
                    "predicted_std": _r(doc["predicted_std"]),
                    "inside_90": doc["inside"],
                    "emulator_sd_at_draws": _r(doc["emulator_sd_mean"]),
                    "offset_sd_at_draws": _r(doc["offset_sd_mean"]),
                    "runs": [
                        {
                            "parameters": {p: significant(r[p]) for p in PARAMETERS},
                            "aor": _r(r["aor"]),
                            "predicted": _r(r["predicted_mean"]),
                            "predicted_sd": _r(r["predicted_sd"]),
                            "status": r["status"],
                        }
                        for r in doc["rows"]
                    ],
                }
            )
    elif doc.get("reason"):
        out["reason"] = doc["reason"]
    if "waves" in doc:
        out["waves"] = [_wave(w) for w in doc["waves"]]
    return out


def statement(doc: dict) -> str:
    """'k of N within the tolerance; mean, spread against the predicted spread; m inside'."""
    n, ok = doc["runs"], doc["ok"]
    if ok == 0:
        return f"none of the {n} reruns finished ok"
    return (
        f"{doc['within_tolerance']} of {ok} reruns within the tolerance ({doc['tolerance']:g} "
        f"deg); mean {doc['mean']:.2f} +- {doc['std']:.2f} deg (std over {ok} draws, one seed "
        f"each) against the measured {doc['measured']:g} and the error model's predicted spread "
        f"{doc['predicted_std']:.2f} deg; {doc['inside']} of {ok} inside their 90 % predictive "
        f"intervals" + ("" if ok == n else f"; {n - ok} did not finish ok")
    )


def _wave(entry: dict) -> dict:
    out = {"wave": entry["wave"]}
    if "status" in entry:
        out["status"] = entry["status"]
    else:
        out.update(
            {
                "emulator_runs": entry["emulator_rows"],
                "reference_combinations": entry["reference_combinations"],
                "emulator_sd_at_draws": _r(entry["at_draws"].get("s_cal_mean")),
                "offset_sd_at_draws": _r(entry["at_draws"].get("s_off_mean")),
                "width90_fraction": {p: _r(v, 3) for p, v in entry["width90_fraction"].items()},
                "verdicts": entry["verdicts"],
            }
        )
    if "check" in entry:
        c = entry["check"]
        out["check_of_previous"] = {
            "runs": c["runs"],
            "ok": c["ok"],
            "mean_implied_reference_aor": _r(c.get("mean")),
            "inside_90": c.get("inside"),
            "dem_wall_time": _r(c.get("dem_wall_time"), 1),
            "passed": c["passed"],
        }
    return out


def refinement_runs(check: dict | None, f_cal: str, f_ref: str) -> str:
    """calibrated.md's count of the DEM runs the waves and the check made ('' without), at
    calibration scale `f_cal` and reference scale `f_ref` (as printed)."""
    if not check:
        return ""
    waves = [w for w in check.get("waves") or [] if "status" not in w]
    cheap = sum(w["check_of_previous"]["runs"] for w in waves if "check_of_previous" in w)
    combos = [w["reference_combinations"] for w in waves]
    reference = combos[-1] - combos[0] if combos else 0  # one new combination, one run each
    parts = [f"refinement waves {cheap} at f = {f_cal} and {reference} at f = {f_ref}"]
    parts = parts if cheap else []
    if "draws" in check:
        parts.append(f"predictive check {check['draws']} at f = {f_ref}")
    return f" Besides these: {'; '.join(parts)}." if parts else ""


def check_lines(check: dict | None) -> list[str]:
    """calibrated.md's section on the check and the waves (nothing without a check)."""
    if check is None:
        return []
    lines = ["## Posterior predictive check (DEM at posterior draws)", ""]
    if "statement" in check:
        lines += [
            f"Random draws of the posterior rerun once each at the reference scale with fresh "
            f"seeds: {check['statement']}. "
            + ("The check holds." if check["passed"] else "**The check does not hold**: the "
               "posterior's intervals are not yet backed by DEM where it lives."),
            "",
        ]  # fmt: skip
    else:
        lines += [f"No check: {check.get('reason') or check['status']}.", ""]
    waves = check.get("waves") or []
    if len(waves) > 1 or (waves and "check_of_previous" in waves[0]):
        lines += [
            "Refinement waves (each runs points of the posterior before it; the last posterior "
            "is the answer). Emulator / offset sd: the error model's mean std at the draws.",
            "",
            "| wave | emulator runs | reference combinations | check of the posterior before "
            "(mean implied AoR, inside 90 %) | emulator sd | offset sd | 90 % width / box "
            "(e, mu_s, mu_r, Bo) |",
            "|---|---|---|---|---|---|---|",
        ]
        for w in waves:
            if "status" in w:
                lines.append(f"| {w['wave']} | {w['status']} | | | | | |")
                continue
            c = w.get("check_of_previous")
            checked = (
                "-"
                if c is None
                else f"{c['mean_implied_reference_aor']} deg, {c['inside_90']} of {c['ok']}"
                + (" (passed)" if c["passed"] else "")
            )
            widths = ", ".join(f"{w['width90_fraction'][p]:.0%}" for p in PARAMETERS)
            lines.append(
                f"| {w['wave']} | {w['emulator_runs']} | {w['reference_combinations']} | "
                f"{checked} | {w['emulator_sd_at_draws']} | {w['offset_sd_at_draws']} | "
                f"{widths} |"
            )
        lines.append("")
    return lines
