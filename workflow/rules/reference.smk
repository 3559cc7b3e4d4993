# The answer at the reference scale: cheap-scale validated combinations rerun at
# heap.reference_scale with several seeds; the cheap-scale target is corrected by space mapping
# until enough of them hold there (docs/scale_transfer.md). One round = candidates -> reruns ->
# verdict (a checkpoint: the next round runs only when this one did not converge).


rule reference_candidates:
    input:
        validations=lambda w: gl_validations(w) + sur_validations(w),
        tables=calibration_tables,
        previous=ref_previous,
    output:
        candidates="results/{material}/reference/candidates/round_{j}.csv",
        samples="results/{material}/reference/samples/round_{j}.csv",
    log:
        "results/{material}/reference/logs/candidates/round_{j}.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("target", "surrogate_ranges"),
        previous=lambda w, input: plan.command_options({"--previous": input.previous}),
        packing_seed=lambda w: stable_seed("reference-packing", w.material, w.j),
        options=plan.options.reference_candidates_options(config),
    shell:
        "demcal reference-candidates --material {params.material} --round {wildcards.j}"
        " --validations {input.validations} --tables {input.tables}"
        " {params.previous} {params.options}"
        " --packing-seed {params.packing_seed} --out-candidates {output.candidates}"
        " --out-samples {output.samples} > {log} 2>&1"


checkpoint reference_verdict:
    input:
        candidates="results/{material}/reference/candidates/round_{j}.csv",
        table="results/{material}/reference/tables/round_{j}.csv",
        previous=ref_previous,
        calibration=calibration_tables,
    output:
        "results/{material}/reference/round_{j}.json",
    log:
        "results/{material}/reference/logs/round_{j}.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("target"),
        previous=lambda w, input: plan.command_options({"--previous": input.previous}),
        options=plan.options.reference_verdict_options(config),
    shell:
        "demcal reference-verdict --material {params.material} --round {wildcards.j}"
        " --candidates {input.candidates} --table {input.table} {params.previous}"
        " --calibration-tables {input.calibration} {params.options} --out {output}"
        " > {log} 2>&1"
