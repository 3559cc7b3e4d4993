# One heap-test job per sample row (and, in a heap + drum study, one drum-test job per row with
# the same parameters and seed), and one AoR table per sample file.


rule heap_run:
    input:
        samples=sample_file,
    output:
        "results/{material}/{study}/runs/{set}/run_{run}.json",
    log:
        "results/{material}/{study}/logs/runs/{set}/run_{run}.log",
    conda:
        "../envs/demcal.yaml"
    threads: HEAP["threads"]
    resources:
        runtime=lambda wildcards, attempt: int(HEAP["max_wall_time"] / 60 * attempt) + 5,
    params:
        material=material_file,
        # a rerun trigger: the run's physics, heap settings and engine source
        physics=heap_physics,
        heap=heap_options,
        cache=lambda w: f"results/{w.material}/run_cache",
    shell:
        "demcal heap --material {params.material} --samples {input.samples} --run {wildcards.run}"
        " {params.heap} --threads {threads} --cache-dir {params.cache} --out {output}"
        " > {log} 2>&1"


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
        drum=drum_options,
        cache=lambda w: f"results/{w.material}/run_cache",
    shell:
        "demcal drum --material {params.material} --samples {input.samples} --run {wildcards.run}"
        " {params.drum} --threads {threads} --cache-dir {params.cache} --out {output}"
        " > {log} 2>&1"


rule aggregate:
    input:
        samples=sample_file,
        results=run_results,
    output:
        "results/{material}/{study}/tables/{set}.csv",
    log:
        "results/{material}/{study}/logs/tables/{set}.log",
    conda:
        "../envs/demcal.yaml"
    shell:
        "demcal aggregate --samples {input.samples} --results {input.results}"
        " --out {output} > {log} 2>&1"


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
        round=lambda w: (
            f"--round {w.set.split('round')[1]}" if "round" in w.set else ""
        )
        + drum_target_option(w),
        scale=HEAP["size_factor"],
        tolerance=GL["tolerance"],
    shell:
        "demcal validation-table --candidates {input.candidates} --table {input.table}"
        " --target {params.target} --tolerance {params.tolerance} --method {params.method}"
        " --study {wildcards.study} {params.round} --scale {params.scale}"
        " --out-csv {output.csv} --out-json {output.json} > {log} 2>&1"
