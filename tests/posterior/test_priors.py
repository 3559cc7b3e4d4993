"""The posterior under a material's priors, on analytic responses whose answers are known: fixed
parameters are constants, a normal prior is the prior the points are drawn from (so the weights
stay the likelihood), and the posterior is never wider than its prior."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy import stats

from demcal.materials import ParameterPrior, load_material
from demcal.parameters import PARAMETERS
from demcal.posterior import analyse, one_scale_term, reference_posterior
from demcal.posterior.sampling import QUANTILES
from demcal.posterior.store import material_posterior
from tests.posterior.test_stage import F_CAL, F_REF, HI, LO, cheap, offset

UNIT_LO, UNIT_HI = np.zeros(4), np.ones(4)
LIMESTONE = Path(__file__).resolve().parents[2] / "config" / "materials" / "limestone.yaml"
FIXED = ParameterPrior.fixed


def ridge_response(theta):
    """g = 30 + 20 (mu_s + Bo): only the sum matters; e and mu_r are inert."""
    return 30.0 + 20.0 * (theta[:, 1] + theta[:, 3]), np.zeros(len(theta))


def flat_response(theta):
    return np.full(len(theta), 40.0), np.zeros(len(theta))


def quantiles(iv: dict) -> list[float]:
    return [iv[f"p{round(100 * q):02d}"] for q in QUANTILES]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_three_fixed_at_the_truth_identify_the_fourth(seed):
    """A twin: truth drawn from the box, measured once through the ridge with 0.5 deg of noise.
    With e, mu_s and mu_r fixed at the truth, the ridge becomes a point: Bo's 90 % interval spans
    <= 25 % of its range (about 8 %: 2 x 1.645 x 0.5 / 20) and holds the truth."""
    rng = np.random.default_rng(100 + seed)
    truth = rng.uniform(0.1, 0.6, 4)
    y = 30.0 + 20.0 * (truth[1] + truth[3]) + rng.normal(0.0, 0.5)
    term = one_scale_term("heap_aor", y, ridge_response, sigma_meas=0.5, sigma_seed=0.0)
    priors = {p: FIXED(truth[j]) for j, p in enumerate(PARAMETERS[:3])}
    doc, post = analyse([term], UNIT_LO, UNIT_HI, n_points=2**14, seed=seed, sobol_base=256,
                        priors=priors)  # fmt: skip
    bo = doc["intervals"]["bond_number"]
    assert bo["width90_fraction"] <= 0.25
    assert bo["p05"] <= truth[3] <= bo["p95"]
    assert doc["verdicts"]["bond_number"]["verdict"] == "identified"
    for j, name in enumerate(PARAMETERS[:3]):
        assert quantiles(doc["intervals"][name]) == [truth[j]] * 5
        assert doc["intervals"][name]["width90_fraction"] == 0.0
        assert doc["verdicts"][name]["verdict"] == "fixed by the prior"
        assert "not identified" not in doc["verdicts"][name]["verdict"]
        assert doc["sensitivity"]["heap_aor"][name] == {"S1": 0.0, "ST": 0.0, "S1_conf": 0.0,
                                                        "ST_conf": 0.0}  # fmt: skip
        assert (post.draws[:, j] == truth[j]).all()
        assert doc["prior"][name]["kind"] == "fixed"
    assert doc["ridges"] == []  # a constant correlates with nothing
    assert "sliding_friction is fixed by the prior" in doc["statement"]
    assert doc["sampling"]["converged"]


def test_without_the_priors_the_same_twin_is_a_ridge():
    """The same twin with a uniform prior: Bo is not identified (the ridge leaves it free)."""
    term = one_scale_term("heap_aor", 40.0, ridge_response, sigma_meas=0.5, sigma_seed=0.0)
    doc, _ = analyse([term], UNIT_LO, UNIT_HI, n_points=2**14, seed=0, sobol_base=256)
    assert doc["intervals"]["bond_number"]["width90_fraction"] > 0.35
    assert all(v["kind"] == "uniform" for v in doc["prior"].values())
    assert doc["sampling"]["method"].startswith("importance sampling of a uniform prior")


def test_a_flat_likelihood_gives_back_the_prior():
    """A test that responds to nothing: the posterior is the prior. Its quantiles are the
    truncated normal's and the truncated log-normal's (scipy), the uniform parameter stays
    uniform, the fixed one stays put."""
    lo, hi = np.array([0.5, 0.0, 0.0, 1e-5]), np.ones(4)
    priors = {
        "restitution": FIXED(0.8),
        "sliding_friction": ParameterPrior.normal(0.3, 0.1),
        "bond_number": ParameterPrior.lognormal(0.1, 0.8),
    }
    term = one_scale_term("heap_aor", 40.0, flat_response, sigma_meas=0.5, sigma_seed=0.0)
    doc, post = analyse([term], lo, hi, n_points=2**15, seed=4, sobol_base=128, priors=priors)
    normal = stats.truncnorm(-0.3 / 0.1, 0.7 / 0.1, loc=0.3, scale=0.1)
    log_lo, log_hi = (np.log(lo[3]) - np.log(0.1)) / 0.8, (0.0 - np.log(0.1)) / 0.8
    lognormal = stats.truncnorm(log_lo, log_hi, loc=np.log(0.1), scale=0.8)
    np.testing.assert_allclose(
        quantiles(doc["intervals"]["sliding_friction"]), normal.ppf(QUANTILES), atol=0.002
    )
    np.testing.assert_allclose(
        quantiles(doc["intervals"]["bond_number"]), np.exp(lognormal.ppf(QUANTILES)), rtol=0.01
    )
    np.testing.assert_allclose(quantiles(doc["intervals"]["rolling_friction"]), QUANTILES,
                               atol=0.002)  # fmt: skip
    assert quantiles(doc["intervals"]["restitution"]) == [0.8] * 5
    # the weights are the likelihood: flat, so every point weighs the same
    assert post.ess == pytest.approx(len(post.weights))
    # the prior block states each prior's own 90 % width, which the posterior reproduces
    for name in ("sliding_friction", "bond_number", "rolling_friction"):
        assert doc["intervals"][name]["width90_fraction"] == pytest.approx(
            doc["prior"][name]["width90_fraction"], abs=0.003
        )
    assert "prior alone spans" in doc["verdicts"]["sliding_friction"]["reason"]
    assert doc["sampling"]["method"].startswith("importance sampling of the material's prior")
    json.dumps(doc)


@pytest.mark.parametrize(
    ("mean", "std", "measured"),
    [(0.3, 0.05, 36.0), (0.3, 0.05, 42.0), (0.5, 0.2, 38.0), (0.2, 0.3, 45.0), (0.9, 0.1, 31.0)],
)
def test_the_posterior_is_never_wider_than_its_normal_prior(mean, std, measured):
    """g = 30 + 20 mu_s measured with 1 deg: a likelihood of std 0.05 in mu_s, near the
    prior's mean, far from it, or wider than the prior. The posterior's 90 % interval is never
    wider than the truncated prior's (to the sampling error)."""

    def response(theta):
        return 30.0 + 20.0 * theta[:, 1], np.zeros(len(theta))

    term = one_scale_term("heap_aor", measured, response, sigma_meas=1.0, sigma_seed=0.0)
    priors = {"sliding_friction": ParameterPrior.normal(mean, std)}
    doc, _ = analyse([term], UNIT_LO, UNIT_HI, n_points=2**15, seed=1, sobol_base=64,
                     priors=priors)  # fmt: skip
    prior = stats.truncnorm(-mean / std, (1.0 - mean) / std, loc=mean, scale=std)
    prior_width = prior.ppf(0.95) - prior.ppf(0.05)
    assert doc["prior"]["sliding_friction"]["width90_fraction"] == pytest.approx(prior_width)
    assert doc["intervals"]["sliding_friction"]["width90_fraction"] <= prior_width + 0.003


