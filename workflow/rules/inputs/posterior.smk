# Input functions of the reference-scale posterior (workflow/rules/posterior.smk) and the
# posterior files the reports read.


def ref_tables(material):
    """The AoR tables of the reference rounds that ran (none without the reference stage)."""
    return [
        f"results/{material}/reference/tables/round_{j}.csv"
        for j in ref_rounds_run(material)
    ]


def posterior_outputs(material):
    """The posterior files the reports read (none when the posterior is disabled)."""
    if not POSTERIOR["enabled"]:
        return []
    return [f"results/{material}/posterior/posterior.json"]


def posterior_draws(material):
    if not POSTERIOR["enabled"]:
        return []
    return [f"results/{material}/posterior/draws.csv"]
