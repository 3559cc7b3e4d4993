"""calibrated.yaml's `posterior` and `identification`: the reference-scale posterior
(`demcal.posterior`, `demcal-posterior/1`) in brief, and what it identifies.

- `posterior_summary(doc, n_draws)`: `scale` (the reference scale), `calibration_scale`, `box`
  (the prior box the fractions refer to), `error_model {observables {obs: {value, sigma_meas,
  sigma_seed, sigma_seed_scale, sigma_seed_source, n_meas}}, offset {law, b_mean, b_std,
  reference_combinations}, emulators {obs: {runs, holdout_mae, held_out_combinations}}}`,
  `sampling {method, ess, mc_error_fraction, converged}`, `intervals {p: {p05, p25, p50, p75,
  p95, width90_fraction, width50_fraction}}` (4 significant digits), `sensitivity {obs: {p:
  {S1, ST}}}` (to 0.01), `draws` (how many resampled draws came with it).
- `identification(doc, members, box)`: from the posterior only. `rule`
  (`demcal.posterior.verdicts.RULE`), `parameters {p: {verdict, reason, width90_fraction,
  total_sobol}}` (`demcal.posterior.verdicts.verdicts` on the document's intervals and
  sensitivity and prior, i.e. the posterior's own verdicts; a parameter the material's prior
  fixes is "fixed by the prior"), `ridge_pairs [{parameters, r, meaning}]`,
  `statement`, and how far the validated family reaches beside the posterior:
  `family_basis` (which members, how many), `family_extent {p: {min, max, fraction}}`
  (`demcal.posterior.candidates.extent`) and `posterior_extent {p: {min (p05), max (p95),
  fraction}}`, both fractions of the prior box. Without a posterior: no verdicts, no ridges, a
  statement saying so; the family's extent alone (nothing is inferred from it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS
from demcal.posterior import FORMAT as POSTERIOR_FORMAT
from demcal.posterior.candidates import extent
from demcal.posterior.stage import NOT_COMPUTED
from demcal.posterior.verdicts import RULE, verdicts
from demcal.report.numbers import significant

#: what GrainLearning's mixture is, wherever a report shows it
FILTER_NOTE = (
    "GrainLearning's mixture is the filter's ensemble at the calibration scale, an optimiser's "
    "last samples, not a posterior; it does not feed the identification."
)
NO_POSTERIOR = (
    "No reference-scale posterior was given (demcal posterior; disabled in the config?), so "
    "nothing is said about which parameters the measurement identifies: neither GrainLearning's "
    "filter ensemble nor the spread of the validated combinations stands in for it."
)
POSTERIOR_KEYS = (
    "format",
    "scales",
    "box",
    "error_model",
    "sampling",
    "intervals",
    "sensitivity",
    "verdicts",
    "ridges",
    "statement",
)


def not_computed(doc: dict | None) -> str | None:
    """Why the posterior stage wrote no posterior (too few runs), or None."""
    if doc is not None and doc.get("status") == NOT_COMPUTED:
        return str(doc.get("reason", ""))
    return None


def check_posterior(doc: dict, path) -> dict:
    """A `demcal-posterior/1` document with the keys the report reads (ConfigError if not);
    a document of a stage that could not compute one (`not_computed`) passes as it is."""
    if not_computed(doc) is not None and doc.get("format") == POSTERIOR_FORMAT:
        return doc
    missing = [k for k in POSTERIOR_KEYS if k not in doc]
    if missing:
        raise ConfigError(path, missing[0], None, "present in a reference-scale posterior")
    if doc["format"] != POSTERIOR_FORMAT:
        raise ConfigError(path, "format", doc["format"], POSTERIOR_FORMAT)
    for p in PARAMETERS:
        for key in ("box", "intervals"):
            if p not in doc[key]:
                raise ConfigError(path, f"{key}.{p}", None, "one entry per parameter")
    return doc


def _hundredths(x) -> float | None:
    """x rounded to hundredths (Sobol indices, correlations); None stays None, -0.0 is 0.0."""
    return None if x is None else round(float(x), 2) + 0.0  # + 0.0: no -0.0


def _box(doc: dict) -> tuple[np.ndarray, np.ndarray]:
    return tuple(np.array([float(doc["box"][p][i]) for p in PARAMETERS]) for i in (0, 1))


def _observable(name: str, info: dict) -> dict:
    heap = "sigma_seed_ref" in info  # the heap's seed noise is the reference scale's
    return {
        "value": significant(info.get("value")),
        "sigma_meas": significant(info["sigma_meas"]),
        "sigma_seed": significant(info["sigma_seed_ref" if heap else "sigma_seed"]),
        "sigma_seed_scale": "reference" if heap else "calibration",
        "sigma_seed_source": info.get("sigma_seed_ref_source" if heap else "sigma_seed_source"),
        "n_meas": int(info["n_meas"]),
    }


def posterior_summary(doc: dict, n_draws: int | None) -> dict:
    em = doc["error_model"]
    offset = em.get("offset")
    return {
        "scale": doc["scales"]["reference"],
        "calibration_scale": doc["scales"]["calibration"],
        "box": {p: [significant(a) for a in doc["box"][p]] for p in PARAMETERS},
        "error_model": {
            "observables": {n: _observable(n, i) for n, i in em["observables"].items()},
            "offset": None
            if offset is None
            else {
                "law": offset["law"],
                "b_mean": significant(offset["b_mean"]),
                "b_std": significant(offset["b_std"]),
                "reference_combinations": int(offset["reference_combinations"]),
            },
            "emulators": {
                n: {
                    "runs": e.get("rows"),
                    "holdout_mae": significant((e.get("holdout") or {}).get("mae")),
                    "held_out_combinations": (e.get("holdout") or {}).get("held_out_combinations"),
                }
                for n, e in em.get("emulators", {}).items()
            },
        },
        "sampling": {
            "method": doc["sampling"]["method"],
            "ess": round(float(doc["sampling"]["ess"]), 1),
            "mc_error_fraction": significant(doc["sampling"]["mc_error_fraction"]),
            "converged": bool(doc["sampling"]["converged"]),
        },
        "intervals": {
            p: {k: significant(v) for k, v in doc["intervals"][p].items()} for p in PARAMETERS
        },
        "sensitivity": {
            obs: {
                p: {"S1": _hundredths(s[p]["S1"]), "ST": _hundredths(s[p]["ST"])}
                for p in PARAMETERS
            }
            for obs, s in doc["sensitivity"].items()
        },
        "draws": n_draws,
    }


def _family_points(members: Sequence[dict]) -> tuple[np.ndarray, str]:
    """The validated family whose reach is shown: the members valid at the reference scale
    (where the posterior is) when any member was rerun there, else those valid at the
    calibration scale."""
    rerun = any(m["reference_scale"] for m in members)
    if rerun:
        chosen = [m for m in members if (m["reference_scale"] or {}).get("valid")]
        seeds = sorted({m["reference_scale"]["seeds"] for m in chosen})
        basis = "valid at the reference scale"
    else:
        chosen = [m for m in members if m["calibration_scale"]["valid"]]
        seeds = sorted({m["calibration_scale"]["seeds"] for m in chosen})
        basis = "valid at the calibration scale (none rerun at the reference scale)"
    if seeds:
        basis += f", mean of {'/'.join(map(str, seeds))} seeds each"
    rows = [[m["parameters"][p] for p in PARAMETERS] for m in chosen]
    return np.asarray(rows, dtype=float).reshape(-1, len(PARAMETERS)), basis


def _rounded_extent(points, box) -> dict:
    return {
        p: {k: significant(v) for k, v in e.items()}
        for p, e in extent(points, box, PARAMETERS).items()
    }


def identification(
    doc: dict | None, members: Sequence[dict], box, absent: str | None = None
) -> dict:
    """The identification block (module docstring); `box` = (lo, hi) for the family's extent
    when there is no posterior (with one, the posterior's own box); `absent`: why the stage
    could not compute one."""
    if doc is not None:
        box = _box(doc)
    points, basis = _family_points(members)
    family = {
        "family_basis": f"{len(points)} combinations {basis}",
        "family_extent": _rounded_extent(points, box) if len(points) else None,
    }
    if doc is None:
        return {
            "rule": RULE,
            "parameters": {},
            "ridge_pairs": [],
            "statement": NO_POSTERIOR
            if absent is None
            else f"No reference-scale posterior could be computed ({absent}), so nothing is said "
            "about which parameters the measurement identifies.",
            **family,
            "posterior_extent": None,
        }
    judged = verdicts(doc["intervals"], doc["sensitivity"], doc.get("prior"))
    return {
        "rule": RULE,
        "parameters": {
            p: {
                "verdict": v["verdict"],
                "reason": v["reason"],
                "width90_fraction": significant(v["width90_fraction"]),
                "total_sobol": _hundredths(v["total_sobol"]),
            }
            for p, v in judged.items()
        },
        "ridge_pairs": [
            {"parameters": list(r["parameters"]), "r": _hundredths(r["r"]), "meaning": r["meaning"]}
            for r in doc["ridges"]
        ],
        "statement": doc["statement"],
        **family,
        "posterior_extent": {
            p: {
                "min": significant(doc["intervals"][p]["p05"]),
                "max": significant(doc["intervals"][p]["p95"]),
                "fraction": significant(doc["intervals"][p]["width90_fraction"]),
            }
            for p in PARAMETERS
        },
    }
