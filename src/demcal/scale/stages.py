"""The two workflow stages of a reference-scale round, from files to results.

`plan_round` picks the combinations of round j and their reference-scale sample file;
`judge_round` turns the round's AoR table into the round file (see `transfer`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.calibrate.tables import read_table
from demcal.errors import ConfigError
from demcal.materials import Material
from demcal.parameters import PARAMETERS
from demcal.scale.transfer import (
    FORMAT,
    calibration_pool,
    choose_combinations,
    prior_calibration_target,
    round_verdict,
)
from demcal.validation import read_candidates, validation_samples


def _read_json(path, key: str, expected_format: str | None = None) -> dict:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(path, key, str(path), f"a readable JSON file ({exc})") from None
    if expected_format and data.get("format") != expected_format:
        raise ConfigError(path, "format", data.get("format"), expected_format)
    return data


def _previous_rounds(paths: Sequence[str | Path], round_index: int) -> list[dict]:
    rounds = [_read_json(p, "--previous", FORMAT) for p in paths]
    if [r["round"] for r in rounds] != list(range(round_index)):
        raise ConfigError(
            ", ".join(map(str, paths)) or "command line",
            "--previous",
            [r["round"] for r in rounds],
            f"the round files 0..{round_index - 1} in order",
        )
    return rounds


def calibration_target(
    material: Material, round_index: int, previous: Sequence[dict], settings: dict
) -> tuple[float, dict]:
    """The cheap-scale target of a round and the correction it embodies."""
    if round_index == 0:
        target = prior_calibration_target(
            material.measured_aor,
            settings["calibration_scale"],
            settings["reference_scale"],
            settings["scale_slope"],
        )
        details = {"scale_slope": settings["scale_slope"]}
        method = "scale-law prior"
    else:
        last = previous[-1]
        if last["next_calibration_target"] is None:
            raise ConfigError(
                f"round {round_index - 1} file",
                "next_calibration_target",
                None,
                "a target (the previous round converged or measured no offset: nothing to do)",
            )
        target = float(last["next_calibration_target"])
        details = dict(last["measured_offset"])
        method = "space mapping"
    correction = {
        "method": method,
        "value_deg": target - material.measured_aor,
        "details": details,
    }
    return target, correction


def plan_round(
    material: Material,
    validations: Sequence[str | Path],
    tables: Sequence[str | Path],
    previous_paths: Sequence[str | Path],
    round_index: int,
    settings: dict,
    packing_seed: int,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(candidates, reference-scale sample file) of round `round_index`; `tables` are the
    cheap-scale AoR tables whose single runs may fill up the pool.

    settings: calibration_scale, reference_scale and the `reference` config section
    (scale_slope, combinations, replicates, selection_tolerance, min_distance).
    """
    previous = _previous_rounds(previous_paths, round_index)
    target, correction = calibration_target(material, round_index, previous, settings)
    summaries = [_read_json(p, "--validations", "demcal-validation/1") for p in validations]
    tried = pd.DataFrame(
        [c for r in previous for c in r["combinations"]], columns=[*PARAMETERS, "candidate"]
    )
    singles = [(str(p), read_table(p)) for p in dict.fromkeys(map(str, tables))]
    candidates = choose_combinations(
        calibration_pool(summaries, singles),
        target,
        settings["combinations"],
        settings["selection_tolerance"],
        material.surrogate_ranges,
        settings["min_distance"],
        exclude=tried,
    )
    candidates["correction_method"] = correction["method"]
    candidates["correction_deg"] = correction["value_deg"]
    samples = validation_samples(candidates, settings["replicates"], packing_seed)
    return candidates, samples


def judge_round(
    material: Material,
    candidates_path: str | Path,
    table_path: str | Path,
    previous_paths: Sequence[str | Path],
    calibration_tables: Sequence[str | Path],
    round_index: int,
    settings: dict,
) -> dict:
    """The round file of `round_index` (format demcal-reference/1). `dem_runs` and
    `wall_time_dem` count what this round spent (round 0 also the cheap-scale runs before it)."""
    previous = _previous_rounds(previous_paths, round_index)
    candidates = read_candidates(candidates_path)
    table = read_table(table_path)
    row = candidates.iloc[0]
    correction = {
        "method": str(row["correction_method"]),
        "value_deg": float(row["correction_deg"]),
    }
    verdict = round_verdict(
        candidates,
        table,
        round_index=round_index,
        measured_aor=material.measured_aor,
        tolerance=settings["tolerance"],
        required=settings["required"],
        calibration_scale=settings["calibration_scale"],
        reference_scale=settings["reference_scale"],
        correction=correction,
        previous=previous,
    )
    # runs spent in this round: the cheap-scale runs all precede round 0
    cheap = pd.concat([read_table(p) for p in dict.fromkeys(map(str, calibration_tables))])
    first = round_index == 0
    verdict["material"] = material.name
    verdict["dem_runs"] = {
        "calibration_scale": len(cheap) if first else 0,
        "reference_scale": len(table),
    }
    verdict["wall_time_dem"] = {
        "calibration_scale": float(np.nansum(cheap["wall_time"].to_numpy(dtype=float)))
        if first
        else 0.0,
        "reference_scale": float(np.nansum(table["wall_time"].to_numpy(dtype=float))),
    }
    return verdict
