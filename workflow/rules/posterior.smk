# The posterior of the parameters at the reference scale, from every run of the material: an
# emulator of the cheap-scale AoR, the scale-transfer offset learned from the reference reruns,
# and the error model of docs/posterior.md. It is fitted once before the refinement waves
# (wave 0) and again after each wave (refine.smk); the last one decides calibrated.yaml's
# intervals and verdicts and is copied to posterior/posterior.json.


checkpoint posterior:
    input:
        tables=wave_calibration_tables,
        references=wave_reference_tables,
    output:
        document="results/{material}/posterior/wave_{k}/posterior.json",
        draws="results/{material}/posterior/wave_{k}/draws.csv",
    log:
        "results/{material}/logs/posterior/wave_{k}.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("measurements", "surrogate_ranges"),
        references=lambda w, input: plan.command_options(
            {"--reference-tables": input.references}
        ),
        seed=lambda w: stable_seed("posterior", w.material),
        options=plan.options.posterior_options(config),
    shell:
        "demcal posterior --material {params.material} --tables {input.tables}"
        " {params.references} {params.options} --seed {params.seed}"
        " --out {output.document} --out-draws {output.draws} > {log} 2>&1"


rule posterior_final:
    input:
        unpack(final_posterior),
    output:
        document="results/{material}/posterior/posterior.json",
        draws="results/{material}/posterior/draws.csv",
    log:
        "results/{material}/logs/posterior/final.log",
    conda:
        "../envs/demcal.yaml"
    shell:
        "(cp {input.document} {output.document} && cp {input.draws} {output.draws}) > {log} 2>&1"
