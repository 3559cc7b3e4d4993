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


def setting_options(values, option_of):
    """`demcal heap` / `demcal drum` options of test settings, in `option_of`'s order (the
    threads come from the rule, so `--set-threads` reaches numba). The default law `linear` is
    left out, so that the runs of a store made before the hertz law existed keep their rerun
    triggers (their option strings are unchanged)."""
    options = [
        f"{option} {values[key]}"
        for key, option in option_of.items()
        if key in values
        and key != "threads"
        and not (key == "contact_law" and values[key] == "linear")
    ]
    return " ".join([*options, ENGINE_TARGET])


def heap_options(wildcards):
    """Every heap setting of the config as `demcal heap` options, at the study's scale."""
    from demcal.cli.heap import SETTINGS

    values = {**HEAP, "size_factor": run_scale(wildcards)}
    return setting_options(values, {key: spec[0] for key, spec in SETTINGS.items()})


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
    options."""
    from demcal.cli.drum import SETTING_OPTIONS

    return setting_options(DRUM, SETTING_OPTIONS)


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
