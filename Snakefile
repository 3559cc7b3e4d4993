# demcal: calibrate DEM contact parameters against a measured static angle of repose.
# Stages: samples -> heap runs -> AoR tables -> GrainLearning / surrogates -> replicate
# validation -> reference-scale reruns -> posterior -> (opt-in) design of the next measurement
# -> calibrated answer and report.
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


# Validation first (it stops a bad config before anything else is read), then the material
# parts and the sample sets every rule uses, the input functions of each stage, the rules.
include: "workflow/rules/config.smk"
include: "workflow/rules/materials.smk"
include: "workflow/rules/common.smk"
include: "workflow/rules/inputs/heap.smk"
include: "workflow/rules/inputs/grainlearning.smk"
include: "workflow/rules/inputs/surrogates.smk"
include: "workflow/rules/inputs/reference.smk"
include: "workflow/rules/inputs/posterior.smk"
include: "workflow/rules/inputs/design.smk"
include: "workflow/rules/inputs/report.smk"
include: "workflow/rules/heap.smk"
include: "workflow/rules/grainlearning.smk"
include: "workflow/rules/surrogates.smk"
include: "workflow/rules/reference.smk"
include: "workflow/rules/posterior.smk"
include: "workflow/rules/design.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        final_outputs(),
