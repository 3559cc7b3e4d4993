# Which measurement to make next (opt-in, design.enabled; docs/design.md): each candidate drum
# test (design.candidates: Froude numbers) runs once per row of the surrogates' training design,
# through the run cache (drum.smk's drum rule, with the candidate's Froude number), and
# `demcal design` estimates the posterior expected after adding its measurement. calibrated.md
# names the most informative candidate.


use rule drum_run as design_drum_run with:
    input:
        samples="results/{material}/surrogate/samples/train.csv",
    output:
        "results/{material}/design/{candidate}/runs/run_{run}.json",
    log:
        "results/{material}/logs/design/{candidate}/run_{run}.log",
    wildcard_constraints:
        candidate=r"drum_fr[0-9.e-]+",
    params:
        drum=lambda w: plan.options.drum_options(
            config, DRUM_SETTINGS, plan.design_candidates(config)[w.candidate]
        ),


rule design:
    input:
        tables=final_calibration_tables,
        references=final_reference_tables,
        runs=design_drum_runs,
    output:
        yaml="results/{material}/design.yaml",
        md=report(
            "results/{material}/design.md",
            caption="../report/design.rst",
            category="Next measurement",
            subcategory="{material}",
            labels={"table": "expected posterior per candidate"},
        ),
        figure=report(
            "results/{material}/figures/design.png",
            caption="../report/design.rst",
            category="Next measurement",
            subcategory="{material}",
            labels={"figure": "expected interval widths"},
        ),
    log:
        "results/{material}/logs/design.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("measurements", "surrogate_ranges", "priors"),
        references=lambda w, input: plan.command_options(
            {"--reference-tables": input.references}
        ),
        # the posterior's seed: the design's current posterior is posterior.json's
        seed=lambda w: stable_seed("posterior", w.material),
        options=plan.options.design_options(config),
    shell:
        "demcal design --material {params.material} --tables {input.tables}"
        " {params.references} --drum-runs {input.runs} {params.options} --seed {params.seed}"
        " --out-yaml {output.yaml} --out-md {output.md} --out-figure {output.figure}"
        " > {log} 2>&1"
