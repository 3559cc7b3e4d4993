# What every stage's rules share: the config (validated against its schema, which fills in the
# defaults), the checks that stop a bad config or material file before any job, the material
# files, the wildcards and the input functions. What a stage runs and with which options is
# computed from the config by demcal.plan (pure functions, tests/plan/); the input functions
# here only pass it the wildcards and what the checkpoints have written.
import json
import sys
from pathlib import Path

from snakemake.utils import validate

from demcal import plan, schemas
from demcal.cli.drum import SETTING_OPTIONS as DRUM_SETTINGS
from demcal.cli.heap import SETTING_OPTIONS as HEAP_SETTINGS
from demcal.errors import ConfigError
from demcal.fingerprint import drum_engine_hash, engine_hash
from demcal.materials import load_material
from demcal.plan import targets
from demcal.scale import prior_calibration_target
from demcal.surrogate.settings import CandidateSettings, NNSettings, RFSettings

# ---- Config: schema validation (the single source of defaults) and checks ----


def fail(message):
    """Stop before any job with a one-line message (no traceback)."""
    print(f"demcal workflow: error: {message}", file=sys.stderr)
    sys.exit(1)


def _coerce_strings(values, schema):
    """`--config key='{a: 1}'` gives nested values as strings (Snakemake parses them with
    YAML's BaseLoader): convert those the schema types as numbers or booleans."""
    import yaml

    for key, value in values.items():
        spec = schema.get("properties", {}).get(key, {})
        if isinstance(value, dict):
            _coerce_strings(value, spec)
        elif isinstance(value, str) and {"number", "integer", "boolean"} & set(
            spec.get("type")
            if isinstance(spec.get("type"), list)
            else [spec.get("type")]
        ):
            try:
                parsed = yaml.safe_load(value)
            except yaml.YAMLError:
                continue
            if not isinstance(parsed, str):  # a string-or-number key keeps its words
                values[key] = parsed


def _config_source(path):
    """Where the value at key `path` came from: the command line or the config files."""
    given = workflow.config_settings.config
    for part in path:
        if not isinstance(given, dict) or part not in given:
            break
        given = given[part]
    else:
        return "--config (command line)"
    if path and path[0] in workflow.config_settings.config:
        return "--config (command line)"
    return ", ".join(str(f) for f in workflow.configfiles) or "config"


def _config_error(path, value, allowed):
    fail(ConfigError(_config_source(path), ".".join(path), value, allowed))


def _validate_config():
    """Validate with the schema (the single source of defaults, which it also fills in)."""
    schema = schemas.load("config")
    _coerce_strings(config, schema)
    problem = schemas.first_error(config, schema)
    if problem is not None:
        path, value, allowed = problem
        key = ".".join(path) or "(top level)"
        fail(
            ConfigError(
                _config_source(path), key, value, f"{allowed}; see config/README.md"
            )
        )
    validate(config, str(schemas.SCHEMA_DIR / "config.schema.yaml"))


def _drum_settings():
    """The drum section checked against src/demcal/schemas/drum.schema.yaml (its defaults
    filled in), or a one-line stop naming the key."""
    from demcal.drum.config import DrumConfig

    _coerce_strings(config["drum"], schemas.load("drum"))
    try:
        settings = DrumConfig.from_settings(
            config["drum"], _config_source(["drum"]), lambda key: f"drum.{key}"
        )
    except ConfigError as exc:
        fail(exc)
    return {k: v for k, v in settings.as_dict().items() if k != "snapshot"}


def _check_drum(material):
    """The drum the config builds fits this material (a lab drum's fill and particle count)."""
    from demcal.drum.config import DrumConfig
    from demcal.drum.protocol import drum_setup

    try:
        drum_setup(material, DrumConfig.from_settings(config["drum"]))
    except ConfigError as exc:
        _config_error(
            ["drum", exc.key], exc.value, f"{exc.allowed} for {material.path}"
        )


def _check_observables():
    """The heap is the primary test."""
    if "heap_aor" not in config["observables"]:
        _config_error(
            ["observables"],
            config["observables"],
            "a list that includes heap_aor (the heap is the primary test; e.g. "
            "[heap_aor, drum_aor])",
        )


