# Input functions of the reports (workflow/rules/report.smk) and the workflow's targets.


def report_inputs(wildcards):
    m = wildcards.material
    attempts = GL["attempts"] if GL["enabled"] else []
    return {
        "gl": [f"results/{m}/gl_{a}/summary.json" for a in attempts],
        "states": [
            f"results/{m}/gl_{a}/state/iter_{gl_iterations_run(m, a)[-1]}.json"
            for a in attempts
        ],
        "validations": gl_validations(m) + sur_validations(m),
        "metrics": sur_metrics(m),
        # the surrogates' own training set (the runs they reuse are read from the metrics)
        "training": [f"results/{m}/surrogate/tables/train.csv"] * SUR["enabled"],
        "references": ref_rounds(m),
        "posterior": posterior_outputs(m),
        "posterior_draws": posterior_draws(m),
        "design": design_outputs(m),
    }


def final_outputs():
    outputs = []
    for m in config["materials"]:
        if GL["enabled"]:
            for a in GL["attempts"]:
                outputs += [
                    f"results/{m}/gl_{a}/summary.md",
                    f"results/{m}/gl_{a}/figures/parameters_vs_aor.png",
                ]
        if SUR["enabled"]:
            outputs += [f"results/{m}/surrogate/figures/candidates.png"]
        outputs += [
            f"results/{m}/report/comparison.md",
            f"results/{m}/calibrated.yaml",
        ]
        if config["design"]["enabled"]:
            outputs += [f"results/{m}/design.md"]
    return outputs


def report_arguments(input, keys):
    """The report commands' options for the inputs `keys` of `report_inputs` (empty ones left
    out)."""
    options = {
        "gl": "--gl-summaries",
        "states": "--gl-states",
        "validations": "--validations",
        "metrics": "--surrogate-metrics",
        "training": "--training-tables",
        "references": "--references",
        "posterior": "--posterior",
        "posterior_draws": "--posterior-draws",
        "design": "--design",
    }
    # before a checkpoint is resolved the named inputs do not exist yet
    given = {key: list(getattr(input, key, None) or []) for key in keys}
    return " ".join(
        f"{options[key]} {' '.join(given[key])}" for key in keys if given[key]
    )
