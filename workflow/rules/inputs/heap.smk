# Input functions and parameters of the run rules (workflow/rules/heap.smk): the heap and
# drum options of a study and what their numbers depend on (rerun triggers).
import json

from demcal.fingerprint import drum_engine_hash, engine_hash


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
