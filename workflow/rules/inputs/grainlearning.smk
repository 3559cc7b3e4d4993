# Input functions of the GrainLearning rules (workflow/rules/grainlearning.smk).
import json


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
