# Config validation, wildcard constraints, seeds and every input function of the workflow.
#
# Material files are read by the jobs but are NOT declared as inputs: each rule instead carries,
# as a parameter, exactly the part of the material file it depends on (physics, target, ranges;
# `material_part`). Snakemake reruns a job when its parameters change, so editing a material
# file's description reruns nothing and editing its measured AoR reruns only what uses the
# target, never a heap run whose physics, parameters and seed are unchanged.
import json
import sys
import zlib
from pathlib import Path

from snakemake.utils import validate

from demcal import schemas
from demcal.errors import ConfigError
from demcal.fingerprint import drum_engine_hash, engine_hash
from demcal.materials import load_material
from demcal.scale import prior_calibration_target, round_size
from demcal.surrogate.settings import CandidateSettings, NNSettings, RFSettings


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
        elif isinstance(value, str) and spec.get("type") in (
            "number",
            "integer",
            "boolean",
        ):
            try:
                values[key] = yaml.safe_load(value)
            except yaml.YAMLError:
                pass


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


_validate_config()

HEAP = config["heap"]
ENGINE_TARGET = f"--engine-target {config['engine']['target']}"
GL = config["grainlearning"]
SUR = config["surrogate"]
REF = config["reference"]
POSTERIOR = config["posterior"]
# What every study calibrates on: the heap AoR, and the drum AoR when listed (one drum run per
# sample beside its heap run, in every study; config/heap_and_drum.yaml).
OBS = config["observables"]
DRUM_ON = "drum_aor" in OBS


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


DRUM = _drum_settings()
if "heap_aor" not in OBS:
    fail(
        ConfigError(
            _config_source(["observables"]),
            "observables",
            OBS,
            "a list that includes heap_aor (the heap is the primary test; e.g. "
            "[heap_aor, drum_aor])",
        )
    )


def material_file(wildcards):
    return str(Path(config["material_dir"]) / f"{wildcards.material}.yaml")


def _load_materials():
    """Load every material file once so a bad file stops the run before any job."""
    materials = {}
    for name in config["materials"]:
        path = Path(config["material_dir"]) / f"{name}.yaml"
        if not path.is_file():
            fail(
                ConfigError(
                    _config_source(["materials"]),
                    "materials",
                    name,
                    f"the name of a file <name>.yaml in material_dir '{config['material_dir']}' "
                    f"({path} does not exist)",
                )
            )
        try:
            material = load_material(path)
        except ConfigError as exc:
            fail(exc)
        for attempt in GL["attempts"] if GL["enabled"] else []:
            if attempt not in material.attempts:
                fail(
                    ConfigError(
                        _config_source(["grainlearning", "attempts"]),
                        "grainlearning.attempts",
                        attempt,
                        f"an attempt of {path}: {', '.join(sorted(material.attempts))}",
                    )
                )
        try:
            material.observables(OBS)  # every calibrated observable is measured
        except ConfigError as exc:
            fail(exc)
        materials[name] = material
    return materials


MATERIALS = _load_materials()


wildcard_constraints:
    material=r"[A-Za-z0-9_-]+",
    attempt=r"[A-Za-z0-9_-]+",
    study=r"gl_[A-Za-z0-9_-]+|surrogate|reference",
    set=r"iter_\d+|train|validation|(nn|rf)_round\d+|round_\d+",
    k=r"\d+",
    r=r"\d+",
    j=r"\d+",
    run=r"\d+",
    model=r"nn|rf",


def stable_seed(*keys):
    """A seed derived from the master seed and a stage key, stable across Python runs."""
    text = "/".join(str(key) for key in keys)
    return (config["seed"] * 1_000_003 + zlib.crc32(text.encode())) % (2**31 - 1)


