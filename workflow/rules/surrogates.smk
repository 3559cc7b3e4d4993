# Surrogate calibration: training set -> NN and RF (trained on every calibration-scale run of
# the material) -> grid candidates -> replicate validation, repeated for the active-learning
# rounds. A heap + drum study trains one model of each kind per observable (the drum's in
# models/drum_aor/) and its candidates must meet both targets.


rule surrogate_training_samples:
    output:
        "results/{material}/surrogate/samples/train.csv",
    log:
        "results/{material}/surrogate/logs/samples/train.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("surrogate_ranges", "fixed"),
        seed=lambda w: stable_seed("surrogate-sampler", w.material),
        packing_seed=lambda w: stable_seed("surrogate-packing", w.material),
        method=SUR["sampler"],
        n=SUR["training_samples"],
    shell:
        "demcal sample --material {params.material} --surrogate-ranges"
        " --method {params.method} --n {params.n} --seed {params.seed}"
        " --packing-seed {params.packing_seed} --out {output} > {log} 2>&1"


rule train_nn:
    input:
        # two inputs: the LHS table is planned even while the GrainLearning checkpoint is
        # incomplete (a dry run after a density edit shows the training runs)
        lhs="results/{material}/surrogate/tables/train.csv",
        gl=gl_all_tables,
        train_only=sur_train_only_tables,
    output:
        model="results/{material}/surrogate/models/{observable_dir}{model}_round{r}.pt",
        metrics="results/{material}/surrogate/models/{observable_dir}{model}_round{r}.json",
    log:
        "results/{material}/surrogate/logs/models/{observable_dir}{model}_round{r}.log",
    wildcard_constraints:
        model="nn",
        observable_dir=targets.observable_dirs(config),
    conda:
        "../envs/demcal.yaml"
    threads: SUR["train_threads"]
    params:
        material=material_file,
        depends=material_part("surrogate_ranges"),
        train_only=lambda w, input: plan.command_options(
            {"--train-only-tables": input.train_only}
        ),
        seed=lambda w: stable_seed("nn", w.material, w.r),
        options=lambda w: plan.options.surrogate_options(
            config, NNSettings.schema_keys(), drum=bool(w.observable_dir)
        ),
    shell:
        "demcal train-nn --material {params.material} --tables {input.lhs} {input.gl}"
        " {params.train_only} {params.options} --seed {params.seed} --threads {threads}"
        " --out-model {output.model} --out-metrics {output.metrics} > {log} 2>&1"


rule train_rf:
    input:
        # two inputs: the LHS table is planned even while the GrainLearning checkpoint is
        # incomplete (a dry run after a density edit shows the training runs)
        lhs="results/{material}/surrogate/tables/train.csv",
        gl=gl_all_tables,
        train_only=sur_train_only_tables,
    output:
        model="results/{material}/surrogate/models/{observable_dir}{model}_round{r}.joblib",
        metrics="results/{material}/surrogate/models/{observable_dir}{model}_round{r}.json",
    log:
        "results/{material}/surrogate/logs/models/{observable_dir}{model}_round{r}.log",
    wildcard_constraints:
        model="rf",
        observable_dir=targets.observable_dirs(config),
    conda:
        "../envs/demcal.yaml"
    threads: SUR["train_threads"]
    params:
        material=material_file,
        depends=material_part("surrogate_ranges"),
        train_only=lambda w, input: plan.command_options(
            {"--train-only-tables": input.train_only}
        ),
        seed=lambda w: stable_seed("rf", w.material, w.r),
        options=lambda w: plan.options.surrogate_options(
            config, RFSettings.schema_keys(), drum=bool(w.observable_dir)
        ),
    shell:
        "demcal train-rf --material {params.material} --tables {input.lhs} {input.gl}"
        " {params.train_only} {params.options} --seed {params.seed} --threads {threads}"
        " --out-model {output.model} --out-metrics {output.metrics} > {log} 2>&1"


rule candidates:
    input:
        model=model_file,
        drum_model=drum_model_files,
        exclude=sur_train_only_tables,
        failures=sur_failure_tables,
    output:
        candidates="results/{material}/surrogate/candidates/{model}_round{r}.csv",
        grid="results/{material}/surrogate/candidates/{model}_round{r}.json",
        samples="results/{material}/surrogate/samples/{model}_round{r}.csv",
    log:
        "results/{material}/surrogate/logs/candidates/{model}_round{r}.log",
    conda:
        "../envs/demcal.yaml"
    threads: SUR["train_threads"]
    params:
        material=material_file,
        depends=material_part("surrogate_ranges", "target", "priors"),
        target=calibration_target,
        exclude=lambda w, input: plan.command_options(
            {"--exclude-tables": input.exclude}
        ),
        packing_seed=lambda w: stable_seed(
            "validation-packing", w.material, w.model, w.r
        ),
        options=lambda w: plan.options.surrogate_options(
            config, CandidateSettings.schema_keys(kind=w.model)
        ),
        drum=lambda w, input: plan.options.drum_candidate_options(
            config, input.drum_model, drum_target(w)
        ),
    shell:
        "demcal candidates --material {params.material} --kind {wildcards.model}"
        " --model {input.model} --target {params.target}"
        " {params.options} {params.drum}"
        " {params.exclude} --failure-tables {input.failures}"
        " --packing-seed {params.packing_seed} --threads {threads}"
        " --out-candidates {output.candidates} --out-samples {output.samples}"
        " --out-json {output.grid} > {log} 2>&1"


rule surrogate_plot:
    input:
        metrics=sur_metrics,
        validations=sur_validations,
    output:
        parity_nn=report(
            "results/{material}/surrogate/figures/parity_nn.png",
            caption="../report/parity.rst",
            category="Surrogates",
            subcategory="{material}",
            labels={"figure": "NN parity"},
        ),
        parity_rf=report(
            "results/{material}/surrogate/figures/parity_rf.png",
            caption="../report/parity.rst",
            category="Surrogates",
            subcategory="{material}",
            labels={"figure": "RF parity"},
        ),
        candidates=report(
            "results/{material}/surrogate/figures/candidates.png",
            caption="../report/candidates.rst",
            category="Surrogates",
            subcategory="{material}",
            labels={"figure": "candidates vs DEM"},
        ),
    log:
        "results/{material}/surrogate/logs/figures.log",
    conda:
        "../envs/demcal.yaml"
    params:
        out_dir=lambda w: f"{targets.sur_dir(w.material)}/figures",
    shell:
        "demcal surrogate-plot --metrics {input.metrics} --validations {input.validations}"
        " --out-dir {params.out_dir} > {log} 2>&1"
