"""The options of the workflow's `demcal` commands, built from the config in one way.

`command_options` turns (option, value) pairs into the command-line string; every other
function here picks the pairs of one command from the validated config dict. The strings are
also the rules' parameters, which Snakemake compares to decide reruns: a change here reruns
the jobs whose options change, and only those.

>>> command_options({"--k": 4, "--observables": ["heap_aor", "drum_aor"], "--seed": None})
'--k 4 --observables heap_aor drum_aor'
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from demcal import schemas
from demcal.plan.sizes import LARGE_STUDY, drum_on, run_scale

Pairs = Mapping[str, object] | Iterable[tuple[str, object]]


def option_name(key: str) -> str:
    """The command-line spelling of a config key: size_factor -> --size-factor."""
    return "--" + key.replace("_", "-")


def command_options(options: Pairs) -> str:
    """`--option value` per pair, in order, as one string.

    None and empty lists are left out (an input a job does not have), a list gives its items
    separated by spaces, True gives `--option` and False `--no-option`.

    >>> command_options([("--search", False), ("--tables", ["a.csv", "b.csv"]), ("--n", 3)])
    '--no-search --tables a.csv b.csv --n 3'
    """
    pairs = options.items() if isinstance(options, Mapping) else options
    parts = []
    for option, value in pairs:
        if value is None:
            continue
        if isinstance(value, bool):
            parts.append(option if value else "--no-" + option.removeprefix("--"))
        elif isinstance(value, list | tuple):
            if value:
                parts.append(f"{option} {' '.join(str(item) for item in value)}")
        else:
            parts.append(f"{option} {value}")
    return " ".join(parts)


def observable_options(config: Mapping) -> list[tuple[str, object]]:
    """`--observables` of the commands that weigh several observables (none for the heap alone,
    so a heap-only workflow's options stay as they were)."""
    return [("--observables", list(config["observables"]) if drum_on(config) else None)]


def setting_options(config: Mapping, values: Mapping, keys: Iterable[str]) -> str:
    """`demcal heap` / `demcal drum` options of test settings `values`, in the order of `keys`
    (the command's settings), then the engine target. The threads come from the rule, so that
    `--threads` reaches numba; the default law `linear` is left out, so that a linear-law run
    has the same options (and rerun trigger) whether or not the config names the law."""
    pairs = [
        (option_name(key), values[key])
        for key in keys
        if key in values
        and key != "threads"
        and not (key == "contact_law" and values[key] == "linear")
    ]
    return command_options([*pairs, ("--engine-target", config["engine"]["target"])])


def heap_options(config: Mapping, study: str, keys: Iterable[str]) -> str:
    """Every heap setting of the config as `demcal heap` options, at the study's scale
    (`keys`: the settings of `demcal heap`, demcal.cli.heap.SETTINGS)."""
    values = {**config["heap"], "size_factor": run_scale(config, study)}
    if study == LARGE_STUDY:  # a large heap's own wall-time limit
        values["max_wall_time"] = config["check_scale"]["max_wall_time"]
    defaults = schemas.defaults("heap")
    for key in schemas.LATER_HEAP_SETTINGS:  # at its default: the options of old runs
        if values.get(key) == defaults[key]:
            del values[key]
    return setting_options(config, values, keys)


def check_scale_options(config: Mapping) -> str:
    """`demcal check-scale-samples` options: how many combinations, how many seeds each."""
    check = config["check_scale"]
    return command_options(
        [("--combinations", check["combinations"]), ("--replicates", check["replicates"])]
    )


def drum_options(config: Mapping, keys: Iterable[str], froude: float | None = None) -> str:
    """Every drum setting (the config's drum section with the drum schema's defaults) as
    `demcal drum` options (`keys`: demcal.cli.drum.SETTING_OPTIONS); a design candidate's
    Froude number in place of drum.froude, so that the run cache keys it."""
    values = dict(config["drum"])
    if froude is not None:
        values["froude"] = froude
    return setting_options(config, values, keys)


def gl_update_options(config: Mapping) -> str:
    """`demcal gl-update` options of the filter (besides the files, target and seeds)."""
    gl = config["grainlearning"]
    return command_options(
        [
            ("--ess-target", gl["ess_target"]),
            ("--sigma-max", gl["sigma_max"]),
            ("--sigma-min", gl["sigma_min"]),
            ("--sigma-tol", gl["sigma_tol"]),
            ("--aor-noise", gl["aor_noise"]),
            ("--max-components", gl["max_components"]),
            ("--proposal-correction", gl["proposal_correction"]),
            ("--n-next", gl["samples_per_iteration"]),
            *observable_options(config),
            ("--drum-noise", gl["drum_noise"] if drum_on(config) else None),
        ]
    )


def gl_candidates_options(config: Mapping) -> str:
    """`demcal gl-candidates` options: how many distinct candidates, how far apart, how often
    each is rerun."""
    gl = config["grainlearning"]
    return command_options(
        [
            ("--k", gl["validation_candidates"]),
            ("--tolerance", gl["tolerance"]),
            ("--min-distance", config["surrogate"]["min_distance"]),
            ("--replicates", gl["validation_replicates"]),
            *observable_options(config),
        ]
    )


def _scales(config: Mapping) -> list[tuple[str, object]]:
    """The scales of the models; the target's only when it is not the reference scale (so a
    default run's commands stay as they were)."""
    heap = config["heap"]
    target = heap.get("target_scale", "reference")
    return [
        ("--calibration-scale", heap["size_factor"]),
        ("--reference-scale", heap["reference_scale"]),
        ("--target-scale", None if target == "reference" else target),
    ]


def reference_candidates_options(config: Mapping) -> str:
    """`demcal reference-candidates` options of the scale transfer and the round's size."""
    ref = config["reference"]
    return command_options(
        [
            *_scales(config),
            ("--scale-slope", ref["scale_slope"]),
            ("--combinations", ref["combinations"]),
            ("--required", ref["required"]),
            ("--spare", ref["spare"]),
            ("--replicates", ref["replicates"]),
            ("--tolerance", ref["tolerance"]),
            ("--scale-slope-std", config["posterior"]["scale_slope_std"]),
            ("--min-distance", ref["min_distance"]),
            *observable_options(config),
        ]
    )


def reference_verdict_options(config: Mapping) -> str:
    """`demcal reference-verdict` options: the scales and when a round has converged."""
    ref = config["reference"]
    return command_options(
        [
            *_scales(config),
            ("--required", ref["required"]),
            ("--tolerance", ref["tolerance"]),
            *observable_options(config),
        ]
    )


def _posterior_model(config: Mapping, draws: bool) -> list[tuple[str, object]]:
    posterior = config["posterior"]
    return [
        *_scales(config),
        ("--scale-slope", config["reference"]["scale_slope"]),
        ("--scale-slope-std", posterior["scale_slope_std"]),
        ("--points", posterior["points"]),
        ("--draws", posterior["draws"] if draws else None),
        ("--measurement-seeds", posterior["measurement_seeds"]),
        ("--observables", list(config["observables"])),
    ]


def posterior_options(config: Mapping) -> str:
    """`demcal posterior` options of the emulator, the scale transfer and the error model."""
    return command_options(_posterior_model(config, draws=True))


def refine_samples_options(config: Mapping) -> str:
    """`demcal refine-samples` options: a wave's size and its implausibility cut."""
    posterior = config["posterior"]
    return command_options(
        [
            ("--n", posterior["wave_draws"]),
            ("--n-reference", posterior["wave_reference_draws"]),
            ("--implausibility-cut", posterior["implausibility_cut"]),
        ]
    )


def check_samples_options(config: Mapping) -> str:
    """`demcal check-samples` options: how many posterior draws the predictive check reruns."""
    return command_options([("--n", config["posterior"]["check_draws"])])


def posterior_check_options(config: Mapping, scale: str) -> str:
    """`demcal posterior-check` options: the scale of the runs and the tolerance they are held
    to (the reference stage's: |AoR - measured| at the reference scale)."""
    return command_options([("--scale", scale), ("--tolerance", config["reference"]["tolerance"])])


def design_options(config: Mapping) -> str:
    """`demcal design` options: the posterior's model, then the candidates and the expected-
    posterior estimate."""
    design = config["design"]
    return command_options(
        [
            *_posterior_model(config, draws=False),
            ("--candidates", list(design["candidates"])),
            ("--truths", design["truths"]),
            ("--branches", design["branches"]),
            ("--separated-mass", design["separated_mass"]),
            ("--uncertainty", design["uncertainty"]),
        ]
    )


def surrogate_options(config: Mapping, keys: Mapping[str, str], drum: bool = False) -> str:
    """Options of a surrogate command from the `surrogate:` section: `keys` maps each of its
    settings to its key there (`schema_keys()` of the settings classes of
    demcal.surrogate.settings). A drum model (`drum`) learns the drum AoR with the drum's
    seed noise."""
    values = dict(config["surrogate"])
    if drum:
        values["seed_noise"] = config["grainlearning"]["drum_noise"]
    return command_options(
        [
            ("--observable", "drum_aor" if drum else None),
            *((option_name(field), values[key]) for field, key in keys.items()),
        ]
    )


def drum_candidate_options(
    config: Mapping, drum_model: Sequence[str], drum_target: float | None
) -> str:
    """`demcal candidates` options of the drum model and target (heap + drum studies only)."""
    if not drum_on(config):
        return ""
    return command_options(
        [
            ("--drum-model", list(drum_model)),
            ("--drum-target", drum_target),
            ("--drum-seed-noise", config["grainlearning"]["drum_noise"]),
        ]
    )


def validation_options(set_name: str, drum_target: float | None) -> str:
    """`demcal validation-table` options of a set: the round of a surrogate set, and the
    measured drum AoR of a heap + drum study (joined with a space before it even when there is
    no round, as the jobs of existing stores have it)."""
    surrogate_round = set_name.split("round")[1] if "round" in set_name else None
    rounds = command_options({"--round": surrogate_round})
    if drum_target is None:
        return rounds
    return f"{rounds} {command_options({'--drum-target': drum_target})}"


#: Input name of the report rules -> option of `demcal calibrated` / `demcal compare`.
REPORT_OPTIONS = {
    "gl": "--gl-summaries",
    "states": "--gl-states",
    "validations": "--validations",
    "metrics": "--surrogate-metrics",
    "training": "--training-tables",
    "references": "--references",
    "posterior": "--posterior",
    "posterior_draws": "--posterior-draws",
    "posterior_check": "--posterior-check",
    "design": "--design",
    "check_table": "--check-table",
}


#: The inputs of `demcal calibrated` (the rule calibrated's), in the order of its options.
CALIBRATED_INPUTS = (
    "gl",
    "states",
    "validations",
    "references",
    "posterior",
    "posterior_draws",
    "posterior_check",
    "design",
    "check_table",
)


def calibrated_options(config: Mapping, inputs: object) -> str:
    """`demcal calibrated`'s input options, and the direct check's scale when it ran."""
    check = config["check_scale"]
    scale = command_options({"--check-scale": check["size_factor"] if check["enabled"] else None})
    return " ".join(filter(None, [report_options(inputs, CALIBRATED_INPUTS), scale]))


def report_options(inputs: object, keys: Iterable[str]) -> str:
    """The report commands' options of the named inputs `keys` (attributes of `inputs`, the
    rule's input; empty ones left out, as are those not known before a checkpoint has run)."""
    return command_options(
        [(REPORT_OPTIONS[key], list(getattr(inputs, key, None) or [])) for key in keys]
    )
