"""Which files: the inputs of the workflow's rules and its final outputs, from the config.

Paths are relative to the workflow's working directory, `results/<material>/<study>/...`
(docs/architecture.md). Where the files depend on a checkpoint (the GrainLearning iterations
run, the reference rounds run) the caller passes the iterations or rounds, or a function that
gives them, which is called only when that stage is enabled.

>>> run_results({"observables": ["heap_aor", "drum_aor"]}, "limestone", "surrogate", "train", 1)
['results/limestone/surrogate/runs/train/run_0.json', \
'results/limestone/surrogate/drum_runs/train/run_0.json']
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

from demcal.plan.sizes import (
    LARGE_SET,
    LARGE_STUDY,
    attempts,
    design_candidates,
    drum_on,
    surrogate_rounds,
)

#: Where the drum models of a heap + drum study live: models/drum_aor/ (the heap's stay in
#: models/, so a heap-only study's paths are those it always had).
DRUM_MODEL_DIR = "drum_aor/"
#: Surrogate kinds, in the order of their files in every list.
MODELS = ("nn", "rf")

Iterations = Callable[[str], Iterable[int]]


def study_dir(material: str, study: str) -> str:
    return f"results/{material}/{study}"


def sample_file(material: str, study: str, set_name: str) -> str:
    """The sample file of a set; GrainLearning iteration k > 0 draws its samples in the update
    of iteration k - 1."""
    base = f"{study_dir(material, study)}/samples"
    if set_name.startswith("iter_"):
        k = int(set_name.removeprefix("iter_"))
        if k > 0:
            return f"{base}/iter_{k - 1}.next.csv"
    return f"{base}/{set_name}.csv"


def run_results(config: Mapping, material: str, study: str, set_name: str, size: int) -> list:
    """The heap runs of a sample file of `size` rows in run order, then its drum runs (heap +
    drum studies; the direct check at a large scale is of the heap alone): the order
    `demcal aggregate` expects."""
    base = study_dir(material, study)
    runs = [f"{base}/runs/{set_name}/run_{i}.json" for i in range(size)]
    if drum_on(config) and study != LARGE_STUDY:
        runs += [f"{base}/drum_runs/{set_name}/run_{i}.json" for i in range(size)]
    return runs


# GrainLearning


def gl_dir(material: str, attempt: str) -> str:
    return f"results/{material}/gl_{attempt}"


def gl_tables(material: str, attempt: str, iterations: Iterable[int]) -> list[str]:
    """The AoR tables of GrainLearning iterations `iterations`."""
    return [f"{gl_dir(material, attempt)}/tables/iter_{k}.csv" for k in iterations]


def gl_states(material: str, attempt: str, iterations: Iterable[int]) -> list[str]:
    return [f"{gl_dir(material, attempt)}/state/iter_{k}.json" for k in iterations]


def gl_previous_state(material: str, attempt: str, k: int) -> list[str]:
    """The filter state update k starts from (none for the first)."""
    return gl_states(material, attempt, [k - 1]) if k > 0 else []


def gl_all_tables(config: Mapping, material: str, iterations_of: Iterations) -> list[str]:
    """Every iteration table of every attempt of a material (the surrogates train on them)."""
    return [
        table
        for attempt in attempts(config)
        for table in gl_tables(material, attempt, iterations_of(attempt))
    ]


def gl_validations(config: Mapping, material: str) -> list[str]:
    """The GrainLearning replicate validations of a material (one per attempt)."""
    return [f"{gl_dir(material, a)}/validation/validation.json" for a in attempts(config)]


# Surrogates


def sur_dir(material: str) -> str:
    return f"results/{material}/surrogate"


def model_file(material: str, model: str, r: int | str, observable_dir: str = "") -> str:
    """The model file of a surrogate kind and round, of the heap or (observable_dir
    DRUM_MODEL_DIR) of the drum."""
    extension = ".pt" if model == "nn" else ".joblib"
    return f"{sur_dir(material)}/models/{observable_dir}{model}_round{r}{extension}"


def drum_model_files(config: Mapping, material: str, model: str, r: int | str) -> list[str]:
    """The drum model the candidates of a heap + drum study also use (nothing otherwise)."""
    return [model_file(material, model, r, DRUM_MODEL_DIR)] if drum_on(config) else []


def observable_dirs(config: Mapping) -> str:
    """The model rules' observable_dir wildcard: "" (the heap), or DRUM_MODEL_DIR with a drum."""
    return f"({DRUM_MODEL_DIR})?" if drum_on(config) else "()"


