# One drum-test job per sample row of a heap + drum study (observables lists drum_aor): the
# dynamic angle of repose with the same parameters and packing seed as the row's heap run
# (docs/drum_test.md). The design stage reuses this rule for its candidate drums (design.smk).


rule drum_run:
    input:
        samples=sample_file,
    output:
        "results/{material}/{study}/drum_runs/{set}/run_{run}.json",
    log:
        "results/{material}/{study}/logs/drum_runs/{set}/run_{run}.log",
    conda:
        "../envs/demcal.yaml"
    threads: DRUM["threads"]
    resources:
        runtime=lambda wildcards, attempt: int(DRUM["max_wall_time"] / 60 * attempt) + 5,
    params:
        material=material_file,
        # a rerun trigger: the run's physics, drum settings and engine source
        physics=drum_physics,
        drum=plan.options.drum_options(config, DRUM_SETTINGS),
        cache=lambda w: f"results/{w.material}/run_cache",
    shell:
        "demcal drum --material {params.material} --samples {input.samples} --run {wildcards.run}"
        " {params.drum} --threads {threads} --cache-dir {params.cache} --out {output}"
        " > {log} 2>&1"