def _check_design():
    """The design's candidates run on the surrogates' training design."""
    if config["design"]["enabled"]:
        for section in ("surrogate", "posterior"):
            if not config[section]["enabled"]:
                _config_error(
                    ["design", "enabled"],
                    True,
                    f"false while {section}.enabled is false (the candidates run on the "
                    "surrogates' training design and are judged against the posterior)",
                )


def _load_materials():
    """Load every material file once so a bad file stops the run before any job."""
    materials = {}
    for name in config["materials"]:
        path = Path(config["material_dir"]) / f"{name}.yaml"
        if not path.is_file():
            _config_error(
                ["materials"],
                name,
                f"the name of a file <name>.yaml in material_dir '{config['material_dir']}' "
                f"({path} does not exist)",
            )
        try:
            material = load_material(path)
        except ConfigError as exc:
            fail(exc)
        for attempt in plan.attempts(config):
            if attempt not in material.attempts:
                _config_error(
                    ["grainlearning", "attempts"],
                    attempt,
                    f"an attempt of {path}: {', '.join(sorted(material.attempts))}",
                )
            try:
                material.attempt_prior(attempt)  # its priors fit the attempt's box
            except ConfigError as exc:
                fail(exc)
        try:
            material.observables(config["observables"])  # every one is measured
        except ConfigError as exc:
            fail(exc)
        if plan.drum_on(config):
            _check_drum(material)
        materials[name] = material
    return materials


def _check_check_scale():
    """The direct check reruns the reference stage's combinations, in a larger heap."""
    check, ref = config["check_scale"], config["reference"]
    if not check["enabled"]:
        return
    if not ref["enabled"]:
        _config_error(
            ["check_scale", "enabled"],
            True,
            "false while reference.enabled is false (it checks the reference stage's "
            "combinations)",
        )
    if check["combinations"] > ref["combinations"]:
        _config_error(
            ["check_scale", "combinations"],
            check["combinations"],
            f"an integer in [1, {ref['combinations']}] (reference.combinations: what the "
            "reference stage reruns at least)",
        )
    if check["size_factor"] <= config["heap"]["reference_scale"]:
        _config_error(
            ["check_scale", "size_factor"],
            check["size_factor"],
            f"a number > heap.reference_scale ({config['heap']['reference_scale']:g})",
        )


def _check_target_scale():
    """Each material's heap measurement scale: heap.target_scale at or beyond the reference
    scale (a pedestal radius in mm is converted with the material's d_num50)."""
    from demcal.posterior.target import parse_target_scale

    heap = config["heap"]
    for material in MATERIALS.values():
        try:
            parse_target_scale(
                heap["target_scale"], material.psd.d_num50, heap["reference_scale"], "-"
            )
        except ConfigError as exc:
            _config_error(
                ["heap", "target_scale"],
                exc.value,
                f"{exc.allowed} (for {material.path})",
            )


_validate_config()
# the drum section as the drum runs see it (the drum schema's defaults filled in)
config["drum"] = _drum_settings()
_check_observables()
MATERIALS = _load_materials()
_check_design()
_check_check_scale()
_check_target_scale()

HEAP = config["heap"]
DRUM = config["drum"]
GL = config["grainlearning"]
SUR = config["surrogate"]
DRUM_ON = plan.drum_on(config)


wildcard_constraints:
    material=r"[A-Za-z0-9_-]+",
    attempt=r"[A-Za-z0-9_-]+",
    study=r"gl_[A-Za-z0-9_-]+|surrogate|reference|refine|large",
    set=r"iter_\d+|train|validation|(nn|rf)_round\d+|round_\d+|wave_\d+|check|direct",
    k=r"\d+",
    r=r"\d+",
    j=r"\d+",
    run=r"\d+",
    model=r"nn|rf",


# ---- Material parts, targets and seeds: what of a material file each rule depends on ----
#
# Material files are read by the jobs but are NOT declared as inputs: each rule instead carries,
# as a parameter, exactly the part of the material file it depends on (physics, target, ranges;
# `material_part`). Snakemake reruns a job when its parameters change, so editing a material
# file's description reruns nothing and editing its measured AoR reruns only what uses the
# target, never a heap run whose physics, parameters and seed are unchanged.


def material_file(wildcards):
    return str(Path(config["material_dir"]) / f"{wildcards.material}.yaml")


def stable_seed(*keys):
    return plan.stable_seed(config, *keys)


