# One AoR table per sample file: its heap runs (and drum runs) in run order.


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
