"""How many: the sizes, rounds, iterations and seeds the workflow plans from its config.

Every function reads the validated config dict (the workflow's `config`, with the schema's
defaults filled in). What only a finished job knows (has a GrainLearning iteration converged,
how many reference combinations are valid so far) is passed in as a function, which is called
only when the answer depends on it, so the workflow's checkpoints are asked in the same order
as before.

>>> config = {"grainlearning": {"samples_per_iteration": 12}, "surrogate": {"training_samples": 64}}
>>> set_size(config, "iter_3"), set_size(config, "train")
(12, 64)
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Mapping


def drum_on(config: Mapping) -> bool:
    """Does every study run the drum beside the heap (observables lists drum_aor)?"""
    return "drum_aor" in config["observables"]


def attempts(config: Mapping) -> list[str]:
    """The GrainLearning attempts that run (none when GrainLearning is disabled)."""
    gl = config["grainlearning"]
    return list(gl["attempts"]) if gl["enabled"] else []


def stable_seed(config: Mapping, *keys: object) -> int:
    """A seed derived from the master seed and a stage key, stable across Python runs.

    >>> stable_seed({"seed": 0}, "posterior", "limestone") == zlib.crc32(b"posterior/limestone")
    True
    """
    text = "/".join(str(key) for key in keys)
    return (config["seed"] * 1_000_003 + zlib.crc32(text.encode())) % (2**31 - 1)


#: The study of the direct check at a large scale (config `check_scale`), and its one set.
LARGE_STUDY, LARGE_SET = "large", "direct"


def run_scale(config: Mapping, study: str) -> float:
    """Heap size factor of a study's runs: the reference scale for the reference reruns, the
    check scale for the direct check at a large scale.

    >>> config = {"heap": {"size_factor": 8, "reference_scale": 15},
    ...           "check_scale": {"size_factor": 30}}
    >>> [run_scale(config, s) for s in ("gl_default", "reference", "large")]
    [8, 15, 30]
    """
    heap = config["heap"]
    if study == LARGE_STUDY:
        return config["check_scale"]["size_factor"]
    return heap["reference_scale"] if study == "reference" else heap["size_factor"]


def reference_round_size(
    round_index: int, valid_so_far: int, combinations: int, required: int, spare: int
) -> int:
    """Combinations rerun in reference round j: `combinations` in round 0; later only as many as
    are still needed (`required` - `valid_so_far`) plus `spare`, at most `combinations`. A later
    round then costs the reference runs it needs, not a whole round's; never an empty round.

    >>> reference_round_size(0, 0, 4, 3, 1), reference_round_size(1, 2, 4, 3, 1)
    (4, 2)
    """
    if round_index == 0:
        return combinations
    return max(1, min(combinations, required - valid_so_far + spare))


def round_size(config: Mapping, j: int, valid_so_far: int) -> int:
    """`reference_round_size` with the `reference:` section of the config.

    >>> config = {"reference": {"combinations": 4, "required": 3, "spare": 1}}
    >>> round_size(config, 0, 0), round_size(config, 1, 2), round_size(config, 1, 3)
    (4, 2, 1)
    """
    ref = config["reference"]
    return reference_round_size(j, valid_so_far, ref["combinations"], ref["required"], ref["spare"])


def set_size(
    config: Mapping,
    set_name: str,
    valid_so_far: Callable[[int], int] | None = None,
    study: str | None = None,
) -> int:
    """Rows of sample file `set_name` (a `set` wildcard) of `study`, known from the config, so
    the fan-out of the runs needs no checkpoint. A reference round j > 0 reruns what round
    j - 1 left to do: `valid_so_far(j)` is the count of combinations valid after the rounds
    before j. A refinement wave's set is `wave_<k>` in the study `refine` (calibration scale)
    and in `reference` (its points rerun at the reference scale); `check` is the posterior
    predictive check's, `direct` the direct check's at a large scale.

    >>> config = {"posterior": {"wave_draws": 10, "wave_reference_draws": 3, "check_draws": 8}}
    >>> [set_size(config, s, study=t) for s, t in [("wave_1", "refine"),
    ...  ("wave_1", "reference"), ("check", "reference")]]
    [10, 3, 8]
    """
    gl, sur, post = config.get("grainlearning"), config.get("surrogate"), config.get("posterior")
    if set_name.startswith("wave_"):
        return post["wave_draws"] if study == "refine" else post["wave_reference_draws"]
    if set_name == "check":
        return post["check_draws"]
    if set_name == LARGE_SET:
        return config["check_scale"]["combinations"] * config["check_scale"]["replicates"]
    if set_name.startswith("iter_"):
        return gl["samples_per_iteration"]
    if set_name == "train":
        return sur["training_samples"]
    if set_name == "validation":
        return gl["validation_candidates"] * gl["validation_replicates"]
    if set_name.startswith("round_"):
        j = int(set_name.removeprefix("round_"))
        valid = 0 if j == 0 or valid_so_far is None else valid_so_far(j)
        return round_size(config, j, valid) * config["reference"]["replicates"]
    return sur["candidates"] * sur["replicates"]


def surrogate_rounds(config: Mapping) -> range:
    """The active-learning rounds of the surrogates (round 0 is the first training)."""
    return range(config["surrogate"]["active_learning_rounds"] + 1)


def iterations_run(config: Mapping, converged: Callable[[int], bool]) -> list[int]:
    """GrainLearning iterations actually run: up to `grainlearning.iterations`, or until the
    state of iteration k has converged (`converged(k)`) once `min_iterations` have run. A
    converged state's next sample file is never run.

    >>> config = {"grainlearning": {"iterations": 4, "min_iterations": 2}}
    >>> iterations_run(config, lambda k: True), iterations_run(config, lambda k: False)
    ([0, 1], [0, 1, 2, 3])
    """
    gl = config["grainlearning"]
    last = gl["iterations"] - 1
    for k in range(gl["iterations"]):
        if converged(k) and k + 1 >= gl["min_iterations"]:
            last = k
            break
    return list(range(last + 1))


def rounds_run(config: Mapping, verdict: Callable[[int], Mapping]) -> list[int]:
    """Reference rounds actually run (none without the reference stage): until one converged
    or measured no offset (`verdict(j)`: round j's verdict file), at most `reference.rounds`.

    >>> config = {"reference": {"enabled": True, "rounds": 2}}
    >>> rounds_run(config, lambda j: {"converged": True, "next_calibration_target": None})
    [0]
    """
    ref = config["reference"]
    if not ref["enabled"]:
        return []
    for j in range(ref["rounds"]):
        round_verdict = verdict(j)
        if round_verdict["converged"] or round_verdict["next_calibration_target"] is None:
            return list(range(j + 1))
    return list(range(ref["rounds"]))


def candidate_name(froude: float) -> str:
    """'drum_fr0.06': a design candidate's name in the documents and the workflow's paths."""
    return f"drum_fr{froude:g}"


def design_candidates(config: Mapping) -> dict[str, float]:
    """Design candidate name -> its Froude number (`design.candidates`), in config order."""
    return {candidate_name(froude): froude for froude in config["design"]["candidates"]}


def waves_run(
    config: Mapping, computed: Callable[[int], bool], passed: Callable[[int], bool]
) -> list[int]:
    """Refinement waves actually run, 1..posterior.waves: wave k runs when the posterior of
    wave k - 1 was computed (`computed(k - 1)`; wave 0's is the first posterior), and the loop
    ends after a wave whose runs passed the check (`passed(k)`).

    >>> config = {"posterior": {"enabled": True, "waves": 3}}
    >>> waves_run(config, lambda k: True, lambda k: k == 2)
    [1, 2]
    >>> waves_run(config, lambda k: False, None)
    []
    """
    posterior = config["posterior"]
    waves = []
    if not posterior["enabled"]:
        return waves
    for k in range(1, posterior["waves"] + 1):
        if not computed(k - 1):
            break
        waves.append(k)
        if passed(k):
            break
    return waves


def final_wave(waves: list[int]) -> int:
    """The wave whose posterior is the answer: the last one run (0, the first posterior, when
    none ran)."""
    return waves[-1] if waves else 0
