# Which measurement to make next (opt-in, design.enabled; docs/design.md): each candidate drum
# test (design.candidates: Froude numbers) runs once per row of the surrogates' training design,
# through the run cache, and `demcal design` estimates the posterior expected after adding its
# measurement. calibrated.md names the most informative candidate.


rule design_drum_run:
    input:
        samples="results/{material}/surrogate/samples/train.csv",
    output:
        "results/{material}/design/{candidate}/runs/run_{run}.json",
    log:
        "results/{material}/logs/design/{candidate}/run_{run}.log",
    wildcard_constraints:
        candidate=r"drum_fr[0-9.e-]+",
    conda:
        "../envs/demcal.yaml"
    threads: DRUM["threads"]
    resources:
        runtime=lambda wildcards, attempt: int(DRUM["max_wall_time"] / 60 * attempt) + 5,
    params:
        material=material_file,
        physics=drum_physics,
        drum=design_drum_options,
        cache=lambda w: f"results/{w.material}/run_cache",
    shell:
        "demcal drum --material {params.material} --samples {input.samples} --run {wildcards.run}"
        " {params.drum} --threads {threads} --cache-dir {params.cache} --out {output}"
        " > {log} 2>&1"


rule design:
    input:
        tables=lambda w: calibration_tables(w.material),
        references=lambda w: ref_tables(w.material),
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
        depends=material_part("measurements", "surrogate_ranges"),
        references=lambda w, input: (
            f"--reference-tables {' '.join(input.references)}"
            if input.references
            else ""
        ),
        # the posterior's seed: the design's current posterior is posterior.json's
        seed=lambda w: stable_seed("posterior", w.material),
        options=(
            f"--calibration-scale {HEAP['size_factor']}"
            f" --reference-scale {HEAP['reference_scale']}"
            f" --scale-slope {REF['scale_slope']}"
            f" --scale-slope-std {POSTERIOR['scale_slope_std']}"
            f" --points {POSTERIOR['points']}"
            f" --measurement-seeds {POSTERIOR['measurement_seeds']}"
            f" --observables {' '.join(OBS)}"
            f" --candidates {' '.join(str(f) for f in DESIGN['candidates'])}"
            f" --truths {DESIGN['truths']} --branches {DESIGN['branches']}"
            f" --separated-mass {DESIGN['separated_mass']}"
            + (
                ""
                if DESIGN["uncertainty"] is None
                else f" --uncertainty {DESIGN['uncertainty']}"
            )
        ),
    shell:
        "demcal design --material {params.material} --tables {input.tables}"
        " {params.references} --drum-runs {input.runs} {params.options} --seed {params.seed}"
        " --out-yaml {output.yaml} --out-md {output.md} --out-figure {output.figure}"
        " > {log} 2>&1"
