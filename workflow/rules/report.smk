# The method comparison: DEM runs spent, failures, best error, validated combinations.


rule compare:
    input:
        unpack(comparison_inputs),
        material=material_file,
    output:
        csv="results/{material}/report/comparison.csv",
        md=report(
            "results/{material}/report/comparison.md",
            caption="../report/comparison.rst",
            category="Comparison",
            subcategory="{material}",
            labels={"table": "methods"},
        ),
        png=report(
            "results/{material}/report/comparison.png",
            caption="../report/comparison.rst",
            category="Comparison",
            subcategory="{material}",
            labels={"figure": "methods"},
        ),
    log:
        "results/{material}/logs/report/comparison.log",
    conda:
        "../envs/demcal.yaml"
    params:
        out_dir=lambda w: f"results/{w.material}/report",
        gl=lambda w, input: f"--gl-summaries {' '.join(input.gl)}" if input.gl else "",
        surrogate=lambda w, input: (
            f"--surrogate-metrics {' '.join(input.metrics)}"
            f" --validations {' '.join(input.validations)}"
            f" --training-tables {' '.join(input.tables)}"
            if input.metrics
            else ""
        ),
    shell:
        "demcal compare --material {input.material} {params.gl} {params.surrogate}"
        " --out-dir {params.out_dir} 2> {log}"
