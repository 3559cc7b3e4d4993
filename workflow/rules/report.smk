# The answer per material (calibrated.yaml) and the method comparison.


rule calibrated:
    input:
        unpack(report_inputs),
    output:
        yaml="results/{material}/calibrated.yaml",
        md=report(
            "results/{material}/calibrated.md",
            caption="../report/calibrated.rst",
            category="Answer",
            subcategory="{material}",
            labels={"table": "calibrated parameters"},
        ),
        figure=report(
            "results/{material}/figures/corner.png",
            caption="../report/corner.rst",
            category="Answer",
            subcategory="{material}",
            labels={"figure": "posterior and validated combinations"},
        ),
    log:
        "results/{material}/logs/report/calibrated.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("target", "name", "priors"),
        contact_law=HEAP["contact_law"],
        adhesion_mass=HEAP["adhesion_mass"],
        dt_fraction=HEAP["dt_fraction"],
        args=lambda w, input: plan.options.calibrated_options(config, input),
    shell:
        "demcal calibrated --material {params.material} {params.args}"
        " --contact-law {params.contact_law} --adhesion-mass {params.adhesion_mass}"
        " --dt-fraction {params.dt_fraction}"
        " --out-yaml {output.yaml} --out-md {output.md} --out-figure {output.figure}"
        " > {log} 2>&1"


rule compare:
    input:
        unpack(report_inputs),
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
        material=material_file,
        depends=material_part("target", "name"),
        args=lambda w, input: plan.options.report_options(
            input, ("gl", "validations", "metrics", "training", "references")
        ),
        out_dir=lambda w: f"results/{w.material}/report",
    shell:
        "demcal compare --material {params.material} {params.args}"
        " --out-dir {params.out_dir} > {log} 2>&1"
