# Input functions and options of the design stage (workflow/rules/design.smk), its config check
# (it needs the surrogates' training design and the posterior) and the report it hands to
# calibrated.md.
from demcal.design.stage import candidate_name

DESIGN = config["design"]
#: candidate name (drum_fr0.06) -> its Froude number
DESIGN_CANDIDATES = {candidate_name(f): f for f in DESIGN["candidates"]}

if DESIGN["enabled"]:
    for _key, _on in (
        ("surrogate.enabled", SUR["enabled"]),
        ("posterior.enabled", POSTERIOR["enabled"]),
    ):
        if not _on:
            fail(
                ConfigError(
                    _config_source(["design", "enabled"]),
                    "design.enabled",
                    True,
                    f"false while {_key} is false (the candidates run on the surrogates' "
                    "training design and are judged against the posterior)",
                )
            )


def design_outputs(material):
    """The design report a material's calibrated.md reads (none unless design.enabled)."""
    if not DESIGN["enabled"]:
        return []
    return [f"results/{material}/design.yaml"]


def design_drum_options(wildcards):
    """Every drum setting of the config as `demcal drum` options, the candidate's Froude
    number in place of drum.froude (so the run cache keys it)."""
    from demcal.cli.drum import SETTING_OPTIONS

    values = {**DRUM, "froude": DESIGN_CANDIDATES[wildcards.candidate]}
    return setting_options(values, SETTING_OPTIONS)


def design_drum_runs(wildcards):
    """Every candidate's drum runs of the training design, in candidate then run order."""
    return [
        f"results/{wildcards.material}/design/{name}/runs/run_{i}.json"
        for name in DESIGN_CANDIDATES
        for i in range(SUR["training_samples"])
    ]
