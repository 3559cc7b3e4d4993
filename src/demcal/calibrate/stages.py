"""The calibration stages behind `demcal sample | aggregate | gl-update | gl-summary |
gl-candidates`: each checks all of its inputs, computes, and returns what the command writes.

Every user error is one `ConfigError(source, key, value, allowed)`: schema keys are checked by
the config schema (`demcal.schemas`), everything else by `Checks.require`. `Checks.key_name`
maps a parameter name (e.g. "n_next") to the name the caller knows (the CLI: "--n-next"), so
the messages name what the user typed.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from demcal import schemas
from demcal.calibrate.candidates import CandidateSelection, select_candidates, study_runs
from demcal.calibrate.grainlearning import FilterSettings, run_iteration
from demcal.calibrate.sampling import METHODS, draw_samples, unit_samples
from demcal.calibrate.state import build_state, read_state, state_mixture
from demcal.calibrate.summary import summarize, summary_markdown
from demcal.errors import ConfigError, ResultFileError
from demcal.materials import Material, load_material
from demcal.materials.measurements import OBSERVABLES, PRIMARY
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.tables import aggregate, observable_matrix, read_table

#: Largest AoR a target may be (degrees).
MAX_AOR = 90.0

Path = str | os.PathLike


def _key_as_given(key: str) -> str:
    return key


@dataclass(frozen=True)
class Checks:
    """Where input comes from (`source`) and how its keys are called (`key_name`)."""

    source: object = "<arguments>"
    key_name: Callable[[str], str] = field(default=_key_as_given)

    def require(self, ok: bool, key: str, value: object, allowed: str) -> None:
        """The one error helper of the stages: ConfigError(source, key_name(key), ...)."""
        if not ok:
            raise ConfigError(self.source, self.key_name(key), value, allowed)

    def schema(self, section: str, values: Mapping, names: Mapping[str, str] | None = None) -> dict:
        """Check `values` (schema keys of `section`) with the config schema; `names` maps a
        schema key to the parameter it came from (e.g. samples_per_iteration -> n_next)."""
        names = names or {}
        return schemas.check_section(
            section, values, self.source, lambda key: self.key_name(names.get(key, key))
        )

    def settings(self, values: Mapping) -> FilterSettings:
        return FilterSettings.from_options(values, self.source, self.key_name)


# ---- shared checks -----------------------------------------------------------------------------


def attempt_ranges(material: Material, name: str) -> ParameterRanges:
    if name not in material.attempts:
        raise ConfigError(
            material.path,
            "calibration_attempts",
            name,
            f"one of the attempts {', '.join(material.attempts)}",
        )
    return material.attempts[name]


def check_within(table: pd.DataFrame, ranges: ParameterRanges, path: object) -> None:
    """Every row of a table must lie in the attempt's box (else the wrong attempt was named)."""
    theta = table[list(PARAMETERS)].to_numpy(dtype=float)
    slack = 1e-12 * np.maximum(1.0, np.abs(ranges.upper_array))
    outside = np.any(
        (theta < ranges.lower_array - slack) | (theta > ranges.upper_array + slack), axis=1
    )
    if outside.any():
        first = int(np.argmax(outside))
        raise ConfigError(
            path,
            f"run {first} parameters",
            theta[first].tolist(),
            f"inside the attempt ranges {ranges.as_dict()}",
        )


def check_fixed(table: pd.DataFrame, material: Material, path: object) -> None:
    """Every row of a table holds the values the material's priors fix (else the table was
    sampled before the prior was set: rerun it)."""
    for name, value in material.fixed_parameters().items():
        column = table[name].to_numpy(dtype=float)
        wrong = ~np.isclose(column, value, rtol=1e-9, atol=0.0)
        if wrong.any():
            first = int(np.argmax(wrong))
            raise ConfigError(
                path,
                f"run {first} {name}",
                float(column[first]),
                f"{value:g}, fixed by priors.{name}.value of {material.path}",
            )


@dataclass(frozen=True)
class Target:
    """The AoR a stage calibrates against and where it came from."""

    aor: float
    measured_aor: float

    @property
    def scale_correction(self) -> float:
        return self.aor - self.measured_aor


