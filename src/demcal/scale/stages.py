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

from demcal.errors import ConfigError
from demcal.materials import Material
from demcal.materials.measurements import PRIMARY
from demcal.parameters import PARAMETERS
from demcal.plan.sizes import reference_round_size as round_size
from demcal.posterior.likelihood import heap_term, one_scale_term
from demcal.posterior.stage import NotEnoughRuns, cheap_emulator, ok_runs, reference_model
from demcal.posterior.store import read_runs
from demcal.posterior.target import TargetScale
from demcal.scale.transfer import (
    FORMAT,
    calibration_pool,
    chance_valid,
    choose_combinations,
    round_verdict,
)
from demcal.tables import read_table
from demcal.validation import read_candidates, validation_samples


def _read_json(path, key: str, expected_format: str | None = None) -> dict:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(path, key, str(path), f"a readable JSON file ({exc})") from None
    if expected_format and data.get("format") != expected_format:
        raise ConfigError(path, "format", data.get("format"), expected_format)
    return data


def read_round(path: str | Path, key: str = "--references") -> dict:
    """One round file of the reference stage (`demcal reference-verdict`)."""
    return _read_json(path, key, FORMAT)


#: the spread of a round keeps to predicted means within this fraction of the tolerance
NEAR_TARGET = 0.5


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


def _reference_runs(previous: Sequence[dict]) -> pd.DataFrame:
    """One row per ok reference-scale seed of the rounds so far (parameters, seed, aor)."""
    rows = []
    for combination in (c for r in previous for c in r["combinations"]):
        values = str(combination["reference_aor_seeds"] or "").split(";")
        statuses = str(combination["reference_statuses"]).split(";")
        for seed, (status, value) in enumerate(zip(statuses, values, strict=False)):
            if status == "ok" and value not in ("", "nan", "None"):
                rows.append({**{p: combination[p] for p in PARAMETERS}, "seed": seed,
                             "aor": float(value)})  # fmt: skip
    return pd.DataFrame(rows, columns=[*PARAMETERS, "seed", "aor"])


def reference_prediction(
    material: Material,
    points: np.ndarray,
    tables: Sequence[str | Path],
    previous: Sequence[dict],
    settings: dict,
    drum_target: float | None = None,
) -> tuple[pd.DataFrame, dict]:
    """The multi-fidelity model's reference-scale prediction at `points` (n, 4): per point the
    expected offset, the predicted R-seed reference mean and std, and the chance that it holds
    (both tests when `drum_target` is set: the drum has one scale); and a description of the
    model. Fitted on the cheap-scale `tables` and the reference seeds of the `previous` rounds.
    """
    ranges = material.surrogate_ranges
    lo, hi = ranges.lower_array, ranges.upper_array
    cheap = read_runs(tables)
    try:
        gp, _ = cheap_emulator(ok_runs(cheap, PRIMARY), "aor", lo, hi, 0, holdout=False)
        drum_gp = None
        if drum_target is not None:
            drum_gp, _ = cheap_emulator(
                ok_runs(cheap, "drum_aor"), "drum_aor", lo, hi, 0, holdout=False
            )
    except NotEnoughRuns as exc:
        raise ConfigError(
            ", ".join(map(str, tables)) or "command line", "--tables", str(exc), "more ok runs"
        ) from None
    scales = (settings["calibration_scale"], settings["reference_scale"])
    b_prior = (settings["scale_slope"], settings["scale_slope_std"])
    offset, s_ref, _, info = reference_model(
        ok_runs(cheap, PRIMARY), _reference_runs(previous), gp, lo, hi, scales, b_prior
    )
    replicates = settings["replicates"]
    target = target_model(settings)
    term = heap_term(
        PRIMARY, material.measured_aor, gp.predict, offset, 0.0, s_ref, replicates, target
    )
    mean, variance = term.predict(points)
    mu_cal, _ = gp.predict(points)
    tolerance = settings["tolerance"]
    p_valid = chance_valid(mean, variance, material.measured_aor, tolerance)
    expected_offset = offset.predict(points, mu_cal)[0]
    prediction = pd.DataFrame({"expected_offset": expected_offset})
    if target is None:
        prediction["predicted_reference_aor"] = mean
        prediction["predicted_reference_std"] = np.sqrt(variance)
    else:  # the chance to hold is the target scale's; the reference mean is what it reruns
        prediction["predicted_reference_aor"] = mu_cal - expected_offset
        prediction["predicted_target_aor"] = mean
        prediction["predicted_target_std"] = np.sqrt(variance)
    if drum_gp is not None:
        drum = one_scale_term("drum_aor", drum_target, drum_gp.predict, 0.0,
                              drum_gp.seed_noise, replicates)  # fmt: skip
        drum_mean, drum_variance = drum.predict(points)
        prediction["predicted_drum_aor"] = drum_mean
        p_valid = p_valid * chance_valid(drum_mean, drum_variance, drum_target, tolerance)
    prediction["p_valid"] = p_valid
    measured = info["reference_combinations"]
    model = {
        "method": "scale-law prior"
        if measured == 0
        else f"multi-fidelity model ({measured} measured offsets)",
        "details": {"scale_slope": b_prior[0], "scale_slope_std": b_prior[1],
                    "reference_seed_std": s_ref, "measured_offsets": measured},
    }  # fmt: skip
    return prediction, model


