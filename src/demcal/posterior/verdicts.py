"""What the measurements pin down: a verdict per parameter, the ridges, a plain statement."""

from __future__ import annotations

import numpy as np

from demcal.parameters import PARAMETERS, SYMBOLS

NO_RESPONSE_ST = 0.02
IDENTIFIED_WIDTH = 0.25
LOOSE_WIDTH = 0.6
RIDGE_R = 0.5
#: The verdict of a parameter the material's prior fixes.
FIXED = "fixed by the prior"

RULE = (
    f"Per parameter: S_T = the largest total Sobol index over the observables of the emulated "
    f"response over the prior box; width90 = (p95 - p05) / box width of the posterior. "
    f"S_T < {NO_RESPONSE_ST}: 'not identified' (the test does not respond to it); otherwise "
    f"width90 <= {IDENTIFIED_WIDTH}: 'identified', width90 <= {LOOSE_WIDTH}: 'loosely "
    f"constrained', else 'not identified'. A parameter the material's prior fixes: "
    f"'{FIXED}' (not calibrated). Ridges: pairs with weighted posterior rank "
    f"(Spearman) correlation |r| >= {RIDGE_R}, strongest first."
)


def verdicts(intervals: dict, sensitivity: dict, prior: dict | None = None) -> dict[str, dict]:
    """{parameter: {verdict, reason, width90_fraction, total_sobol}} from the document's
    `intervals` ({parameter: {..., width90_fraction}}), `sensitivity` ({observable:
    {parameter: {ST}}}) and `prior` ({parameter: {kind, given, width90_fraction}}, the
    document's prior block; None: uniform). A fixed parameter is FIXED; a normal or log-normal
    one is judged by its posterior's width like any other, and the reason adds how wide its
    prior alone is (an interval as wide as the prior's is the prior's, not the test's)."""
    out = {}
    for name in intervals:
        st = max(float(sensitivity[obs][name]["ST"]) for obs in sensitivity)
        width = float(intervals[name]["width90_fraction"])
        given = (prior or {}).get(name) or {}
        if given.get("kind") == "fixed":
            value = given["given"]["value"]
            out[name] = {
                "verdict": FIXED,
                "reason": f"fixed at {value:g} by the material's prior (priors.{name}.value); "
                "not calibrated",
                "width90_fraction": width,
                "total_sobol": st,
            }
            continue
        if st < NO_RESPONSE_ST:
            verdict, reason = "not identified", "the test does not respond to it"
        elif width <= IDENTIFIED_WIDTH:
            verdict = "identified"
            reason = f"90 % interval spans {width:.0%} of the box"
        elif width <= LOOSE_WIDTH:
            verdict = "loosely constrained"
            reason = f"90 % interval spans {width:.0%} of the box"
        else:
            verdict = "not identified"
            reason = f"the test responds to it (S_T {st:.2f}) but the 90 % interval spans "
            reason += f"{width:.0%} of the box"
        if given.get("kind") in ("normal", "lognormal"):
            alone = given["width90_fraction"]
            reason += f"; its {given['kind']} prior alone spans {alone:.0%} of the box"
        out[name] = {
            "verdict": verdict,
            "reason": reason,
            "width90_fraction": width,
            "total_sobol": st,
        }
    return out


def ridges(correlation, names=PARAMETERS) -> list[dict]:
    """Pairs with |r| >= RIDGE_R, strongest first, with what the sign means."""
    r = np.asarray(correlation, dtype=float)
    found = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if abs(r[i, j]) >= RIDGE_R:
                a, b = SYMBOLS.get(names[i], names[i]), SYMBOLS.get(names[j], names[j])
                meaning = (
                    f"raising {a} while lowering {b} keeps the response"
                    if r[i, j] < 0
                    else f"raising {a} and {b} together keeps the response"
                )
                found.append(
                    {"parameters": [names[i], names[j]], "r": float(r[i, j]), "meaning": meaning}
                )
    return sorted(found, key=lambda f: -abs(f["r"]))


def statement(verdicts_: dict, ridges_: list[dict], intervals: dict) -> str:
    """Plain sentences: what is identified (with its 90 % interval), what is not and why, and
    the ridges."""
    sentences = []
    for name, v in verdicts_.items():
        iv = intervals[name]
        span = f"{iv['p05']:.3g} to {iv['p95']:.3g}"
        if v["verdict"] == FIXED:
            sentences.append(f"{name} is fixed by the prior at {iv['p50']:.6g}.")
        elif v["verdict"] == "identified":
            sentences.append(f"{name} is identified: 90 % between {span}.")
        elif v["verdict"] == "loosely constrained":
            sentences.append(f"{name} is loosely constrained: 90 % between {span}.")
        elif v["reason"].startswith("the test does not respond"):
            sentences.append(f"{name} is not identified: the test does not respond to it.")
        else:
            sentences.append(
                f"{name} is not identified: the measurement allows {span}, "
                f"{v['width90_fraction']:.0%} of its range."
            )
    for ridge in ridges_:
        a, b = ridge["parameters"]
        sentences.append(f"{a} and {b} lie on a ridge (r = {ridge['r']:+.2f}): {ridge['meaning']}.")
    return " ".join(sentences)
