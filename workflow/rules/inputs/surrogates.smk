# Input functions and options of the surrogate rules (workflow/rules/surrogates.smk).
from demcal.surrogate.settings import CandidateSettings, NNSettings, RFSettings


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
