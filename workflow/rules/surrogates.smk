# Surrogate calibration: training set -> NN and RF -> grid candidates -> DEM validation,
# repeated for the active-learning rounds.


rule surrogate_training_samples:
    input:
        material=material_file,
    output:
        "results/{material}/surrogate/samples/train.csv",
    log:
        "results/{material}/surrogate/logs/samples/train.log",
    conda:
        "../envs/demcal.yaml"
    params:
        seed=lambda w: stable_seed("surrogate-sampler", w.material),
        packing_seed=lambda w: stable_seed("surrogate-packing", w.material),
        method=SUR["sampler"],
        n=SUR["training_samples"],
    shell:
        "demcal sample --material {input.material} --surrogate-ranges"
        " --method {params.method} --n {params.n} --seed {params.seed}"
        " --packing-seed {params.packing_seed} --out {output} 2> {log}"


rule train_nn:
    input:
        material=material_file,
        tables=sur_training_tables,
    output:
        model="results/{material}/surrogate/models/{model}_round{r}.pt",
        metrics="results/{material}/surrogate/models/{model}_round{r}.json",
    log:
        "results/{material}/surrogate/logs/models/{model}_round{r}.log",
    wildcard_constraints:
        model="nn",
    conda:
        "../envs/demcal.yaml"
    threads: SUR["train_threads"]
    params:
        seed=lambda w: stable_seed("nn", w.material, w.r),
        options=(
            f"--search-size {SUR['nn_search_size']} --epochs {SUR['nn_epochs']}"
            f" --batch-size {SUR['nn_batch_size']}"
        ),
    shell:
        "demcal train-nn --material {input.material} --tables {input.tables}"
        " {params.options} --seed {params.seed} --threads {threads}"
        " --out-model {output.model} --out-metrics {output.metrics} 2> {log}"


rule train_rf:
    input:
        material=material_file,
        tables=sur_training_tables,
    output:
        model="results/{material}/surrogate/models/{model}_round{r}.joblib",
        metrics="results/{material}/surrogate/models/{model}_round{r}.json",
    log:
        "results/{material}/surrogate/logs/models/{model}_round{r}.log",
    wildcard_constraints:
        model="rf",
    conda:
        "../envs/demcal.yaml"
    threads: SUR["train_threads"]
    params:
        seed=lambda w: stable_seed("rf", w.material, w.r),
        options=f"--n-trees {SUR['rf_trees']} --max-depth {SUR['rf_max_depth']}",
    shell:
        "demcal train-rf --material {input.material} --tables {input.tables}"
        " {params.options} --seed {params.seed} --threads {threads}"
        " --out-model {output.model} --out-metrics {output.metrics} 2> {log}"


rule candidates:
    input:
        material=material_file,
        model=lambda w: f"{sur_dir(w)}/models/{w.model}_round{w.r}"
        + (".pt" if w.model == "nn" else ".joblib"),
        exclude=sur_previous_validation_tables,
        failures=sur_training_tables,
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
        grid_points=lambda w: SUR[f"{w.model}_grid_points"],
        exclude=lambda w, input: (
            f"--exclude-tables {' '.join(input.exclude)}" if input.exclude else ""
        ),
        packing_seed=lambda w: stable_seed(
            "validation-packing", w.material, w.model, w.r
        ),
        options=(
            f"--k {SUR['candidates']} --tolerance-fraction {SUR['tolerance_fraction']}"
            f" --min-distance {SUR['min_distance']} --replicates {SUR['replicates']}"
        ),
    shell:
        "demcal candidates --material {input.material} --kind {wildcards.model}"
        " --model {input.model} --grid-points {params.grid_points} {params.options}"
        " {params.exclude} --failure-tables {input.failures}"
        " --packing-seed {params.packing_seed}"
        " --out-candidates {output.candidates} --out-samples {output.samples}"
        " --out-json {output.grid} 2> {log}"


rule validation_table:
    input:
        material=material_file,
        candidates="results/{material}/surrogate/candidates/{model}_round{r}.csv",
        table="results/{material}/surrogate/tables/{model}_round{r}.csv",
    output:
        csv="results/{material}/surrogate/validation/{model}_round{r}.csv",
        json="results/{material}/surrogate/validation/{model}_round{r}.json",
    log:
        "results/{material}/surrogate/logs/validation/{model}_round{r}.log",
    conda:
        "../envs/demcal.yaml"
    params:
        tolerance=SUR["validation_tolerance"],
    shell:
        "demcal validation-table --material {input.material}"
        " --candidates {input.candidates} --table {input.table}"
        " --tolerance {params.tolerance} --out-csv {output.csv} --out-json {output.json}"
        " 2> {log}"


rule surrogate_plot:
    input:
        metrics=lambda w: comparison_inputs(w)["metrics"],
        validations=lambda w: comparison_inputs(w)["validations"],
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
        out_dir=lambda w: f"{sur_dir(w)}/figures",
    shell:
        "demcal surrogate-plot --metrics {input.metrics} --validations {input.validations}"
        " --out-dir {params.out_dir} 2> {log}"