def resolve_target(
    material: Material,
    target: float | None,
    scale_correction: float | None,
    checks: Checks,
) -> Target:
    """target (degrees), or measured_aor + scale_correction, or the material's measured_aor."""
    checks.require(
        target is None or scale_correction is None,
        "target",
        (target, scale_correction),
        "either a target or a scale correction, not both",
    )
    measured = float(material.measured_aor)
    if scale_correction is not None:
        checks.require(
            np.isfinite(scale_correction), "scale_correction", scale_correction, "a finite number"
        )
        value, key = measured + float(scale_correction), "scale_correction"
    elif target is not None:
        value, key = float(target), "target"
    else:
        value, key = measured, "target"
    checks.require(
        np.isfinite(value) and 0.0 < value < MAX_AOR,
        key,
        value if key == "target" else scale_correction,
        f"a target AoR in (0, {MAX_AOR:g}) degrees (measured_aor {measured:g} + correction)",
    )
    return Target(value, measured)


@dataclass(frozen=True)
class ObservableTargets:
    """What the filter calibrates on: names (OBSERVABLES order, the heap first), targets y (the
    heap's is the resolved calibration target, the others the measured values) and the
    material's weights; `observation_weights` is the filter's W = 1 / weight (None for the heap
    alone, which needs no weights)."""

    names: tuple[str, ...]
    targets: np.ndarray
    weights: np.ndarray

    @property
    def observation_weights(self) -> np.ndarray | None:
        return None if len(self.names) == 1 else 1.0 / self.weights

    def target(self, name: str) -> float | None:
        return float(self.targets[self.names.index(name)]) if name in self.names else None

    def as_dict(self) -> dict:
        from demcal.calibrate.grainlearning import normalised_observation_weights

        inverse = np.ones(1) if self.observation_weights is None else self.observation_weights
        return {
            "names": list(self.names),
            "targets": self.targets.tolist(),
            "weights": self.weights.tolist(),
            "observation_weights": inverse.tolist(),
            "normalised_observation_weights": normalised_observation_weights(inverse).tolist(),
        }


def resolve_observables(
    material: Material, names: Sequence[str] | None, goal: Target, checks: Checks
) -> ObservableTargets:
    """The observables `names` (default: the heap AoR alone) of the material, each measured
    (else a ConfigError naming the material file); the heap must be one of them."""
    names = tuple(names or (PRIMARY,))
    for name in names:
        checks.require(name in OBSERVABLES, "observables", name, f"one of {', '.join(OBSERVABLES)}")
    checks.require(PRIMARY in names, "observables", list(names), f"a list that includes {PRIMARY}")
    measured = material.observables(names)
    targets = measured.values.astype(float).copy()
    targets[measured.names.index(PRIMARY)] = goal.aor
    return ObservableTargets(measured.names, targets, measured.weights.astype(float))


@dataclass(frozen=True)
class Study:
    """One GrainLearning study read back: its material, box, states and tables (in order)."""

    material: Material
    ranges: ParameterRanges
    states: list[dict]
    tables: list[pd.DataFrame]


def load_study(
    material_path: Path,
    attempt: str,
    state_paths: Sequence[Path],
    table_paths: Sequence[Path],
    checks: Checks = Checks(),  # noqa: B008
) -> Study:
    """Material, ranges, states and tables of a study, cross-checked: one table per state, the
    states are iterations 0, 1, ... of `attempt`, and each table holds its state's runs."""
    material = load_material(material_path)
    ranges = attempt_ranges(material, attempt)
    checks.require(
        len(state_paths) == len(table_paths),
        "states/tables",
        f"{len(state_paths)} states, {len(table_paths)} tables",
        "one table per state",
    )
    states = [read_state(p) for p in state_paths]
    for k, (state, path) in enumerate(zip(states, state_paths, strict=True)):
        if state["iteration"] != k or state["attempt"] != attempt:
            raise ConfigError(
                path,
                "iteration/attempt",
                (state["iteration"], state["attempt"]),
                f"iteration {k} of attempt {attempt!r} (states in order)",
            )
    tables = [read_table(p) for p in table_paths]
    for state, table, path in zip(states, tables, table_paths, strict=True):
        if state["runs"] != table["run"].tolist():
            raise ConfigError(
                path,
                "run",
                f"{len(table)} rows",
                f"the {len(state['runs'])} runs of state iteration "
                f"{state['iteration']} (tables in iteration order)",
            )
    return Study(material, ranges, states, tables)


# ---- stages --------------------------------------------------------------------------------------


