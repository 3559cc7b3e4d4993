# Input functions of the reference-scale rules (workflow/rules/reference.smk), and the
# calibration-scale tables the reference stage and the posterior start from.
import json
from pathlib import Path

from demcal.scale import round_size


def calibration_tables(material):
    """Every AoR table at the calibration scale of a material."""
    tables = []
    if GL["enabled"]:
        tables += gl_all_tables(material)
        tables += [
            f"results/{material}/gl_{a}/tables/validation.csv" for a in GL["attempts"]
        ]
    if SUR["enabled"]:
        tables += [f"results/{material}/surrogate/tables/train.csv"]
        tables += [
            f"results/{material}/surrogate/tables/{model}_round{r}.csv"
            for model in ("nn", "rf")
            for r in sur_rounds()
        ]
    return tables


def ref_dir(wildcards):
    return f"results/{wildcards.material}/reference"


def ref_previous(wildcards):
    return [f"{ref_dir(wildcards)}/round_{j}.json" for j in range(int(wildcards.j))]


def ref_round_size(material, j):
    """Combinations of reference round j (demcal.scale.round_size): later rounds rerun only
    what is still needed, read from round j - 1's file (a checkpoint)."""
    valid = 0
    if j > 0:
        path = checkpoints.reference_verdict.get(material=material, j=j - 1).output[0]
        valid = json.loads(Path(path).read_text())["valid_so_far"]
    return round_size(j, valid, REF["combinations"], REF["required"], REF["spare"])


def ref_rounds_run(material):
    """Rounds actually run: until one converged (enough combinations valid at the reference
    scale) or measured no offset, at most `reference.rounds`. reference_verdict is a
    checkpoint, so this unrolls one round at a time."""
    if not REF["enabled"]:
        return []
    for j in range(REF["rounds"]):
        path = checkpoints.reference_verdict.get(material=material, j=j).output[0]
        with open(path) as handle:
            verdict = json.load(handle)
        if verdict["converged"] or verdict["next_calibration_target"] is None:
            return list(range(j + 1))
    return list(range(REF["rounds"]))


def ref_rounds(material):
    return [
        f"results/{material}/reference/round_{j}.json" for j in ref_rounds_run(material)
    ]