def sur_split_tables(config: Mapping, material: str, iterations_of: Iterations) -> list[str]:
    """Tables split into train / validation / test: the LHS set and the GrainLearning runs."""
    lhs = f"{sur_dir(material)}/tables/train.csv"
    return [lhs, *gl_all_tables(config, material, iterations_of)]


def sur_train_only_tables(config: Mapping, material: str, r: int) -> list[str]:
    """Tables that always train (active learning): every replicate validation run before
    round r, of GrainLearning and of both surrogates."""
    tables = [f"{gl_dir(material, a)}/tables/validation.csv" for a in attempts(config)]
    tables += [
        f"{sur_dir(material)}/tables/{model}_round{i}.csv" for i in range(r) for model in MODELS
    ]
    return tables


def _per_model_round(config: Mapping, path: str) -> list[str]:
    if not config["surrogate"]["enabled"]:
        return []
    return [path.format(model=m, r=r) for m in MODELS for r in surrogate_rounds(config)]


def sur_validations(config: Mapping, material: str) -> list[str]:
    return _per_model_round(config, f"{sur_dir(material)}/validation/{{model}}_round{{r}}.json")


def sur_metrics(config: Mapping, material: str) -> list[str]:
    return _per_model_round(config, f"{sur_dir(material)}/models/{{model}}_round{{r}}.json")


# Calibration-scale tables, reference rounds, posterior, design


def calibration_tables(config: Mapping, material: str, iterations_of: Iterations) -> list[str]:
    """Every AoR table at the calibration scale of a material."""
    tables = []
    if config["grainlearning"]["enabled"]:
        tables += gl_all_tables(config, material, iterations_of)
        tables += [f"{gl_dir(material, a)}/tables/validation.csv" for a in attempts(config)]
    if config["surrogate"]["enabled"]:
        tables += [f"{sur_dir(material)}/tables/train.csv"]
        tables += [
            f"{sur_dir(material)}/tables/{model}_round{r}.csv"
            for model in MODELS
            for r in surrogate_rounds(config)
        ]
    return tables


def ref_dir(material: str) -> str:
    return f"results/{material}/reference"


def ref_previous(material: str, j: int) -> list[str]:
    """The verdicts of the reference rounds before round j."""
    return ref_rounds(material, range(j))


def ref_rounds(material: str, rounds: Iterable[int]) -> list[str]:
    return [f"{ref_dir(material)}/round_{j}.json" for j in rounds]


def ref_tables(material: str, rounds: Iterable[int]) -> list[str]:
    """The AoR tables of reference rounds `rounds`."""
    return [f"{ref_dir(material)}/tables/round_{j}.csv" for j in rounds]


def posterior_wave(material: str, k: int | str) -> dict[str, str]:
    """The posterior document and draws fitted after refinement wave k (0: before any)."""
    base = f"results/{material}/posterior/wave_{k}"
    return {"document": f"{base}/posterior.json", "draws": f"{base}/draws.csv"}


def refine_dir(material: str) -> str:
    return f"results/{material}/refine"


def refine_tables(material: str, waves: Iterable[int]) -> list[str]:
    """The calibration-scale AoR tables of refinement waves `waves`."""
    return [f"{refine_dir(material)}/tables/wave_{k}.csv" for k in waves]


