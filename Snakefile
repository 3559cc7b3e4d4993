# demcal: calibrate DEM contact parameters against a measured static angle of repose.
# Stages: samples -> heap (and drum) runs -> AoR tables -> GrainLearning / surrogates ->
# replicate validation -> reference-scale reruns -> posterior, refined by waves of runs where
# it lives, and its predictive check -> (opt-in) direct check at a large scale -> (opt-in)
# design of the next measurement -> calibrated answer and report. What each stage runs is computed from the config by demcal.plan;
# workflow/rules/common.smk validates the config and holds the input functions, and each
# stage's rules are in workflow/rules/<stage>.smk.
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/heap.smk"
include: "workflow/rules/drum.smk"
include: "workflow/rules/tables.smk"
include: "workflow/rules/grainlearning.smk"
include: "workflow/rules/surrogates.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/reference.smk"
include: "workflow/rules/posterior.smk"
include: "workflow/rules/refine.smk"
include: "workflow/rules/check_scale.smk"
include: "workflow/rules/design.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        final_outputs(),
