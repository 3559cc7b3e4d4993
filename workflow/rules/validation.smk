# Replicate validation: the table of a set of candidates (GrainLearning's or a surrogate
# round's), each rerun with new seeds, against the target.


rule validation_table:
    input:
        candidates="results/{material}/{study}/candidates/{set}.csv",
        table="results/{material}/{study}/tables/{set}.csv",
    output:
        csv="results/{material}/{study}/validation/{set}.csv",
        json="results/{material}/{study}/validation/{set}.json",
    log:
        "results/{material}/{study}/logs/validation/{set}.log",
    wildcard_constraints:
        set=r"validation|(nn|rf)_round\d+",
    conda:
        "../envs/demcal.yaml"
    params:
        target=calibration_target,
        method=lambda w: (
            "grainlearning" if w.study.startswith("gl_") else w.set.split("_")[0]
        ),
        # the round of a surrogate set; a heap + drum study's drum target
        round=lambda w: plan.options.validation_options(w.set, drum_target(w)),
        scale=HEAP["size_factor"],
        tolerance=GL["tolerance"],
    shell:
        "demcal validation-table --candidates {input.candidates} --table {input.table}"
        " --target {params.target} --tolerance {params.tolerance} --method {params.method}"
        " --study {wildcards.study} {params.round} --scale {params.scale}"
        " --out-csv {output.csv} --out-json {output.json} > {log} 2>&1"
