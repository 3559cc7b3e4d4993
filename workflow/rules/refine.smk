# Refinement waves and the posterior predictive check (docs/posterior.md). Wave k >= 1 runs
# points spread over the posterior of wave k - 1 once at the calibration scale (study refine)
# and a spread few of them once at the reference scale (study reference, set wave_<k>); the
# posterior is refitted on them (posterior.smk). Its check (a checkpoint) compares the runs with
# what that posterior predicted for them and ends the loop when it passes. The final posterior's
# random draws are then rerun at the reference scale with fresh seeds (set check).


rule refine_samples:
    input:
        unpack(previous_posterior),
    output:
        samples="results/{material}/refine/samples/wave_{k}.csv",
        predictions="results/{material}/refine/samples/wave_{k}.predictions.csv",
        reference_samples="results/{material}/reference/samples/wave_{k}.csv",
        reference_predictions="results/{material}/reference/samples/wave_{k}.predictions.csv",
    log:
        "results/{material}/logs/refine/samples_wave_{k}.log",
    conda:
        "../envs/demcal.yaml"
    params:
        seed=lambda w: stable_seed("refine", w.material, w.k),
        packing=lambda w: stable_seed("refine-packing", w.material, w.k),
        reference_packing=lambda w: stable_seed(
            "refine-reference-packing", w.material, w.k
        ),
        options=plan.options.refine_samples_options(config),
    shell:
        "demcal refine-samples --posterior {input.document} --draws {input.draws}"
        " {params.options} --seed {params.seed} --packing-seed {params.packing}"
        " --reference-packing-seed {params.reference_packing}"
        " --out-samples {output.samples} --out-predictions {output.predictions}"
        " --out-reference-samples {output.reference_samples}"
        " --out-reference-predictions {output.reference_predictions} > {log} 2>&1"


checkpoint refine_check:
    input:
        unpack(previous_posterior),
        predictions="results/{material}/refine/samples/wave_{k}.predictions.csv",
        table="results/{material}/refine/tables/wave_{k}.csv",
    output:
        "results/{material}/refine/wave_{k}.json",
    log:
        "results/{material}/logs/refine/check_wave_{k}.log",
    conda:
        "../envs/demcal.yaml"
    params:
        options=plan.options.posterior_check_options(config, "calibration"),
    shell:
        "demcal posterior-check --posterior {input.document} --predictions {input.predictions}"
        " --table {input.table} {params.options} --out {output} > {log} 2>&1"


rule check_samples:
    input:
        document="results/{material}/posterior/posterior.json",
        draws="results/{material}/posterior/draws.csv",
    output:
        samples="results/{material}/reference/samples/check.csv",
        predictions="results/{material}/reference/samples/check.predictions.csv",
    log:
        "results/{material}/logs/refine/check_samples.log",
    conda:
        "../envs/demcal.yaml"
    params:
        seed=lambda w: stable_seed("check", w.material),
        packing=lambda w: stable_seed("check-packing", w.material),
        options=plan.options.check_samples_options(config),
    shell:
        "demcal check-samples --posterior {input.document} --draws {input.draws}"
        " {params.options} --seed {params.seed} --packing-seed {params.packing}"
        " --out-samples {output.samples} --out-predictions {output.predictions} > {log} 2>&1"


rule predictive_check:
    input:
        unpack(predictive_check_inputs),
    output:
        "results/{material}/posterior/check.json",
    log:
        "results/{material}/logs/refine/predictive_check.log",
    conda:
        "../envs/demcal.yaml"
    params:
        runs=lambda w, input: plan.command_options(
            {
                "--predictions": getattr(input, "predictions", None),
                "--table": getattr(input, "table", None),
                "--wave-posteriors": getattr(input, "wave_posteriors", None),
                "--waves": getattr(input, "waves", None),
            }
        ),
        options=plan.options.posterior_check_options(config, "reference"),
    shell:
        "demcal posterior-check --posterior {input.document} {params.runs} {params.options}"
        " --out {output} > {log} 2>&1"
