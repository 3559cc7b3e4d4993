# Config validation, wildcard constraints, seeds and every input function of the workflow.
import json
import zlib
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from demcal.errors import ConfigError
from demcal.materials import load_material

SCHEMA = Path(workflow.basedir) / "workflow" / "schemas" / "config.schema.yaml"


def _coerce_strings(values, schema):
    """`--config key='{a: 1}'` gives nested values as strings (Snakemake parses them with
    YAML's BaseLoader): convert those the schema types as numbers or booleans."""
    for key, value in values.items():
        spec = schema.get("properties", {}).get(key, {})
        if isinstance(value, dict):
            _coerce_strings(value, spec)
        elif isinstance(value, str) and spec.get("type") in (
            "number",
            "integer",
            "boolean",
        ):
            import yaml

            try:
                values[key] = yaml.safe_load(value)
            except yaml.YAMLError:
                pass


def _validate_config():
    """Validate (and fill defaults) with the schema; report the first problem as one line
    naming the config files, the key, the value and what is allowed."""
    import yaml

    _coerce_strings(config, yaml.safe_load(SCHEMA.read_text()))
    try:
        validate(config, str(SCHEMA))
    except WorkflowError:
        import jsonschema

        schema = yaml.safe_load(SCHEMA.read_text())
        error = jsonschema.exceptions.best_match(
            jsonschema.Draft202012Validator(schema).iter_errors(config)
        )
        if error is None:
            raise
        path = [str(part) for part in error.absolute_path]
        value = error.instance
        files = ", ".join(str(f) for f in workflow.configfiles) or "--config"
        if error.validator == "additionalProperties":
            extra = sorted(
                set(error.instance) - set(error.schema.get("properties", {}))
            )
            path, value = path + extra[:1], error.instance[extra[0]]
            known = ", ".join(error.schema.get("properties", {}))
            allowed = f"a known key ({known}); see config/README.md"
        else:
            allowed = f"{error.validator} {error.validator_value!r} ({error.message})"
        key = ".".join(path) or "(top level)"
        raise ValueError(str(ConfigError(files, key, value, allowed))) from None


_validate_config()

HEAP = config["heap"]
GL = config["grainlearning"]
SUR = config["surrogate"]
REPORT_DIR = "workflow/report"


def _load_materials():
    """Load every material file once so a bad file stops the run before any job."""
    materials = {}
    for name in config["materials"]:
        path = Path(config["material_dir"]) / f"{name}.yaml"
        if not path.is_file():
            raise ValueError(
                f"config key 'materials' names '{name}', but {path} does not exist; "
                f"allowed: the name of a file <name>.yaml in material_dir '{config['material_dir']}'"
            )
        try:
            material = load_material(path)
        except ConfigError as exc:
            raise ValueError(str(exc)) from None
        for attempt in GL["attempts"] if GL["enabled"] else []:
            if attempt not in material.attempts:
                raise ValueError(
                    f"config key 'grainlearning.attempts' names '{attempt}', which {path} "
                    f"does not define; allowed: {', '.join(sorted(material.attempts))}"
                )
        materials[name] = material
    return materials


MATERIALS = _load_materials()


wildcard_constraints:
    material=r"[A-Za-z0-9_-]+",
    attempt=r"[A-Za-z0-9_-]+",
    study=r"gl_[A-Za-z0-9_-]+|surrogate",
    set=r"iter_\d+|train|(nn|rf)_round\d+",
    k=r"\d+",
    r=r"\d+",
    run=r"\d+",
    model=r"nn|rf",


def stable_seed(*keys):
    """A seed derived from the master seed and a stage key, stable across Python runs."""
    text = "/".join(str(key) for key in keys)
    return (config["seed"] * 1_000_003 + zlib.crc32(text.encode())) % (2**31 - 1)


def material_file(wildcards):
    return str(Path(config["material_dir"]) / f"{wildcards.material}.yaml")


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
    return SUR["candidates"] * SUR["replicates"]