def target_model(settings: dict) -> TargetScale | None:
    """The map to settings' `target_scale` (the scale of the heap measurement) when it lies
    beyond the reference scale, else None (the reference scale is the target)."""
    f_t = settings.get("target_scale")
    if f_t is None or f_t == settings["reference_scale"]:
        return None
    return TargetScale(settings["calibration_scale"], settings["reference_scale"], f_t)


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
    """(candidates, reference-scale sample file) of round `round_index`; `tables` are every
    cheap-scale AoR table: the emulator's runs and, with the validations, the pool. With
    drum_aor among the `observables` the combinations must also meet the measured drum AoR
    (the drum has one scale) and the round reruns the drum as well.

    settings: calibration_scale, reference_scale, scale_slope_std (posterior section) and the
    `reference` config section (scale_slope, combinations, required, spare, replicates,
    tolerance, min_distance); round j > 0 reruns `round_size` combinations.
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
    # one row per combination: a validated candidate's runs are also single rows of a table
    pool = pool.drop_duplicates(subset=list(PARAMETERS)).reset_index(drop=True)
    points = pool[list(PARAMETERS)].to_numpy(dtype=float)
    target = drum_target(material, observables)
    prediction, model = reference_prediction(material, points, tables, previous, settings, target)
    pool = pd.concat([pool, prediction], axis=1)
    tried = pd.DataFrame(
        [c for r in previous for c in r["combinations"]], columns=[*PARAMETERS, "candidate"]
    )
    size = round_size(
        round_index,
        previous[-1]["valid_so_far"] if previous else 0,
        settings["combinations"],
        settings["required"],
        settings["spare"],
    )
    predicted = pool.get("predicted_target_aor", pool["predicted_reference_aor"])
    candidates = choose_combinations(
        pool,
        pool["p_valid"].to_numpy(),
        size,
        material.surrogate_ranges,
        settings["min_distance"],
        exclude=tried,
        near_target=np.abs(predicted - material.measured_aor)
        <= NEAR_TARGET * settings["tolerance"],
    )
    # the cheap-scale AoR that would meet the measurement: the measured value plus the offset
    # from the calibration scale to the target's (the reference's, or beyond it)
    offset_to_target = candidates["expected_offset"]
    if "predicted_target_aor" in candidates:
        offset_to_target = offset_to_target + (
            candidates["predicted_reference_aor"] - candidates["predicted_target_aor"]
        )
    candidates["calibration_target"] = material.measured_aor + offset_to_target
    candidates["correction_method"] = model["method"]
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
        target=target_model(settings),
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