def sample(
    material_path: Path,
    attempt: str | None,
    surrogate_ranges: bool,
    method: str,
    n: int,
    seed: int,
    scramble: bool,
    checks: Checks = Checks(),  # noqa: B008
) -> np.ndarray:
    """n parameter combinations (n, 4) over an attempt's box or the surrogate ranges.

    The material's priors shape them (`demcal.materials.priors`): the unit samples are mapped
    through each parameter's inverse CDF, so a fixed parameter holds its value in every row and
    a normal or log-normal is followed over the attempt's box. The surrogates' training design
    (`surrogate_ranges`) honours only the fixed ones and stays space-filling over the box
    otherwise (config/README.md, "Priors: what you already know"). Without priors the samples
    are exactly `draw_samples`'.
    """
    material = load_material(material_path)
    ranges = material.surrogate_ranges if surrogate_ranges else attempt_ranges(material, attempt)
    checks.require(method in METHODS, "method", method, f"one of {', '.join(METHODS)}")
    checks.require(n >= 1, "n", n, "an integer >= 1")
    if not material.priors:
        return draw_samples(ranges, method, n, seed, scramble)
    prior = material.prior() if surrogate_ranges else material.attempt_prior(attempt)
    if surrogate_ranges:
        prior = prior.fixed_only()
    return prior.from_unit(unit_samples(method, n, len(PARAMETERS), seed, scramble))


def aggregate_runs(samples: Path, results: Sequence[Path], out: Path) -> pd.DataFrame:
    """The AoR table of a sample file; a bad result file names itself and how to redo it."""
    try:
        return aggregate(samples, results)
    except ResultFileError as exc:
        bad = next((r for r in results if str(r) in str(exc)), "<the file named above>")
        raise ResultFileError(
            f"{exc}. The table was not written. To redo that run, delete the file and rebuild "
            f"the table and what follows from it: rm {bad} && snakemake --cores 2 "
            f"--forcerun {out}"
        ) from None


@dataclass(frozen=True)
class UpdateOutputs:
    """What one gl-update writes: the state, the next samples, and table K with weights."""

    state: dict
    next_samples: np.ndarray
    weighted_table: pd.DataFrame


def gl_update(
    material_path: Path,
    attempt: str,
    iteration: int,
    tables: Sequence[Path],
    previous_state: Path | None,
    settings: FilterSettings,
    n_next: int,
    seed: int,
    packing_seed: int,
    next_samples_path: Path,
    target: float | None = None,
    scale_correction: float | None = None,
    checks: Checks = Checks(),  # noqa: B008
    observables: Sequence[str] | None = None,
) -> UpdateOutputs:
    """One filter iteration on table K = `iteration` (tables of iterations 0..K given).

    The previous state is required exactly when K > 0 and must be iteration K-1 of the same
    attempt and ranges; table K must lie inside the attempt's box; the ESS target must exceed
    1/N. `observables` (default: heap_aor alone) are the table columns the filter compares with
    the material's measurements, weighted by the material's weights (W = 1 / weight); a
    sample with any failed test has zero weight. Nothing is written here.
    """
    material = load_material(material_path)
    ranges = attempt_ranges(material, attempt)
    k = iteration
    checks.require(k >= 0, "iteration", k, "an integer >= 0")
    checks.schema(
        "grainlearning", {"samples_per_iteration": n_next}, {"samples_per_iteration": "n_next"}
    )
    checks.require(
        len(tables) == k + 1,
        "tables",
        f"{len(tables)} files",
        f"the tables of iterations 0..{k} ({k + 1} files)",
    )
    checks.require(
        (previous_state is not None) == (k > 0),
        "previous_state",
        previous_state,
        "the state of iteration K-1 exactly when K > 0",
    )
    goal = resolve_target(material, target, scale_correction, checks)
    compared = resolve_observables(material, observables, goal, checks)
    previous = None
    if previous_state is not None:
        previous = read_state(previous_state)
        if (
            previous["iteration"] != k - 1
            or previous["attempt"] != attempt
            or previous["ranges"] != ranges.as_dict()
        ):
            raise ConfigError(
                previous_state,
                "iteration/attempt/ranges",
                (previous["iteration"], previous["attempt"], previous["ranges"]),
                f"iteration {k - 1} of attempt {attempt!r} with ranges {ranges.as_dict()}",
            )
    table = read_table(tables[k])
    check_within(table, ranges, tables[k])
    prior = material.attempt_prior(attempt) if material.priors else None
    check_fixed(table, material, tables[k])
    # ESS >= 1/N for any sigma: a target at or below 1/N can never be met from above, and sigma
    # would collapse to sigma_min on the first iteration.
    checks.require(
        settings.ess_target > 1.0 / len(table),
        "ess_target",
        settings.ess_target,
        f"> 1/N = {1.0 / len(table):.3g} for the N = {len(table)} runs of {tables[k]}",
    )
    multi = len(compared.names) > 1
    result = run_iteration(
        table[list(PARAMETERS)].to_numpy(dtype=float),
        (
            observable_matrix(table, compared.names, tables[k])
            if multi
            else table["aor"].to_numpy(float)
        ),
        compared.targets if multi else np.array([goal.aor]),
        ranges,
        settings,
        n_next,
        seed,
        sigma_previous=None if previous is None else float(previous["sigma"]),
        proposal=None if previous is None else state_mixture(previous),
        observation_weights=compared.observation_weights,
        prior=prior,
    )
    state = build_state(
        material=material.name,
        attempt=attempt,
        iteration=k,
        table_path=tables[k],
        table=table,
        target=goal.aor,
        measured_aor=goal.measured_aor,
        ranges=ranges,
        settings=settings,
        result=result,
        seed=seed,
        packing_seed=packing_seed,
        next_samples_path=next_samples_path,
        observables=compared.as_dict(),
        priors=material.priors_as_given(),
    )
    return UpdateOutputs(state, result.next_samples, table.assign(weight=result.weights))


