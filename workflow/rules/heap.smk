# One heap-test job per sample row: the static angle of repose of one parameter combination and
# packing seed (docs/heap_test.md), through the run cache.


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