def material_part(*parts):
    """The parts of the material file a rule depends on, as one string (a rule parameter).

    physics (density, collision time, PSD), target (measured AoR and the calibration-scale
    target derived from it), measurements (name, value, uncertainty of each), surrogate_ranges,
    ranges (of the wildcard's attempt), name, priors (the file's priors as given) and fixed
    (the values of the fixed ones). A material without priors has neither of the last two, so
    its parameters are what they were before priors existed.
    """

    def param(wildcards):
        material = MATERIALS[wildcards.material]
        values = {
            "physics": material.physics(),
            "target": [material.measured_aor, calibration_target(wildcards)]
            + observable_targets(material),
            "measurements": [
                [m.name, m.value, m.uncertainty] for m in material.measurements
            ],
            "surrogate_ranges": material.surrogate_ranges.as_dict(),
            "name": material.name,
        }
        if "ranges" in parts:
            values["ranges"] = material.attempts[wildcards.attempt].as_dict()
        if material.priors:
            values["priors"] = material.priors_as_given()
        if material.fixed_parameters():
            values["fixed"] = material.fixed_parameters()
        return json.dumps(
            {part: values[part] for part in parts if part in values}, sort_keys=True
        )

    return param


def observable_targets(material):
    """[name, value, weight] of every calibrated observable when there are several (nothing for
    the heap alone, so a heap-only workflow's parameters stay as they were)."""
    if not DRUM_ON:
        return []
    obs = material.observables(config["observables"])
    return [
        [name, float(value), float(weight)]
        for name, value, weight in zip(obs.names, obs.values, obs.weights)
    ]


def drum_target(wildcards):
    """The measured drum AoR of a heap + drum study (None for the heap alone)."""
    if not DRUM_ON:
        return None
    return float(MATERIALS[wildcards.material].observables(["drum_aor"]).values[0])


def calibration_target(wildcards):
    """Target AoR at the calibration scale: the measured one, shifted by the scale-law prior
    when the answer is for another (reference) scale."""
    measured = MATERIALS[wildcards.material].measured_aor
    if not config["reference"]["enabled"]:
        return measured
    return round(
        prior_calibration_target(
            measured,
            HEAP["size_factor"],
            HEAP["reference_scale"],
            config["reference"]["scale_slope"],
        ),
        6,
    )


def heap_options(wildcards):
    return plan.options.heap_options(config, wildcards.study, HEAP_SETTINGS)


def heap_physics(wildcards):
    """Everything a heap run's numbers depend on besides its sample row (rerun trigger)."""
    return json.dumps(
        {
            "material": json.loads(material_part("physics")(wildcards)),
            "heap": heap_options(wildcards),
            "engine": engine_hash(),
        },
        sort_keys=True,
    )


def drum_physics(wildcards):
    """What a drum run's numbers depend on besides its sample row and its options (the rule's
    `drum` parameter): the material's physics and the drum engine (rerun trigger)."""
    return json.dumps(
        {
            "material": json.loads(material_part("physics")(wildcards)),
            "engine": drum_engine_hash(),
        },
        sort_keys=True,
    )


# ---- Checkpoints: what the finished jobs decided ----


def gl_iterations_run(material, attempt):
    """GrainLearning iterations run (demcal.plan.iterations_run); gl_update is a checkpoint,
    so this unrolls one iteration at a time."""

    def converged(k):
        state = checkpoints.gl_update.get(material=material, attempt=attempt, k=k)
        return json.loads(Path(state.output.state).read_text()).get("converged")

    return plan.iterations_run(config, converged)


def ref_verdict(material, j):
    """The verdict of reference round j (reference_verdict is a checkpoint)."""
    path = checkpoints.reference_verdict.get(material=material, j=j).output[0]
    return json.loads(Path(path).read_text())


def ref_rounds_run(material):
    return plan.rounds_run(config, lambda j: ref_verdict(material, j))


def set_size(wildcards):
    """Rows of a sample file (a reference round's from the verdict of the round before)."""

    def valid_so_far(j):
        return ref_verdict(wildcards.material, j - 1)["valid_so_far"]

    return plan.set_size(config, wildcards.set, valid_so_far, wildcards.study)


# ---- Input functions (demcal.plan.targets) ----


def iterations_of(material):
    return lambda attempt: gl_iterations_run(material, attempt)


def sample_file(w):
    return targets.sample_file(w.material, w.study, w.set)


def run_results(w):
    return targets.run_results(config, w.material, w.study, w.set, set_size(w))


