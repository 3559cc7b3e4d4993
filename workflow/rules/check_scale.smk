# The direct check at a large scale (opt-in: check_scale.enabled): the reference stage's best
# combinations, the recommended one first, rerun in a heap of check_scale.size_factor with new
# seeds (docs/scale_transfer.md, "Direct check at a large scale"). Its runs are the study
# `large`, set `direct`, of the heap_run and aggregate rules; calibrated.yaml reports them.


rule check_scale_samples:
    input:
        references=ref_round_files,
    output:
        "results/{material}/large/samples/direct.csv",
    log:
        "results/{material}/large/logs/samples.log",
    conda:
        "../envs/demcal.yaml"
    params:
        packing_seed=lambda w: stable_seed("check-scale-packing", w.material),
        options=plan.options.check_scale_options(config),
    shell:
        "demcal check-scale-samples --references {input.references} {params.options}"
        " --packing-seed {params.packing_seed} --out {output} > {log} 2>&1"
