"""The surrogate stages behind `demcal train-nn | train-rf | candidates`: one function each,
from checked inputs to what the command writes (the CLI only parses and writes)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS
from demcal.schemas import defaults
from demcal.surrogate.candidates import CandidateResult, DrumModel, find_candidates
from demcal.surrogate.dataset import load_dataset, read_aor_table
from demcal.surrogate.settings import CandidateSettings, NNSettings, RFSettings


@dataclass
class Trained:
    """A trained surrogate, its metrics and the metadata saved with it."""

    model: object
    metrics: dict
    extra: dict
    label: str

    def save(self, path) -> None:
        self.model.save(path, self.extra)


def train(
    kind: str,
    material,
    settings: NNSettings | RFSettings,
    *,
    tables: Sequence[str | Path],
    train_only_tables: Sequence[str | Path] = (),
    seed: int,
    threads: int = 1,
    observable: str = "heap_aor",
) -> Trained:
    """Pool the tables, split them, train the NN ensemble or the RF on `observable` (the
    heap AoR, or the drum AoR of a two-test study), and measure it."""
    ranges = material.surrogate_ranges
    data = load_dataset(
        tables,
        ranges,
        seed,
        train_only_tables=train_only_tables,
        validation_fraction=settings.validation_fraction,
        test_fraction=settings.test_fraction,
        observable=observable,
    )
    if kind == "nn":
        from demcal.surrogate.nn import search_nn

        model, metrics = search_nn(data, settings, seed=seed, threads=threads)
        best = model.members[0]
        label = f"nn ensemble of {len(model.members)} (best {best.layers}x{best.neurons})"
    elif kind == "rf":
        from demcal.surrogate.rf import train_rf

        model, metrics = train_rf(data, settings, seed=seed, threads=threads)
        label = f"rf {settings.n_trees} trees"
    else:
        raise ConfigError("<command line>", "kind", kind, "nn or rf")
    metrics |= {
        "material": str(material.name),
        "threads": threads,
        "train_only_tables": [str(table) for table in train_only_tables],
        **data.summary(),
    }
    extra = {
        "lower": list(ranges.lower),
        "upper": list(ranges.upper),
        "parameters": list(PARAMETERS),
        "material": str(material.name),
        "tables": [str(table) for table in tables],
        "train_only_tables": [str(table) for table in train_only_tables],
        "observable": observable,
    }
    return Trained(model, metrics, extra, label)


def candidates(
    material,
    model_path: str | Path,
    settings: CandidateSettings,
    *,
    target: float | None = None,
    packing_seed: int,
    exclude_tables: Sequence[str | Path] = (),
    failure_tables: Sequence[str | Path] = (),
    threads: int = 1,
    drum_model_path: str | Path | None = None,
    drum_target: float | None = None,
    drum_seed_noise: float | None = None,
) -> CandidateResult:
    """Load the model, check it belongs to the material's box, and find the candidates.

    `target` defaults to the material's measured AoR (the workflow passes a scale-shifted one).
    With `drum_model_path` (a model trained on the drum AoR) every candidate must meet both
    targets; `drum_target` defaults to the material's measured drum AoR and `drum_seed_noise`
    to the schema's grainlearning.drum_noise.
    """
    model, ranges = _load_checked(material, settings.kind, model_path, threads, "heap_aor")
    drum = None
    if drum_model_path is not None:
        drum_model, _ = _load_checked(
            material, settings.kind, drum_model_path, threads, "drum_aor", "--drum-model"
        )
        if drum_target is None:
            drum_target = float(material.observables(["drum_aor"]).values[0])
        if drum_seed_noise is None:
            drum_seed_noise = defaults("grainlearning")["drum_noise"]
        drum = DrumModel(drum_model, float(drum_target), float(drum_seed_noise))
    excluded = [read_aor_table(p, "--exclude-tables") for p in exclude_tables]
    failures = [read_aor_table(p, "--failure-tables") for p in failure_tables]
    target_source = "measured_aor" if target is None else "--target"
    target = float(material.measured_aor if target is None else target)
    result = find_candidates(
        model,
        ranges,
        settings,
        target,
        packing_seed=packing_seed,
        exclude_tables=excluded,
        failure_tables=failures,
        failure_seed=packing_seed,
        drum=drum,
        prior=material.prior(ranges) if material.priors else None,
    )
    result.summary.update(
        {
            "model": str(model_path),
            **({} if drum is None else {"drum_model": str(drum_model_path)}),
            "material": str(material.name),
            "target_source": target_source,
            "exclude_tables": [str(p) for p in exclude_tables],
            "failure_tables": [str(p) for p in failure_tables],
            "threads": threads,
        }
    )
    if result.summary["failure_model"] is not None:
        result.summary["failure_model"]["tables"] = [str(p) for p in failure_tables]
    return result


def _load_checked(material, kind: str, path, threads: int, observable: str, key="--model"):
    """(model, ranges) of a saved surrogate of `observable` over the material's box."""
    from demcal.surrogate.models import load_surrogate

    model, ranges, saved = load_surrogate(kind, path, threads)
    box = material.surrogate_ranges
    if not (np.allclose(ranges.lower, box.lower) and np.allclose(ranges.upper, box.upper)):
        raise ConfigError(
            path,
            "lower/upper",
            ranges.as_dict(),
            f"the surrogate_ranges of {material.name}: {box.as_dict()} (retrain the model)",
        )
    trained_on = saved.get("observable", "heap_aor")  # a file without the key: the heap
    if trained_on != observable:
        raise ConfigError(path, key, f"a model of {trained_on}", f"a model trained on {observable}")
    return model, ranges