def run_results(wildcards):
    return [
        f"{study_dir(wildcards)}/runs/{wildcards.set}/run_{i}.json"
        for i in range(set_size(wildcards))
    ]


def heap_options():
    """The heap settings of the config as `demcal heap` options."""
    return (
        f"--size-factor {HEAP['size_factor']} --dt-fraction {HEAP['dt_fraction']} "
        f"--check-interval {HEAP['check_interval']} "
        f"--measure-window {HEAP['measure_window']} "
        f"--max-sim-time {HEAP['max_sim_time']} --max-wall-time {HEAP['max_wall_time']} "
        f"--rest-criterion {HEAP['rest_criterion']} --threads {HEAP['threads']}"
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


def gl_iterations_run(wildcards):
    """Iterations actually run: up to the configured maximum, or until a state has converged
    (sigma < sigma_tol) once min_iterations have run. A converged state's next sample file is
    never run. gl_update is a checkpoint, so this unrolls one iteration at a time."""
    last = GL["iterations"] - 1
    for k in range(GL["iterations"]):
        state = checkpoints.gl_update.get(
            material=wildcards.material, attempt=wildcards.attempt, k=k
        ).output.state
        with open(state) as handle:
            converged = json.load(handle).get("converged")
        if converged and k + 1 >= GL["min_iterations"]:
            last = k
            break
    return list(range(last + 1))


def gl_states(wildcards):
    return [
        f"{gl_dir(wildcards)}/state/iter_{k}.json" for k in gl_iterations_run(wildcards)
    ]


def gl_tables(wildcards):
    return [
        f"{gl_dir(wildcards)}/tables/iter_{k}.csv" for k in gl_iterations_run(wildcards)
    ]


# ---- surrogates ---------------------------------------------------------------------------


def sur_dir(wildcards):
    return f"results/{wildcards.material}/surrogate"


def sur_training_tables(wildcards):
    """Round r trains on the training set plus this model's validation runs of rounds < r."""
    tables = [f"{sur_dir(wildcards)}/tables/train.csv"]
    tables += [
        f"{sur_dir(wildcards)}/tables/{wildcards.model}_round{i}.csv"
        for i in range(int(wildcards.r))
    ]
    return tables


def sur_previous_validation_tables(wildcards):
    return sur_training_tables(wildcards)[1:]


def sur_rounds():
    return range(SUR["active_learning_rounds"] + 1)


def comparison_inputs(wildcards):
    m = wildcards.material
    inputs = {"gl": [], "metrics": [], "validations": [], "tables": []}
    if GL["enabled"]:
        inputs["gl"] = [f"results/{m}/gl_{a}/summary.json" for a in GL["attempts"]]
    if SUR["enabled"]:
        rounds = list(sur_rounds())
        inputs["metrics"] = [
            f"results/{m}/surrogate/models/{model}_round{r}.json"
            for model in ("nn", "rf")
            for r in rounds
        ]
        inputs["validations"] = [
            f"results/{m}/surrogate/validation/{model}_round{r}.json"
            for model in ("nn", "rf")
            for r in rounds
        ]
        inputs["tables"] = [f"results/{m}/surrogate/tables/train.csv"] + [
            f"results/{m}/surrogate/tables/{model}_round{r}.csv"
            for model in ("nn", "rf")
            for r in rounds
        ]
    return inputs


# ---- targets ------------------------------------------------------------------------------


def final_outputs():
    outputs = []
    for m in config["materials"]:
        if GL["enabled"]:
            for a in GL["attempts"]:
                outputs += [
                    f"results/{m}/gl_{a}/summary.json",
                    f"results/{m}/gl_{a}/summary.md",
                    f"results/{m}/gl_{a}/figures/parameters_vs_aor.png",
                ]
        if SUR["enabled"]:
            outputs += [f"results/{m}/surrogate/figures/candidates.png"]
        outputs += [f"results/{m}/report/comparison.md"]
    return outputs