def material_part(*parts):
    """The parts of the material file a rule depends on, as one string (a rule parameter).

    physics (density, collision time, PSD), target (measured AoR and the calibration-scale
    target derived from it), measurements (name, value, uncertainty of each), surrogate_ranges,
    ranges (of the wildcard's attempt), name.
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
        return json.dumps({part: values[part] for part in parts}, sort_keys=True)

    return param


def observable_targets(material):
    """[name, value, weight] of every calibrated observable when there are several (nothing for
    the heap alone, so a heap-only workflow's parameters stay as they were)."""
    if not DRUM_ON:
        return []
    obs = material.observables(OBS)
    return [
        [name, float(value), float(weight)]
        for name, value, weight in zip(obs.names, obs.values, obs.weights)
    ]


#: Extra options of gl-update and gl-candidates (none for the heap alone).
OBSERVABLE_OPTIONS = f" --observables {' '.join(OBS)}" if DRUM_ON else ""


def drum_target_option(wildcards):
    """validation-table's --drum-target of a heap + drum study (the measured drum AoR)."""
    if not DRUM_ON:
        return ""
    obs = MATERIALS[wildcards.material].observables(["drum_aor"])
    return f" --drum-target {float(obs.values[0])}"


def calibration_target(wildcards):
    """Target AoR at the calibration scale: the measured one, shifted by the scale-law prior
    when the answer is for another (reference) scale."""
    measured = MATERIALS[wildcards.material].measured_aor
    if not REF["enabled"]:
        return measured
    return round(
        prior_calibration_target(
            measured, HEAP["size_factor"], HEAP["reference_scale"], REF["scale_slope"]
        ),
        6,
    )


def study_dir(wildcards):
    return f"results/{wildcards.material}/{wildcards.study}"


def sample_file(wildcards):
    """Iteration k > 0 of GrainLearning draws its samples in the update of iteration k-1."""
    base = f"{study_dir(wildcards)}/samples"
    if wildcards.set.startswith("iter_"):
        k = int(wildcards.set.removeprefix("iter_"))
        if k > 0:
            return f"{base}/iter_{k - 1}.next.csv"
    return f"{base}/{wildcards.set}.csv"


def set_size(wildcards):
    """Rows of a sample file, known from the config, so the fan-out needs no checkpoint."""
    if wildcards.set.startswith("iter_"):
        return GL["samples_per_iteration"]
    if wildcards.set == "train":
        return SUR["training_samples"]
    if wildcards.set == "validation":
        return GL["validation_candidates"] * GL["validation_replicates"]
    if wildcards.set.startswith("round_"):
        j = int(wildcards.set.removeprefix("round_"))
        return ref_round_size(wildcards.material, j) * REF["replicates"]
    return SUR["candidates"] * SUR["replicates"]


def drum_run_results(wildcards):
    """The drum runs of a sample file (heap + drum studies only), in run order."""
    if not DRUM_ON:
        return []
    return [
        f"{study_dir(wildcards)}/drum_runs/{wildcards.set}/run_{i}.json"
        for i in range(set_size(wildcards))
    ]


def run_results(wildcards):
    """The heap runs of a sample file in run order, then its drum runs (if any): the order
    `demcal aggregate` expects."""
    return [
        f"{study_dir(wildcards)}/runs/{wildcards.set}/run_{i}.json"
        for i in range(set_size(wildcards))
    ] + drum_run_results(wildcards)


def run_scale(wildcards):
    """Heap size factor of a study's runs: the reference scale for the reference reruns."""
    return (
        HEAP["reference_scale"]
        if wildcards.study == "reference"
        else HEAP["size_factor"]
    )


def heap_options(wildcards):
    """Every heap setting of the config as `demcal heap` options, at the study's scale (the
    threads come from the rule, so `--set-threads` reaches numba)."""
    from demcal.cli.heap import SETTINGS

    values = {**HEAP, "size_factor": run_scale(wildcards)}
    options = [
        f"{option} {values[key]}"
        for key, (option, _, _) in SETTINGS.items()
        if key != "threads"
    ]
    return " ".join([*options, ENGINE_TARGET])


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


def drum_options(wildcards):
    """Every drum setting of the config (drum section + drum schema defaults) as `demcal drum`
    options (the threads come from the rule)."""
    from demcal.cli.drum import SETTING_OPTIONS

    options = [
        f"{SETTING_OPTIONS[key]} {value}"
        for key, value in DRUM.items()
        if key in SETTING_OPTIONS and key != "threads"
    ]
    return " ".join([*options, ENGINE_TARGET])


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


# ---- GrainLearning ------------------------------------------------------------------------


def gl_dir(wildcards):
    return f"results/{wildcards.material}/gl_{wildcards.attempt}"


def gl_tables_upto(wildcards):
    return [
        f"{gl_dir(wildcards)}/tables/iter_{i}.csv" for i in range(int(wildcards.k) + 1)
    ]


def gl_previous_state(wildcards):
    k = int(wildcards.k)
    return [f"{gl_dir(wildcards)}/state/iter_{k - 1}.json"] if k > 0 else []


def gl_iterations_run(material, attempt):
    """Iterations actually run: up to the configured maximum, or until a state has converged
    once min_iterations have run. A converged state's next sample file is never run.
    gl_update is a checkpoint, so this unrolls one iteration at a time."""
    last = GL["iterations"] - 1
    for k in range(GL["iterations"]):
        state = checkpoints.gl_update.get(
            material=material, attempt=attempt, k=k
        ).output.state
        with open(state) as handle:
            converged = json.load(handle).get("converged")
        if converged and k + 1 >= GL["min_iterations"]:
            last = k
            break
    return list(range(last + 1))


def gl_states(wildcards):
    return [
        f"{gl_dir(wildcards)}/state/iter_{k}.json"
        for k in gl_iterations_run(wildcards.material, wildcards.attempt)
    ]


def gl_tables(wildcards):
    return [
        f"{gl_dir(wildcards)}/tables/iter_{k}.csv"
        for k in gl_iterations_run(wildcards.material, wildcards.attempt)
    ]


def gl_all_tables(material):
    """Every iteration table of every attempt of a material (the surrogates train on them)."""
    if not GL["enabled"]:
        return []
    return [
        f"results/{material}/gl_{a}/tables/iter_{k}.csv"
        for a in GL["attempts"]
        for k in gl_iterations_run(material, a)
    ]


def gl_validations(material):
    """The GrainLearning replicate validations of a material (one per attempt)."""
    if not GL["enabled"]:
        return []
    return [
        f"results/{material}/gl_{a}/validation/validation.json" for a in GL["attempts"]
    ]


# ---- surrogates ---------------------------------------------------------------------------


def sur_dir(wildcards):
    return f"results/{wildcards.material}/surrogate"


#: Where the drum models of a heap + drum study live: models/drum_aor/ (the heap's stay in
#: models/, so a heap-only run's paths are those it always had).
DRUM_MODEL_DIR = "drum_aor/"
#: The model rules' observable_dir wildcard: "" (the heap), or DRUM_MODEL_DIR with a drum.
OBSERVABLE_DIRS = f"({DRUM_MODEL_DIR})?" if DRUM_ON else "()"


def model_file(wildcards, observable_dir=""):
    """The model file of a surrogate kind and round, of the heap or (observable_dir
    DRUM_MODEL_DIR) of the drum."""
    extension = ".pt" if wildcards.model == "nn" else ".joblib"
    return (
        f"{sur_dir(wildcards)}/models/{observable_dir}{wildcards.model}_round{wildcards.r}"
        f"{extension}"
    )


def drum_model_files(wildcards):
    """The drum model the candidates of a heap + drum study also use (nothing otherwise)."""
    return [model_file(wildcards, DRUM_MODEL_DIR)] if DRUM_ON else []


def drum_candidate_options(wildcards, input):
    """`demcal candidates` options of the drum model and target (heap + drum studies)."""
    if not DRUM_ON:
        return ""
    target = float(MATERIALS[wildcards.material].observables(["drum_aor"]).values[0])
    return (
        f"--drum-model {input.drum_model[0]} --drum-target {target}"
        f" --drum-seed-noise {GL['drum_noise']}"
    )


def training_options(settings, wildcards):
    """train-nn / train-rf options of every setting; a drum model learns the drum AoR with the
    drum's seed noise."""
    if not wildcards.observable_dir:
        return settings.command_line(SUR)
    drum = settings.command_line({**SUR, "seed_noise": GL["drum_noise"]})
    return f"--observable drum_aor {drum}"


def sur_rounds():
    return range(SUR["active_learning_rounds"] + 1)


def sur_split_tables(wildcards):
    """Tables split into train / validation / test: the LHS set and the GrainLearning runs."""
    return [f"{sur_dir(wildcards)}/tables/train.csv"] + gl_all_tables(
        wildcards.material
    )


def sur_train_only_tables(wildcards):
    """Tables that always train (active learning): every replicate validation run before
    round r, of GrainLearning and of both surrogates."""
    m, r = wildcards.material, int(wildcards.r)
    attempts = GL["attempts"] if GL["enabled"] else []
    tables = [f"results/{m}/gl_{a}/tables/validation.csv" for a in attempts]
    tables += [
        f"{sur_dir(wildcards)}/tables/{model}_round{i}.csv"
        for i in range(r)
        for model in ("nn", "rf")
    ]
    return tables


def sur_validations(material):
    if not SUR["enabled"]:
        return []
    return [
        f"results/{material}/surrogate/validation/{model}_round{r}.json"
        for model in ("nn", "rf")
        for r in sur_rounds()
    ]


def sur_metrics(material):
    if not SUR["enabled"]:
        return []
    return [
        f"results/{material}/surrogate/models/{model}_round{r}.json"
        for model in ("nn", "rf")
        for r in sur_rounds()
    ]


def calibration_tables(material):
    """Every AoR table at the calibration scale of a material."""
    tables = []
    if GL["enabled"]:
        tables += gl_all_tables(material)
        tables += [
            f"results/{material}/gl_{a}/tables/validation.csv" for a in GL["attempts"]
        ]
    if SUR["enabled"]:
        tables += [f"results/{material}/surrogate/tables/train.csv"]
        tables += [
            f"results/{material}/surrogate/tables/{model}_round{r}.csv"
            for model in ("nn", "rf")
            for r in sur_rounds()
        ]
    return tables


# ---- reference scale ----------------------------------------------------------------------


def ref_dir(wildcards):
    return f"results/{wildcards.material}/reference"


def ref_previous(wildcards):
    return [f"{ref_dir(wildcards)}/round_{j}.json" for j in range(int(wildcards.j))]


def ref_round_size(material, j):
    """Combinations of reference round j (demcal.scale.round_size): later rounds rerun only
    what is still needed, read from round j - 1's file (a checkpoint)."""
    valid = 0
    if j > 0:
        path = checkpoints.reference_verdict.get(material=material, j=j - 1).output[0]
        valid = json.loads(Path(path).read_text())["valid_so_far"]
    return round_size(j, valid, REF["combinations"], REF["required"], REF["spare"])


def ref_rounds_run(material):
    """Rounds actually run: until one converged (enough combinations valid at the reference
    scale) or measured no offset, at most `reference.rounds`. reference_verdict is a
    checkpoint, so this unrolls one round at a time."""
    if not REF["enabled"]:
        return []
    for j in range(REF["rounds"]):
        path = checkpoints.reference_verdict.get(material=material, j=j).output[0]
        with open(path) as handle:
            verdict = json.load(handle)
        if verdict["converged"] or verdict["next_calibration_target"] is None:
            return list(range(j + 1))
    return list(range(REF["rounds"]))


def ref_rounds(material):
    return [
        f"results/{material}/reference/round_{j}.json" for j in ref_rounds_run(material)
    ]


# ---- reference-scale posterior -----------------------------------------------------------


def ref_tables(material):
    """The AoR tables of the reference rounds that ran (none without the reference stage)."""
    return [
        f"results/{material}/reference/tables/round_{j}.csv"
        for j in ref_rounds_run(material)
    ]


def posterior_outputs(material):
    """The posterior files the reports read (none when the posterior is disabled)."""
    if not POSTERIOR["enabled"]:
        return []
    return [f"results/{material}/posterior/posterior.json"]


def posterior_draws(material):
    if not POSTERIOR["enabled"]:
        return []
    return [f"results/{material}/posterior/draws.csv"]


# ---- report and targets -------------------------------------------------------------------


def report_inputs(wildcards):
    m = wildcards.material
    attempts = GL["attempts"] if GL["enabled"] else []
    return {
        "gl": [f"results/{m}/gl_{a}/summary.json" for a in attempts],
        "states": [
            f"results/{m}/gl_{a}/state/iter_{gl_iterations_run(m, a)[-1]}.json"
            for a in attempts
        ],
        "validations": gl_validations(m) + sur_validations(m),
        "metrics": sur_metrics(m),
        # the surrogates' own training set (the runs they reuse are read from the metrics)
        "training": [f"results/{m}/surrogate/tables/train.csv"] * SUR["enabled"],
        "references": ref_rounds(m),
        "posterior": posterior_outputs(m),
        "posterior_draws": posterior_draws(m),
    }


def final_outputs():
    outputs = []
    for m in config["materials"]:
        if GL["enabled"]:
            for a in GL["attempts"]:
                outputs += [
                    f"results/{m}/gl_{a}/summary.md",
                    f"results/{m}/gl_{a}/figures/parameters_vs_aor.png",
                ]
        if SUR["enabled"]:
            outputs += [f"results/{m}/surrogate/figures/candidates.png"]
        outputs += [
            f"results/{m}/report/comparison.md",
            f"results/{m}/calibrated.yaml",
        ]
    return outputs


def report_arguments(input, keys):
    """The report commands' options for the inputs `keys` of `report_inputs` (empty ones left
    out)."""
    options = {
        "gl": "--gl-summaries",
        "states": "--gl-states",
        "validations": "--validations",
        "metrics": "--surrogate-metrics",
        "training": "--training-tables",
        "references": "--references",
        "posterior": "--posterior",
        "posterior_draws": "--posterior-draws",
    }
    # before a checkpoint is resolved the named inputs do not exist yet
    given = {key: list(getattr(input, key, None) or []) for key in keys}
    return " ".join(
        f"{options[key]} {' '.join(given[key])}" for key in keys if given[key]
    )
