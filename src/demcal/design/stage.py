"""The design stage of one material: its current posterior, each candidate test's emulator and
the expected posterior after adding that test's measurement (`expected.expected_posterior`).

The current posterior is rebuilt here from the same runs, settings and seed as the posterior
stage's (`demcal.posterior`, the same public pieces in the same order), because the design
needs its weighted points, not only the resampled draws: the reweighting keeps every point and
multiplies its weight. Its intervals therefore equal posterior.json's.

A candidate is the drum at one Froude number, run once per row of the training design; its
emulator is the posterior's (`cheap_emulator`, a `ResponseGP` on the ok runs) and its term a
one-scale term (`one_scale_term`: measurement uncertainty, the emulator's seed noise / n_meas,
its latent std), as the drum's term would be once measured.

`design_stage` is what `demcal design` runs: the material's runs read, the candidates' drum runs
grouped by Froude number (`candidate_runs`), the document (`design_document`), its page and
figure.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.stats import qmc

from demcal.design.branches import find_branches, unit
from demcal.design.expected import DEFAULTS, expected_posterior
from demcal.design.report import design_figure, design_markdown, next_measurement
from demcal.errors import ConfigError
from demcal.materials.priors import Prior
from demcal.parameters import PARAMETERS
from demcal.plan.sizes import candidate_name
from demcal.posterior.likelihood import Term, log_likelihood, one_scale_term
from demcal.posterior.sampling import MAX_POINTS, MIN_ESS, importance_sample
from demcal.posterior.sensitivity import N_BASE, sobol_indices
from demcal.posterior.stage import cheap_emulator, likelihood_terms, ok_runs
from demcal.posterior.target import TargetScale
from demcal.posterior.verdicts import NO_RESPONSE_ST
from demcal.tables import load_result, run_observable

FORMAT = "demcal-design/1"
CLI = "command line"
CANDIDATE_OBSERVABLE = "drum_aor"
#: A candidate whose expected gain is within this many standard errors of the leader's (paired
#: over the common truths) is reported as equally informative.
TIED_SE = 2.0


def read_drum_runs(paths) -> pd.DataFrame:
    """Drum result files -> one row each: the parameters, seed, froude, drum_status,
    drum_aor and wall_time (s)."""
    rows = []
    for path in paths:
        data = load_result(path)
        rows.append(
            {
                **{p: float(data["parameters"][p]) for p in PARAMETERS},
                "seed": int(data["seed"]),
                "froude": float(data["drum_config"]["froude"]),
                "drum_status": data["status"],
                "drum_aor": run_observable(data),
                "wall_time": float(data.get("wall_time") or 0.0),
            }
        )
    return pd.DataFrame(
        rows, columns=[*PARAMETERS, "seed", "froude", "drum_status", "drum_aor", "wall_time"]
    )


def indices(mean, lo, hi, sobol_base: int, seed: int, fixed=None) -> dict:
    """First-order and total Sobol indices of `mean` (`posterior.sensitivity`; `fixed`: the
    columns a prior fixes, held and reading 0), without their bootstrap confidence widths (the
    design report does not use them)."""
    full = sobol_indices(mean, lo, hi, n_base=sobol_base, seed=seed, fixed=fixed)
    return {p: {"S1": v["S1"], "ST": v["ST"]} for p, v in full.items()}


def response_std(mean, lo, hi, seed: int, n: int = 4096, fixed=None) -> float:
    """Std (deg) of `mean` over the box (scrambled Sobol points; `fixed` columns held at their
    values): how much the test responds at all, which the normalised Sobol indices do not
    say."""
    x = lo + qmc.Sobol(len(lo), scramble=True, rng=np.random.default_rng(seed)).random(n) * (
        hi - lo
    )
    for j, value in (fixed or {}).items():
        x[:, j] = value
    return float(np.std(mean(x)))


def current_terms(cal_runs, ref_runs, lo, hi, scales, measurements, n_meas, b_prior, seed):
    """The posterior stage's terms (`posterior.stage.likelihood_terms`), without hold-out
    checks (the design needs the terms only). `scales`: (f_cal, f_ref) or (f_cal, f_ref,
    f_target), the heap measured at the target scale."""
    target = TargetScale(*scales) if len(scales) == 3 and scales[2] != scales[1] else None
    terms, _, _ = likelihood_terms(
        cal_runs, ref_runs, lo, hi, scales[:2], measurements, n_meas, b_prior, seed,
        holdout=False, target=target,
    )  # fmt: skip
    return terms


def candidate_term(runs: pd.DataFrame, lo, hi, sigma_meas, n_meas, seed) -> tuple[Term, dict]:
    """The candidate's one-scale term (value unset: it is simulated) and its emulator's
    summary with a hold-out check."""
    cal = ok_runs(runs, CANDIDATE_OBSERVABLE)
    gp, info = cheap_emulator(cal, CANDIDATE_OBSERVABLE, lo, hi, seed)
    term = one_scale_term(
        CANDIDATE_OBSERVABLE, np.nan, gp.predict, sigma_meas, gp.seed_noise, n_meas
    )
    return term, {**info, **term.info}


def dem_cost(runs: pd.DataFrame) -> dict:
    """Runs, their statuses and summed wall time (s; a result reused from the run cache counts
    its original wall time)."""
    return {
        "runs": int(len(runs)),
        "ok": int((runs["drum_status"] == "ok").sum()),
        "statuses": {
            str(status): int(count) for status, count in runs["drum_status"].value_counts().items()
        },
        "wall_time_s": float(runs["wall_time"].sum()),
    }


def leader_margins(ranking: list[str], gains: dict) -> tuple[dict, list[str]]:
    """How far each candidate's expected information gain is below the leader's: the mean and
    standard error of the paired differences over the common truths ({name: {bits, se}}), and
    the candidates within TIED_SE standard errors of it (the leader first): on the simulated
    truths these are not told apart, and the ranking among them is noise."""
    if not ranking:
        return {}, []
    leader_gains = gains[ranking[0]]
    margins = {}
    for name in ranking[1:]:
        below = leader_gains - gains[name]
        se = float(np.std(below, ddof=1) / np.sqrt(len(below)))
        margins[name] = {"bits": float(np.mean(below)), "se": se}
    tied = [ranking[0]] + [
        name for name in ranking[1:] if margins[name]["bits"] <= TIED_SE * margins[name]["se"]
    ]
    return margins, tied


def design_document(
    cal_runs,
    ref_runs,
    candidates: dict[float, pd.DataFrame],
    lo,
    hi,
    scales,
    measurements,
    candidate_uncertainty: float,
    *,
    n_meas: int,
    b_prior,
    n_points: int,
    seed: int,
    truths: int = DEFAULTS["truths"],
    branches: int = DEFAULTS["branches"],
    separated: float = DEFAULTS["separated_mass"],
    min_ess: float = MIN_ESS,
    max_points: int = MAX_POINTS,
    sobol_base: int = N_BASE,
    priors=None,
) -> dict:
    """The design document (`demcal-design/1`, without the material's name): the current
    posterior's widths, ESS and branches, and per candidate (Froude -> its drum runs) its
    emulator, Sobol indices, DEM cost and expected posterior; `ranking` by expected information
    gain (then volume reduction). `priors` (the material's; None: uniform on the box) is the
    posterior's prior, as in the posterior stage: a fixed parameter stays fixed in the current
    and every expected posterior (width 0, no Sobol index, no branch along it)."""
    start = time.perf_counter()
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    fixed = Prior.over(lo, hi, priors).fixed_values()
    terms = current_terms(cal_runs, ref_runs, lo, hi, scales, measurements, n_meas, b_prior, seed)
    current = importance_sample(
        lambda theta: log_likelihood(terms, theta),
        lo,
        hi,
        n_points=n_points,
        seed=seed,
        min_ess=min_ess,
        max_points=max_points,
        priors=priors,
    )
    sensitivity = {t.name: indices(t.mean, lo, hi, sobol_base, seed, fixed) for t in terms}
    # a parameter counts for the branches when some measured observable responds to it
    largest_total = np.array([max(s[p]["ST"] for s in sensitivity.values()) for p in PARAMETERS])
    unit_points = unit(current.points, lo, hi)
    labels, branch_info = find_branches(
        current.points,
        current.weights,
        lo,
        hi,
        largest_total >= NO_RESPONSE_ST,
        branches,
        PARAMETERS,
    )
    results = {}
    for froude, runs in sorted(candidates.items()):
        term, emulator = candidate_term(runs, lo, hi, candidate_uncertainty, n_meas, seed)
        expected = expected_posterior(
            current.points,
            current.weights,
            term.predict,
            unit_points,
            labels,
            n_truths=truths,
            separated=separated,
            seed=seed + 1,
            min_ess=min_ess,
        )  # fmt: skip; one seed for every candidate: the same truths and noise (common random
        # numbers), so the candidates differ by what they measure, not by the draws
        results[candidate_name(froude)] = {
            "test": "drum",
            "froude": float(froude),
            "emulator": emulator,
            "sensitivity": indices(term.mean, lo, hi, sobol_base, seed, fixed),
            "response_std": response_std(term.mean, lo, hi, seed, fixed=fixed),
            "dem_cost": dem_cost(runs),
            "expected": expected,
        }
    # most informative = the largest expected information gain (the mutual information of the
    # parameters and the measurement, Lindley's criterion); the volume can disagree when the
    # posterior after is curved or split, which a covariance does not see
    ranking = sorted(
        results,
        key=lambda name: (
            -results[name]["expected"]["information_gain_bits"],
            -results[name]["expected"]["volume_reduction"],
        ),
    )
    gains = {
        name: np.array(result["expected"].pop("information_gain_by_truth"))
        for name, result in results.items()
    }
    margins, tied = leader_margins(ranking, gains)
    cost = [result["dem_cost"] for result in results.values()]
    return {
        "format": FORMAT,
        "box": {p: [float(a), float(b)] for p, a, b in zip(PARAMETERS, lo, hi, strict=True)},
        **({"prior": Prior.over(lo, hi, priors).document()} if priors else {}),
        "measurements": [
            {"name": name, "value": float(value), "uncertainty": uncertainty}
            for name, value, uncertainty in measurements
        ],
        "current": {
            "ess": float(current.ess),
            "n_points": int(current.n_points),
            "mc_error_fraction": float(current.mc_error_fraction),
            "sensitivity": sensitivity,
            "branches": branch_info,
        },
        "settings": {
            "truths": int(truths),
            "branches": int(branches),
            "separated_mass": float(separated),
            "candidate_uncertainty": float(candidate_uncertainty),
            "n_meas": int(n_meas),
            "seed": int(seed),
        },
        "candidates": results,
        "ranking": ranking,
        "most_informative": ranking[0] if ranking else None,
        "gain_below_leader": margins,
        "equally_informative": tied,
        "dem_cost": {
            "runs": sum(c["runs"] for c in cost),
            "ok": sum(c["ok"] for c in cost),
            "wall_time_s": float(sum(c["wall_time_s"] for c in cost)),
        },
        "seconds": time.perf_counter() - start,
    }


def candidate_runs(paths, froudes) -> dict:
    """The drum results grouped by their Froude number; every candidate needs its runs and
    every run must belong to a candidate."""
    runs = read_drum_runs(paths)
    wanted = {round(float(f), 12) for f in froudes}
    found = {round(float(f), 12) for f in runs["froude"].unique()}
    if found - wanted:
        raise ConfigError(
            CLI, "--drum-runs", sorted(found - wanted), f"runs of the candidates {sorted(wanted)}"
        )
    if wanted - found:
        raise ConfigError(
            CLI, "--candidates", sorted(wanted - found), "Froude numbers with runs in --drum-runs"
        )
    return {f: runs[runs["froude"].round(12) == f].reset_index(drop=True) for f in wanted}


@dataclass(frozen=True)
class DesignOutput:
    """What `demcal design` writes: the design document (design.yaml), its page (design.md),
    the widths figure (PNG; empty when not computed) and the line it prints."""

    document: dict
    markdown: str
    figure: bytes
    message: str


def design_stage(
    material_path,
    tables,
    reference_tables,
    drum_runs,
    *,
    scales: tuple[float, ...],
    settings: dict,
    posterior: dict,
    scale_slope: float,
    observables,
    seed: int,
    figure_name: str,
) -> DesignOutput:
    """The design of one material from its AoR tables and the candidates' drum runs, with
    checked `settings` (config section `design`) and `posterior` settings (`points`,
    `measurement_seeds`, `scale_slope_std`). Too few runs for an emulator is a recorded
    outcome (status "not computed"), not an error."""
    from demcal.materials import load_material
    from demcal.posterior.stage import DEFAULT_UNCERTAINTY, NotEnoughRuns
    from demcal.posterior.store import read_runs

    material = load_material(material_path)
    by_name = {m.name: m for m in material.measurements}
    measurements = [(n, by_name[n].value, by_name[n].uncertainty) for n in observables]
    uncertainty = settings["uncertainty"]
    if uncertainty is None:
        drum = by_name.get("drum_aor")
        uncertainty = drum.uncertainty if drum is not None else DEFAULT_UNCERTAINTY
    candidates = candidate_runs(drum_runs, settings["candidates"])
    ranges = material.surrogate_ranges
    try:
        doc = design_document(
            read_runs(tables),
            read_runs(reference_tables),
            candidates,
            ranges.lower_array,
            ranges.upper_array,
            scales,
            measurements,
            float(uncertainty),
            n_meas=posterior["measurement_seeds"],
            b_prior=(scale_slope, posterior["scale_slope_std"]),
            n_points=posterior["points"],
            seed=seed,
            truths=settings["truths"],
            branches=settings["branches"],
            separated=settings["separated_mass"],
            priors=material.priors,
        )
    except NotEnoughRuns as exc:
        doc = {"format": FORMAT, "status": "not computed", "reason": str(exc)}
        doc.update(candidates={}, ranking=[], most_informative=None)
    doc = {"material": material.name, **doc}
    if "status" in doc:
        text = f"# Which measurement next: {material.name}\n\nNot computed: {doc['reason']}\n"
        return DesignOutput(doc, text, b"", f"design not computed: {doc['reason']}")
    return DesignOutput(
        doc,
        design_markdown(doc, material.name, figure_name),
        design_figure(doc),
        next_measurement(doc),
    )
