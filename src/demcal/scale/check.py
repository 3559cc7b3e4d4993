"""The direct check at a large scale: the best combinations of the reference stage, rerun in a
heap as large as the budget allows (`check_scale.size_factor`, e.g. f = 30), so that their AoR
there is measured, not extrapolated (docs/scale_transfer.md, "Direct check at a large scale").

`check_combinations` picks them from the reference rounds in the order of the recommendation
(valid at the reference scale first, then the smallest |mean - measured| at 0.01 deg, then the
smaller seed spread; a round judged at a target scale: valid there, and its target-scale
mean), so the recommended combination, when there is one, is checked first.
`check_samples` is their sample file, `checked_aor` their AoR per combination; `plan_check`
is the stage, from the round files to the sample file.

>>> rounds = [{"round": 0, "combinations": [
...     {"restitution": 0.5, "sliding_friction": 0.2, "rolling_friction": 0.1, "bond_number": 0,
...      "reference_aor_mean": 34.5, "reference_aor_std": 0.2, "valid": False},
...     {"restitution": 0.6, "sliding_friction": 0.3, "rolling_friction": 0.2, "bond_number": 0,
...      "reference_aor_mean": 33.2, "reference_aor_std": 0.3, "valid": True}],
...     "measured_aor": 33.0}]
>>> [c["restitution"] for c in check_combinations(rounds, 2)]
[0.6, 0.5]
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS
from demcal.scale.stages import read_round


def _rank(combo: dict, measured: float) -> tuple:
    # a round judged at a target scale ranks by the combination's AoR there
    mean = combo.get("target_aor_mean", combo.get("reference_aor_mean"))
    error = math.inf if mean is None else round(abs(float(mean) - measured), 2)
    std = combo.get("reference_aor_std")
    return (not combo.get("valid", False), error, math.inf if std is None else float(std))


def check_combinations(rounds: Sequence[dict], count: int) -> list[dict]:
    """The `count` combinations of the reference rounds (`demcal reference-verdict` files) to
    check at the large scale, best first, each as {the four parameters, source,
    reference_aor_mean, reference_aor_std, valid}. Fewer than `count` rerun combinations is a
    ConfigError (check_scale.combinations must not exceed reference.combinations)."""
    ranked = []
    for ref in sorted(rounds, key=lambda r: int(r["round"])):
        measured = float(ref["measured_aor"])
        for combo in ref["combinations"]:
            ranked.append((_rank(combo, measured), len(ranked), combo))
    if len(ranked) < count:
        raise ConfigError(
            "<config>",
            "check_scale.combinations",
            count,
            f"at most the {len(ranked)} combinations the reference stage reran",
        )
    chosen = [combo for _, _, combo in sorted(ranked, key=lambda t: t[:2])[:count]]
    return [
        {
            **{p: float(c[p]) for p in PARAMETERS},
            "source": c.get("source"),
            "reference_aor_mean": c.get("reference_aor_mean"),
            "reference_aor_std": c.get("reference_aor_std"),
            "valid": bool(c.get("valid", False)),
        }
        for c in chosen
    ]


def check_samples(combinations: Sequence[dict], replicates: int, packing_seed: int) -> pd.DataFrame:
    """The sample file of the check: each combination `replicates` times in a row, run i with
    packing seed packing_seed + i."""
    rows = [
        {p: combo[p] for p in PARAMETERS}
        for combo in combinations
        for _ in range(replicates)
    ]  # fmt: skip
    frame = pd.DataFrame(rows, columns=list(PARAMETERS))
    frame.insert(0, "run", np.arange(len(frame)))
    frame["seed"] = packing_seed + frame["run"]
    return frame


def checked_aor(table: pd.DataFrame, scale: float) -> list[dict]:
    """Per combination of a check table (`demcal aggregate` of its runs), in sample order:
    {parameters, scale, aor_mean, aor_std, seeds (ok), seeds_run, statuses}; the mean and std
    are over the seeds that finished ok (None without any; std None with one)."""
    out = []
    keys = table[list(PARAMETERS)].apply(tuple, axis=1)
    for key in dict.fromkeys(keys):
        part = table[keys == key]
        ok = part[part["status"] == "ok"]["aor"].astype(float)
        out.append(
            {
                "parameters": dict(zip(PARAMETERS, map(float, key), strict=True)),
                "scale": float(scale),
                "aor_mean": float(ok.mean()) if len(ok) else None,
                "aor_std": float(ok.std()) if len(ok) > 1 else None,
                "seeds": int(len(ok)),
                "seeds_run": int(len(part)),
                "statuses": ";".join(part["status"].astype(str)),
            }
        )
    return out


def plan_check(
    reference_files: Sequence[str], combinations: int, replicates: int, packing_seed: int
) -> pd.DataFrame:
    """The check's sample file from the reference stage's round files."""
    rounds = [read_round(path) for path in reference_files]
    return check_samples(check_combinations(rounds, combinations), replicates, packing_seed)
