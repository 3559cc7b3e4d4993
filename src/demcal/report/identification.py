"""Which parameters one AoR pins down and which trade off along a ridge, derived from the data.

Rule (stated in the output as `rule`):

- the box is the union of the GrainLearning prior ranges and the material's surrogate ranges;
- per parameter, `posterior_width_fraction` = width of the 5-95 % posterior interval (draws of
  all studies pooled) / box width, and `family_range_fraction` = (max - min) over the validated
  family / box width (with >= 3 members); the larger of the two decides: <= 0.25 `identified`,
  <= 0.6 `loosely constrained`, else `not identified`. The larger one, because a posterior that
  collapsed onto one cluster looks narrow even where validated combinations lie far apart;
- a pair lies on a ridge when every available source - the posterior draws, and the validated
  family when it has >= 5 members - gives a Pearson correlation of the same sign with
  |r| >= 0.6: the AoR then constrains a combination of the two, not each one. Both sources must
  agree because each alone has artefacts: a mixture fitted to ~12 weighted samples has
  correlations of its own, and candidates spread by farthest-point selection lie where the
  selection put them.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations

import numpy as np

from demcal.parameters import PARAMETERS, SYMBOLS

IDENTIFIED, LOOSE, RIDGE_R = 0.25, 0.6, 0.6
MIN_SPREAD, MIN_CORRELATION = 3, 5
RULE = (
    "box = union of the prior ranges and the surrogate ranges; per parameter the larger of "
    "(5-95 % posterior interval width, range of the validated family (>= 3)) / box width: "
    f"<= {IDENTIFIED} identified, <= {LOOSE} loosely constrained, else not identified; a pair is "
    f"on a ridge when the posterior draws and the validated family (if >= {MIN_CORRELATION} "
    f"members) both give a Pearson r of the same sign with |r| >= {RIDGE_R}"
)


def _box(material, states: Sequence[dict]) -> tuple[np.ndarray, np.ndarray]:
    boxes = [(material.surrogate_ranges.lower_array, material.surrogate_ranges.upper_array)]
    for s in states:
        boxes.append(tuple(np.array([s["ranges"][p][i] for p in PARAMETERS]) for i in (0, 1)))
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    return lo, hi


def _r(x: np.ndarray, i: int, j: int) -> float | None:
    if len(x) < 3 or np.std(x[:, i]) == 0.0 or np.std(x[:, j]) == 0.0:
        return None
    return round(float(np.corrcoef(x[:, i], x[:, j])[0, 1]), 2)


def _validated(members: Sequence[dict]) -> np.ndarray:
    rows = [
        [m["parameters"][p] for p in PARAMETERS]
        for m in members
        if m["calibration_scale"]["valid"] or (m["reference_scale"] or {}).get("valid")
    ]
    return np.asarray(rows, dtype=float).reshape(-1, len(PARAMETERS))


def _verdict(fractions: list[float | None]) -> str | None:
    known = [f for f in fractions if f is not None]
    if not known:
        return None
    spread = max(known)
    return (
        "identified"
        if spread <= IDENTIFIED
        else "loosely constrained"
        if spread <= LOOSE
        else "not identified"
    )


def identification(
    material, states: Sequence[dict], draws: Sequence[np.ndarray], members: Sequence[dict]
) -> dict:
    lo, hi = _box(material, states)
    width = np.where(hi > lo, hi - lo, 1.0)
    pooled = np.concatenate(draws) if len(draws) else np.empty((0, len(PARAMETERS)))
    fam = _validated(members)
    params = {}
    for i, p in enumerate(PARAMETERS):
        post = None
        if len(pooled):
            q05, q95 = np.percentile(pooled[:, i], [5, 95])
            post = round(float((q95 - q05) / width[i]), 3)
        spread = round(float(np.ptp(fam[:, i]) / width[i]), 3) if len(fam) >= MIN_SPREAD else None
        params[p] = {
            "posterior_width_fraction": post,
            "family_range_fraction": spread,
            "verdict": _verdict([post, spread]),
        }
    correlations, ridges = [], []
    for i, j in combinations(range(len(PARAMETERS)), 2):
        post = _r(pooled, i, j)
        fam_r = _r(fam, i, j) if len(fam) >= MIN_CORRELATION else None
        pair = [PARAMETERS[i], PARAMETERS[j]]
        correlations.append({"pair": pair, "posterior_r": post, "family_r": fam_r})
        known = [r for r in (post, fam_r) if r is not None]
        if known and all(abs(r) >= RIDGE_R and np.sign(r) == np.sign(known[0]) for r in known):
            ridges.append((min(abs(r) for r in known), pair))
    ridges = [pair for _, pair in sorted(ridges, key=lambda t: -t[0])]  # strongest first
    return {
        "rule": RULE,
        "box": {p: [float(a), float(b)] for p, a, b in zip(PARAMETERS, lo, hi, strict=True)},
        "family_members_used": len(fam),
        "parameters": params,
        "correlations": correlations,
        "ridge_pairs": [list(p) for p in ridges],
        "statement": statement(params, correlations, ridges, len(fam)),
    }


def _fractions(entry: dict) -> str:
    parts = []
    if entry["posterior_width_fraction"] is not None:
        parts.append(f"posterior 90 % interval {entry['posterior_width_fraction']:.0%}")
    if entry["family_range_fraction"] is not None:
        parts.append(f"validated family {entry['family_range_fraction']:.0%}")
    return " and ".join(parts) + " of its range"


def statement(params: dict, correlations: list, ridges: list, n_family: int) -> str:
    """Plain sentences: identified parameters, ridge pairs with their correlation, the rest."""
    sentences = []
    for verdict, lead in (
        ("identified", "The AoR identifies"),
        ("loosely constrained", "The AoR loosely constrains"),
        ("not identified", "The AoR does not identify"),
    ):
        names = [p for p, e in params.items() if e["verdict"] == verdict]
        if names:
            items = "; ".join(f"{SYMBOLS[p]} ({_fractions(params[p])})" for p in names)
            sentences.append(f"{lead} {items}.")
    by_pair = {tuple(c["pair"]): c for c in correlations}
    for pair in ridges:
        c = by_pair[tuple(pair)]
        a, b = (SYMBOLS[p] for p in pair)
        rs = []
        if c["posterior_r"] is not None:
            rs.append(f"r = {c['posterior_r']:+.2f} in the posterior draws")
        if c["family_r"] is not None:
            rs.append(f"r = {c['family_r']:+.2f} over the {n_family} validated combinations")
        sign = next(r for r in (c["posterior_r"], c["family_r"]) if r is not None)
        how = "raising one while lowering the other" if sign < 0 else "raising both together"
        sentences.append(
            f"{a} and {b} lie along a ridge ({', '.join(rs)}): {how} keeps the AoR, so the AoR "
            "fixes a combination of the two, not each one."
        )
    if not ridges:
        sentences.append(f"No pair of parameters is correlated with |r| >= {RIDGE_R} (rule above).")
    if not any(e["verdict"] for e in params.values()):
        sentences.append("Neither posterior draws nor validated combinations were given.")
    return " ".join(sentences)