def test_a_normal_prior_on_one_side_of_the_ridge_pins_the_other():
    """The ridge mu_s + Bo = 0.5 with mu_s ~ N(0.3, 0.03^2): Bo's posterior follows, near
    0.5 - 0.3 = 0.2, far narrower than without the prior; mu_s no wider than its prior."""
    term = one_scale_term("heap_aor", 40.0, ridge_response, sigma_meas=0.5, sigma_seed=0.0)
    priors = {"sliding_friction": ParameterPrior.normal(0.3, 0.03)}
    doc, _ = analyse([term], UNIT_LO, UNIT_HI, n_points=2**15, seed=0, sobol_base=256,
                     priors=priors)  # fmt: skip
    bo, mu_s = doc["intervals"]["bond_number"], doc["intervals"]["sliding_friction"]
    assert bo["p05"] < 0.2 < bo["p95"] and bo["width90_fraction"] < 0.15
    assert mu_s["width90_fraction"] <= doc["prior"]["sliding_friction"]["width90_fraction"]
    assert doc["verdicts"]["bond_number"]["verdict"] == "identified"
    assert doc["ridges"][0]["parameters"] == ["sliding_friction", "bond_number"]


def _store_with_fixed(fixed: dict[int, float]):
    """test_stage's two-scale store, every run holding the fixed values (as a workflow under
    the prior would have run them)."""
    rng = np.random.default_rng(7)
    design = LO + rng.random((100, 4)) * (HI - LO)
    for j, value in fixed.items():
        design[:, j] = value
    theta = np.repeat(design, 3, axis=0)
    cal = pd.DataFrame(theta, columns=list(PARAMETERS))
    cal["seed"], cal["status"] = np.tile(np.arange(3), 100), "ok"
    cal["aor"] = cheap(theta) + rng.normal(0.0, 0.7, len(theta))
    picks = design[np.abs(cheap(design) - cheap(TRUTH)[0]).argsort()[:4]]
    ref_theta = np.repeat(picks, 3, axis=0)
    ref = pd.DataFrame(ref_theta, columns=list(PARAMETERS))
    ref["seed"], ref["status"] = np.tile(np.arange(3), 4), "ok"
    ref["aor"] = cheap(ref_theta) - offset(ref_theta) + rng.normal(0.0, 0.3, len(ref_theta))
    return cal, ref


