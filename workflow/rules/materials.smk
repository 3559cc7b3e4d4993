# Material parts, targets and seeds: what of a material file each rule depends on.
#
# Material files are read by the jobs but are NOT declared as inputs: each rule instead carries,
# as a parameter, exactly the part of the material file it depends on (physics, target, ranges;
# `material_part`). Snakemake reruns a job when its parameters change, so editing a material
# file's description reruns nothing and editing its measured AoR reruns only what uses the
# target, never a heap run whose physics, parameters and seed are unchanged.
import json
import zlib
from pathlib import Path

from demcal.scale import prior_calibration_target


def material_file(wildcards):
    return str(Path(config["material_dir"]) / f"{wildcards.material}.yaml")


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
