"""The posterior of one material from its run store: the AoR tables a workflow run wrote.

Every cheap-scale table (GrainLearning iterations and validation, the surrogates' training
design and validations) feeds the emulators; every reference-round table feeds the offset
model. The prior box is the material's `surrogate_ranges` (the box the design covers), the
prior on it the material's `priors` (uniform where none is given), and the measurements are the
material's, or `measured` when a twin experiment supplies its own.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.parameters import PARAMETERS
from demcal.posterior.stage import reference_posterior

#: The columns a run frame needs (the drum's only in a heap + drum store).
RUN_COLUMNS = [*PARAMETERS, "seed", "status", "aor"]
DRUM_COLUMNS = ["drum_status", "drum_aor"]


def read_runs(tables: Sequence[str | Path]) -> pd.DataFrame:
    """The rows of the AoR tables, one per run (columns RUN_COLUMNS, plus the drum's)."""
    frames = [pd.read_csv(t) for t in tables]
    if not frames:
        return pd.DataFrame(columns=RUN_COLUMNS)
    runs = pd.concat(frames, ignore_index=True)
    keep = RUN_COLUMNS + [c for c in DRUM_COLUMNS if c in runs.columns]
    return runs[keep]


def material_posterior(
    material,
    calibration_tables: Sequence[str | Path],
    reference_tables: Sequence[str | Path],
    settings: Mapping,
    observables: Sequence[str] = ("heap_aor",),
    measured: Mapping[str, float] | None = None,
    uncertainty: Mapping[str, float] | None = None,
    seed: int = 0,
) -> tuple[dict, np.ndarray, pd.DataFrame | None]:
    """`reference_posterior` of a material's store: the document, the draws and the error
    model's predictions at the draws. `settings`: calibration_scale, reference_scale,
    scale_slope (the prior mean of b), b_std, points, measurement_seeds, draws, candidates,
    and optionally target_scale (the heap measurement's scale f beyond the reference one).
    `measured` / `uncertainty` replace the material's values per observable (twin
    experiments)."""
    by_name = {m.name: m for m in material.measurements}
    measurements = [
        (
            name,
            float((measured or {}).get(name, by_name[name].value)),
            float((uncertainty or {}).get(name, by_name[name].uncertainty)),
        )
        for name in observables
    ]
    ranges = material.surrogate_ranges
    document, draws, predictions = reference_posterior(
        read_runs(calibration_tables),
        read_runs(reference_tables),
        ranges.lower_array,
        ranges.upper_array,
        settings["calibration_scale"],
        settings["reference_scale"],
        measurements,
        n_meas=int(settings["measurement_seeds"]),
        n_points=int(settings["points"]),
        seed=seed,
        n_candidates=int(settings.get("candidates", 0)),
        b_mean=float(settings["scale_slope"]),
        b_std=float(settings["b_std"]),
        n_draws=int(settings["draws"]),
        target_scale=settings.get("target_scale"),
        priors=material.priors,
    )
    document["material"] = material.name
    return document, draws, predictions
