# One heap-test job per sample row, and one AoR table per sample file.


rule heap_run:
    input:
        samples=sample_file,
        material=material_file,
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
        heap=heap_options(),
        cache=lambda w: f"results/{w.material}/run_cache",
    shell:
        "demcal heap --material {input.material} --samples {input.samples} --run {wildcards.run}"
        " {params.heap} --cache-dir {params.cache} --out {output} 2> {log}"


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
        " --out {output} 2> {log}"