def gl_tables_upto(w):
    return targets.gl_tables(w.material, w.attempt, range(int(w.k) + 1))


def gl_previous_state(w):
    return targets.gl_previous_state(w.material, w.attempt, int(w.k))


def gl_states(w):
    return targets.gl_states(
        w.material, w.attempt, gl_iterations_run(w.material, w.attempt)
    )


def gl_tables(w):
    return targets.gl_tables(
        w.material, w.attempt, gl_iterations_run(w.material, w.attempt)
    )


def gl_all_tables(w):
    return targets.gl_all_tables(config, w.material, iterations_of(w.material))


def gl_validations(w):
    return targets.gl_validations(config, w.material)


def sur_validations(w):
    return targets.sur_validations(config, w.material)


def sur_metrics(w):
    return targets.sur_metrics(config, w.material)


def sur_train_only_tables(w):
    return targets.sur_train_only_tables(config, w.material, int(w.r))


def sur_failure_tables(w):
    return targets.sur_split_tables(
        config, w.material, iterations_of(w.material)
    ) + sur_train_only_tables(w)


def model_file(w):
    return targets.model_file(w.material, w.model, w.r)


def drum_model_files(w):
    return targets.drum_model_files(config, w.material, w.model, w.r)


def calibration_tables(w):
    return targets.calibration_tables(config, w.material, iterations_of(w.material))


def ref_round_files(w):
    """Every reference round's file (the direct check's input)."""
    return targets.ref_rounds(w.material, ref_rounds_run(w.material))


def ref_previous(w):
    return targets.ref_previous(w.material, int(w.j))


def ref_tables(w):
    return targets.ref_tables(w.material, ref_rounds_run(w.material))


def posterior_computed(material, k):
    """Was the posterior of wave k computed (enough ok runs)? (posterior is a checkpoint)"""
    path = checkpoints.posterior.get(material=material, k=k).output.document
    return json.loads(Path(path).read_text()).get("status") is None


def wave_passed(material, k):
    """Did wave k's runs pass the check of the posterior before it? (a checkpoint)"""
    path = checkpoints.refine_check.get(material=material, k=k).output[0]
    return bool(json.loads(Path(path).read_text()).get("passed"))


def waves_of(material):
    return plan.waves_run(
        config,
        lambda k: posterior_computed(material, k),
        lambda k: wave_passed(material, k),
    )


def wave_calibration_tables(w):
    """What the posterior of wave k fits its emulators on: every calibration-scale table and
    the waves' up to k."""
    waves = range(1, int(w.k) + 1)
    return calibration_tables(w) + targets.refine_tables(w.material, waves)


def wave_reference_tables(w):
    waves = range(1, int(w.k) + 1)
    return ref_tables(w) + targets.refine_reference_tables(w.material, waves)


def previous_posterior(w):
    return targets.posterior_wave(w.material, int(w.k) - 1)


def final_posterior(w):
    return targets.posterior_wave(w.material, plan.final_wave(waves_of(w.material)))


def final_calibration_tables(w):
    waves = waves_of(w.material)
    return calibration_tables(w) + targets.refine_tables(w.material, waves)


def final_reference_tables(w):
    return ref_tables(w) + targets.refine_reference_tables(
        w.material, waves_of(w.material)
    )


def predictive_check_inputs(w):
    """The final posterior, every wave's posterior and check, and the predictive check's runs
    (when posterior.check_draws > 0 and the final posterior was computed)."""
    m, waves = w.material, waves_of(w.material)
    inputs = {
        "document": f"results/{m}/posterior/posterior.json",
        "wave_posteriors": [
            targets.posterior_wave(m, k)["document"] for k in [0, *waves]
        ],
        "waves": targets.refine_checks(m, waves),
    }
    if config["posterior"]["check_draws"] > 0 and posterior_computed(
        m, plan.final_wave(waves)
    ):
        inputs["predictions"] = f"results/{m}/reference/samples/check.predictions.csv"
        inputs["table"] = f"results/{m}/reference/tables/check.csv"
    return inputs


def design_drum_runs(w):
    return targets.design_drum_runs(config, w.material)


def report_inputs(w):
    return targets.report_inputs(
        config,
        w.material,
        iterations_of(w.material),
        lambda: ref_rounds_run(w.material),
    )


def final_outputs():
    return targets.final_outputs(config)