def gl_summary(
    material_path: Path,
    attempt: str,
    states: Sequence[Path],
    tables: Sequence[Path],
    tolerance: float,
    min_distance: float,
    target: float | None = None,
    scale_correction: float | None = None,
    checks: Checks = Checks(),  # noqa: B008
) -> tuple[dict, str]:
    """summary.json (dict) and summary.md (text) of one study."""
    checks.schema("grainlearning", {"tolerance": tolerance})
    checks.schema("surrogate", {"min_distance": min_distance})
    study = load_study(material_path, attempt, states, tables, checks)
    goal = resolve_target(study.material, target, scale_correction, checks)
    summary = summarize(
        study.states,
        study.tables,
        goal.aor,
        tolerance,
        material=study.material.name,
        attempt=attempt,
        measured_aor=goal.measured_aor,
        distinct_box=study.material.surrogate_ranges,
        min_distance=min_distance,
    )
    return summary, summary_markdown(summary)


def gl_candidates(
    material_path: Path,
    attempt: str,
    tables: Sequence[Path],
    k: int,
    tolerance: float,
    min_distance: float,
    replicates: int,
    packing_seed: int,
    target: float | None = None,
    scale_correction: float | None = None,
    checks: Checks = Checks(),  # noqa: B008
    observables: Sequence[str] | None = None,
) -> CandidateSelection:
    """The K best distinct combinations of a study's ok runs and their validation samples.

    With the drum among `observables`, a run is ok only when both tests are and its error is
    the larger of |AoR - target| and |drum AoR - measured drum AoR|."""
    checks.schema(
        "grainlearning",
        {"validation_candidates": k, "validation_replicates": replicates, "tolerance": tolerance},
        {"validation_candidates": "k", "validation_replicates": "replicates"},
    )
    checks.schema("surrogate", {"min_distance": min_distance})
    checks.require(packing_seed >= 0, "packing_seed", packing_seed, "an integer >= 0")
    material = load_material(material_path)
    ranges = attempt_ranges(material, attempt)
    goal = resolve_target(material, target, scale_correction, checks)
    compared = resolve_observables(material, observables, goal, checks)
    frames = [read_table(p) for p in tables]
    for frame, path in zip(frames, tables, strict=True):
        check_within(frame, ranges, path)
        observable_matrix(frame, compared.names, path)  # every observable's runs are there
    study = f"gl_{attempt}"
    selection = select_candidates(
        study_runs(frames, study),
        goal.aor,
        material.surrogate_ranges,
        k,
        tolerance,
        min_distance,
        replicates,
        packing_seed,
        source=checks.source,
        seed_key=checks.key_name("packing_seed"),
        drum_target=compared.target("drum_aor"),
    )
    info = {
        **selection.info,
        "material": material.name,
        "attempt": attempt,
        "study": study,
        "measured_aor": goal.measured_aor,
        "scale_correction": goal.scale_correction,
        "observables": compared.as_dict(),
        "tables": [str(p) for p in tables],
    }
    return CandidateSelection(selection.candidates, selection.samples, info)
