# GrainLearning-style iterative Bayesian calibration: one update per iteration, then a
# replicate validation of the K best distinct combinations it found.


rule gl_initial_samples:
    output:
        "results/{material}/gl_{attempt}/samples/iter_0.csv",
    log:
        "results/{material}/gl_{attempt}/logs/samples/iter_0.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("ranges", "priors"),
        seed=lambda w: stable_seed("gl-sampler", w.material, w.attempt),
        packing_seed=lambda w: stable_seed("gl-packing", w.material, w.attempt, 0),
        method=GL["sampler"],
        n=GL["samples_per_iteration"],
    shell:
        "demcal sample --material {params.material} --attempt {wildcards.attempt}"
        " --method {params.method} --n {params.n} --seed {params.seed}"
        " --packing-seed {params.packing_seed} --out {output} > {log} 2>&1"


checkpoint gl_update:
    input:
        tables=gl_tables_upto,
        previous=gl_previous_state,
    output:
        state="results/{material}/gl_{attempt}/state/iter_{k}.json",
        samples="results/{material}/gl_{attempt}/samples/iter_{k}.next.csv",
    log:
        "results/{material}/gl_{attempt}/logs/state/iter_{k}.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("ranges", "target", "priors"),
        target=calibration_target,
        previous=lambda w, input: plan.command_options(
            {"--previous-state": input.previous}
        ),
        seed=lambda w: stable_seed("gl-mixture", w.material, w.attempt, w.k),
        packing_seed=lambda w: stable_seed(
            "gl-packing", w.material, w.attempt, int(w.k) + 1
        ),
        options=plan.options.gl_update_options(config),
    shell:
        "demcal gl-update --material {params.material} --attempt {wildcards.attempt}"
        " --iteration {wildcards.k} --tables {input.tables} {params.previous}"
        " --target {params.target}"
        " {params.options} --seed {params.seed} --packing-seed {params.packing_seed}"
        " --out-state {output.state} --out-samples {output.samples} > {log} 2>&1"


rule gl_summary:
    input:
        states=gl_states,
        tables=gl_tables,
    output:
        json="results/{material}/gl_{attempt}/summary.json",
        md=report(
            "results/{material}/gl_{attempt}/summary.md",
            category="GrainLearning",
            subcategory="{material} {attempt}",
            labels={"figure": "summary"},
        ),
    log:
        "results/{material}/gl_{attempt}/logs/summary.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("ranges", "target"),
        target=calibration_target,
        tolerance=GL["tolerance"],
        min_distance=SUR["min_distance"],
    shell:
        "demcal gl-summary --material {params.material} --attempt {wildcards.attempt}"
        " --states {input.states} --tables {input.tables} --target {params.target}"
        " --tolerance {params.tolerance} --min-distance {params.min_distance}"
        " --out-json {output.json} --out-md {output.md} > {log} 2>&1"


rule gl_candidates:
    input:
        tables=gl_tables,
    output:
        candidates="results/{material}/gl_{attempt}/candidates/validation.csv",
        samples="results/{material}/gl_{attempt}/samples/validation.csv",
        json="results/{material}/gl_{attempt}/candidates/validation.json",
    log:
        "results/{material}/gl_{attempt}/logs/candidates/validation.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("ranges", "target", "surrogate_ranges"),
        target=calibration_target,
        packing_seed=lambda w: stable_seed(
            "gl-validation-packing", w.material, w.attempt
        ),
        options=plan.options.gl_candidates_options(config),
    shell:
        "demcal gl-candidates --material {params.material} --attempt {wildcards.attempt}"
        " --tables {input.tables} --target {params.target} {params.options}"
        " --packing-seed {params.packing_seed} --out-candidates {output.candidates}"
        " --out-samples {output.samples} --out-json {output.json} > {log} 2>&1"


rule gl_plot:
    input:
        states=gl_states,
        tables=gl_tables,
    output:
        parameters=report(
            "results/{material}/gl_{attempt}/figures/parameters_vs_aor.png",
            caption="../report/gl_parameters.rst",
            category="GrainLearning",
            subcategory="{material} {attempt}",
            labels={"figure": "parameters vs AoR"},
        ),
        sigma=report(
            "results/{material}/gl_{attempt}/figures/sigma_ess.png",
            caption="../report/gl_sigma.rst",
            category="GrainLearning",
            subcategory="{material} {attempt}",
            labels={"figure": "sigma and ESS"},
        ),
        posterior=report(
            "results/{material}/gl_{attempt}/figures/posterior.png",
            caption="../report/gl_posterior.rst",
            category="GrainLearning",
            subcategory="{material} {attempt}",
            labels={"figure": "posterior"},
        ),
    log:
        "results/{material}/gl_{attempt}/logs/figures.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("ranges", "target"),
        target=calibration_target,
        out_dir=lambda w: f"{targets.gl_dir(w.material, w.attempt)}/figures",
    shell:
        "demcal gl-plot --material {params.material} --attempt {wildcards.attempt}"
        " --states {input.states} --tables {input.tables}"
        " --out-dir {params.out_dir} > {log} 2>&1"