def refine_reference_tables(material: str, waves: Iterable[int]) -> list[str]:
    """The reference-scale AoR tables of refinement waves `waves`."""
    return [f"{ref_dir(material)}/tables/wave_{k}.csv" for k in waves]


def refine_checks(material: str, waves: Iterable[int]) -> list[str]:
    """The checks of refinement waves `waves` (each of the posterior before it)."""
    return [f"{refine_dir(material)}/wave_{k}.json" for k in waves]


def posterior_check(config: Mapping, material: str) -> list[str]:
    """The posterior predictive check calibrated.yaml reports (none without a posterior)."""
    if not config["posterior"]["enabled"]:
        return []
    return [f"results/{material}/posterior/check.json"]


def posterior_outputs(config: Mapping, material: str) -> list[str]:
    """The posterior files the reports read (none when the posterior is disabled)."""
    if not config["posterior"]["enabled"]:
        return []
    return [f"results/{material}/posterior/posterior.json"]


def posterior_draws(config: Mapping, material: str) -> list[str]:
    if not config["posterior"]["enabled"]:
        return []
    return [f"results/{material}/posterior/draws.csv"]


def design_outputs(config: Mapping, material: str) -> list[str]:
    """The design report a material's calibrated.md reads (none unless design.enabled)."""
    if not config["design"]["enabled"]:
        return []
    return [f"results/{material}/design.yaml"]


def design_drum_runs(config: Mapping, material: str) -> list[str]:
    """Every design candidate's drum runs of the surrogates' training design, in candidate then
    run order."""
    return [
        f"results/{material}/design/{name}/runs/run_{i}.json"
        for name in design_candidates(config)
        for i in range(config["surrogate"]["training_samples"])
    ]


# Reports and the workflow's targets


def report_inputs(
    config: Mapping,
    material: str,
    iterations_of: Iterations,
    rounds_of: Callable[[], Iterable[int]],
) -> dict[str, list[str]]:
    """The named inputs of the reports of a material (the rules calibrated and compare)."""
    sur_on = config["surrogate"]["enabled"]
    return {
        "gl": [f"{gl_dir(material, a)}/summary.json" for a in attempts(config)],
        "states": [
            gl_states(material, a, [list(iterations_of(a))[-1]])[0] for a in attempts(config)
        ],
        "validations": gl_validations(config, material) + sur_validations(config, material),
        "metrics": sur_metrics(config, material),
        # the surrogates' own training set (the runs they reuse are read from the metrics)
        "training": [f"{sur_dir(material)}/tables/train.csv"] * sur_on,
        "references": ref_rounds(material, rounds_of()),
        "posterior": posterior_outputs(config, material),
        "posterior_draws": posterior_draws(config, material),
        "posterior_check": posterior_check(config, material),
        "design": design_outputs(config, material),
        "check_table": check_scale_tables(config, material),
    }


def check_scale_tables(config: Mapping, material: str) -> list[str]:
    """The AoR table of the direct check at a large scale (none when it is off)."""
    if not config["check_scale"]["enabled"]:
        return []
    return [f"results/{material}/{LARGE_STUDY}/tables/{LARGE_SET}.csv"]


def final_outputs(config: Mapping) -> list[str]:
    """What `rule all` asks for: per material the GrainLearning summaries and figures, the
    surrogates' figure, the method comparison, the calibrated answer and the design report."""
    outputs = []
    for m in config["materials"]:
        for a in attempts(config):
            outputs += [
                f"{gl_dir(m, a)}/summary.md",
                f"{gl_dir(m, a)}/figures/parameters_vs_aor.png",
            ]
        if config["surrogate"]["enabled"]:
            outputs += [f"{sur_dir(m)}/figures/candidates.png"]
        outputs += [f"results/{m}/report/comparison.md", f"results/{m}/calibrated.yaml"]
        if config["design"]["enabled"]:
            outputs += [f"results/{m}/design.md"]
    return outputs