TRUTH = np.array([[0.5, 0.5, 0.2, 0.35]])


def test_reference_posterior_with_a_fixed_parameter_and_a_normal_prior():
    """The whole stage on a store whose runs all hold e = 0.5: the emulator sees a constant
    column, the document states the prior, e is its value everywhere, and the other three
    intervals hold the truth; mu_r's normal prior (around the truth) narrows it."""
    cal, ref = _store_with_fixed({0: 0.5})
    measured = float((cheap(TRUTH) - offset(TRUTH))[0])
    priors = {"restitution": FIXED(0.5), "rolling_friction": ParameterPrior.normal(0.2, 0.05)}
    doc, draws, predictions = reference_posterior(
        cal, ref, LO, HI, F_CAL, F_REF, [("heap_aor", measured, 0.5)], n_meas=3,
        n_points=2**15, sobol_base=256, n_candidates=4, priors=priors,
    )  # fmt: skip
    assert (draws[:, 0] == 0.5).all() and len(predictions) == len(draws)
    assert all(c["restitution"] == 0.5 for c in doc["candidates"])
    assert quantiles(doc["intervals"]["restitution"]) == [0.5] * 5
    assert doc["verdicts"]["restitution"]["verdict"] == "fixed by the prior"
    for j, name in enumerate(PARAMETERS[1:], start=1):
        iv = doc["intervals"][name]
        assert iv["p05"] <= TRUTH[0, j] <= iv["p95"], name
    assert doc["intervals"]["rolling_friction"]["width90_fraction"] <= (
        doc["prior"]["rolling_friction"]["width90_fraction"] + 0.003
    )
    assert doc["prior"]["rolling_friction"]["given"] == {"normal": {"mean": 0.2, "std": 0.05}}
    json.dumps(doc)


def test_material_posterior_takes_the_material_s_priors(tmp_path):
    """The run-store entry point reads the priors from the material file (no argument)."""
    cal, ref = _store_with_fixed({0: 0.5, 2: 0.2})
    tables = [tmp_path / "cal.csv", tmp_path / "ref.csv"]
    cal.to_csv(tables[0], index=False)
    ref.to_csv(tables[1], index=False)
    data = yaml.safe_load(LIMESTONE.read_text())
    box = zip(PARAMETERS, LO, HI, strict=True)
    data["surrogate_ranges"] = {p: [float(a), float(b)] for p, a, b in box}
    data["priors"] = {"restitution": {"value": 0.5}, "rolling_friction": {"value": 0.2}}
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    settings = {"calibration_scale": F_CAL, "reference_scale": F_REF, "scale_slope": 3.1,
                "b_std": 0.8, "points": 2**14, "measurement_seeds": 3, "draws": 1000}  # fmt: skip
    measured = {"heap_aor": float((cheap(TRUTH) - offset(TRUTH))[0])}
    doc, draws, _ = material_posterior(
        load_material(path), tables[:1], tables[1:], settings, measured=measured
    )
    assert (draws[:, 0] == 0.5).all() and (draws[:, 2] == 0.2).all()
    assert [doc["verdicts"][p]["verdict"] for p in ("restitution", "rolling_friction")] == [
        "fixed by the prior"
    ] * 2
    iv = doc["intervals"]["sliding_friction"]
    assert iv["p05"] <= TRUTH[0, 1] <= iv["p95"]
