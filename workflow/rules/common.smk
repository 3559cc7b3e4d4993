# What every study's rules share: the wildcards, and the sample files and run results of
# a sample set (the heap runs, then the drum runs of a heap + drum study).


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
