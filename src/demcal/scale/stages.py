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
from demcal.materials.measurements import PRIMARY
from demcal.parameters import PARAMETERS
from demcal.scale.transfer import (
    FORMAT,
    calibration_pool,
    choose_combinations,
    local_offsets,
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


def expected_offsets(
    material: Material, unit: np.ndarray, previous: Sequence[dict], settings: dict
) -> tuple[np.ndarray, dict]:
    """Expected calibration-minus-reference offset at each pool point, and the correction's
    description: the scale-law prior in round 0, the measured offsets after it."""
    prior = (
        prior_calibration_target(
            material.measured_aor,
            settings["calibration_scale"],
            settings["reference_scale"],
            settings["scale_slope"],
        )
        - material.measured_aor
    )
    pairs = [c for r in previous for c in r["combinations"] if c["offset"] is not None]
    if previous and not pairs:
        raise ConfigError(
            "reference rounds so far",
            "offset",
            None,
            "at least one combination with every reference seed ok (none measured an offset)",
        )
    measured = material.surrogate_ranges.to_unit(
        np.array([[c[p] for p in PARAMETERS] for c in pairs]).reshape(-1, len(PARAMETERS))
    )
    offsets = np.array([c["offset"] for c in pairs])
    expected = local_offsets(unit, measured, offsets, prior)
    if not pairs:
        return expected, {
            "method": "scale-law prior",
            "details": {"scale_slope": settings["scale_slope"], "offset_deg": prior},
        }
    return expected, {
        "method": "space mapping (local offsets)",
        "details": {
            "pairs": len(pairs),
            "measured_offset_mean": float(offsets.mean()),
            "measured_offset_range": [float(offsets.min()), float(offsets.max())],
        },
    }


def drum_target(material: Material, observables: Sequence[str] | None) -> float | None:
    """The measured drum AoR when `observables` lists drum_aor (a two-test study), else None;
    the heap must be listed, and every name measured by the material (its ConfigError)."""
    names = list(observables or [PRIMARY])
    if PRIMARY not in names:
        raise ConfigError(
            "command line", "--observables", names, f"{PRIMARY}, optionally with drum_aor"
        )
    obs = material.observables(names)
    return float(obs.values[obs.names.index("drum_aor")]) if "drum_aor" in obs.names else None


def plan_round(
    material: Material,
    validations: Sequence[str | Path],
    tables: Sequence[str | Path],
    previous_paths: Sequence[str | Path],
    round_index: int,
    settings: dict,
    packing_seed: int,
    observables: Sequence[str] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(candidates, reference-scale sample file) of round `round_index`; `tables` are the
    cheap-scale AoR tables whose single runs may fill up the pool. With drum_aor among the
    `observables` the combinations must also meet the measured drum AoR (their calibration
    runs' drum value; the drum has one scale) and the round reruns the drum as well.

    settings: calibration_scale, reference_scale and the `reference` config section
    (scale_slope, combinations, replicates, selection_tolerance, min_distance).
    """
    previous = _previous_rounds(previous_paths, round_index)
    summaries = [_read_json(p, "--validations", "demcal-validation/1") for p in validations]
    singles = [(str(p), read_table(p)) for p in dict.fromkeys(map(str, tables))]
    pool = calibration_pool(summaries, singles)
    if len(pool) == 0:
        raise ConfigError(
            ", ".join(map(str, validations)),
            "rows",
            0,
            "at least one cheap-scale combination whose runs finished ok",
        )
    unit = material.surrogate_ranges.to_unit(pool[list(PARAMETERS)].to_numpy(dtype=float))
    expected, correction = expected_offsets(material, unit, previous, settings)
    tried = pd.DataFrame(
        [c for r in previous for c in r["combinations"]], columns=[*PARAMETERS, "candidate"]
    )
    candidates = choose_combinations(
        pool,
        expected,
        material.measured_aor,
        settings["combinations"],
        settings["selection_tolerance"],
        material.surrogate_ranges,
        settings["min_distance"],
        exclude=tried,
        drum_target=drum_target(material, observables),
    )
    candidates["correction_method"] = correction["method"]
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
    observables: Sequence[str] | None = None,
) -> dict:
    """The round file of `round_index` (format demcal-reference/1). `dem_runs` and
    `wall_time_dem` count what this round spent (round 0 also the cheap-scale runs before it).
    With drum_aor among the `observables` a combination holds only when its drum reruns meet
    the drum target too."""
    previous = _previous_rounds(previous_paths, round_index)
    candidates = read_candidates(candidates_path)
    table = read_table(table_path)
    correction = {
        "method": str(candidates["correction_method"].iloc[0]),
        # mean expected offset of the round's combinations (one each when offsets are local)
        "value_deg": float(candidates["expected_offset"].mean()),
        "range_deg": [
            float(candidates["expected_offset"].min()),
            float(candidates["expected_offset"].max()),
        ],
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
        drum_target=drum_target(material, observables),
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
