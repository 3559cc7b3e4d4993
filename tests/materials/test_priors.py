"""Priors in the material file (`priors:`): loading, every kind of bad input, and the truncated
distributions every sampler maps its unit points through."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy import stats

from demcal.materials import ParameterPrior, Prior, load_material
from demcal.parameters import PARAMETERS
from tests.materials.checks import assert_one_line_error

CONFIG = Path(__file__).resolve().parents[2] / "config" / "materials"


def _write(tmp_path, priors, name="m.yaml"):
    data = yaml.safe_load((CONFIG / "limestone.yaml").read_text())
    data["priors"] = priors
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_each_kind_loads_and_absent_means_uniform(tmp_path):
    path = _write(
        tmp_path,
        {
            "restitution": {"value": 0.6},
            "sliding_friction": {"normal": {"mean": 0.3, "std": 0.05}},
            "bond_number": {"lognormal": {"median": 0.1, "sigma": 0.5}},
        },
    )
    m = load_material(path)
    assert list(m.priors) == ["restitution", "sliding_friction", "bond_number"]
    assert m.priors["restitution"] == ParameterPrior.fixed(0.6)
    assert m.fixed_parameters() == {"restitution": 0.6}
    assert m.priors_as_given()["bond_number"] == {"lognormal": {"median": 0.1, "sigma": 0.5}}
    assert m.prior().kinds == ("fixed", "normal", "uniform", "lognormal")
    # the rest of the material is what it was: the same physics (run-cache key) and ranges
    plain = load_material(CONFIG / "limestone.yaml")
    assert m.physics() == plain.physics() and m.surrogate_ranges == plain.surrogate_ranges
    assert plain.priors == {} and plain.prior().is_uniform


BAD = {
    "fixed value outside the range": (
        {"restitution": {"value": 0.3}},
        "priors.restitution.value",
        "a value inside surrogate_ranges.restitution [0.5, 1]",
    ),
    "std zero": (
        {"sliding_friction": {"normal": {"mean": 0.3, "std": 0}}},
        "priors.sliding_friction.normal.std",
        "a number > 0",
    ),
    "negative std": (
        {"sliding_friction": {"normal": {"mean": 0.3, "std": -0.1}}},
        "priors.sliding_friction.normal.std",
        "a number > 0",
    ),
    "sigma zero": (
        {"bond_number": {"lognormal": {"median": 0.1, "sigma": 0}}},
        "priors.bond_number.lognormal.sigma",
        "a number > 0",
    ),
    "negative median": (
        {"bond_number": {"lognormal": {"median": -0.1, "sigma": 0.5}}},
        "priors.bond_number.lognormal.median",
        "a number > 0",
    ),
    "unknown kind": (
        {"sliding_friction": {"beta": {"a": 2, "b": 5}}},
        "priors.sliding_friction.beta",
        "a known key (value, normal, lognormal)",
    ),
    "unknown parameter": (
        {"youngs_modulus": {"value": 1.0}},
        "priors.youngs_modulus",
        "a known key (restitution, sliding_friction, rolling_friction, bond_number)",
    ),
    "two kinds": (
        {"sliding_friction": {"value": 0.3, "normal": {"mean": 0.3, "std": 0.1}}},
        "priors.sliding_friction",
        "exactly one of {value: x} (fixed), {normal: {mean, std}} or {lognormal:",
    ),
    "no kind": ({"sliding_friction": {}}, "priors.sliding_friction", "exactly one of"),
    "a bare number": (
        {"rolling_friction": 0.3},
        "priors.rolling_friction",
        "a mapping with keys value, normal, lognormal",
    ),
    "missing std": (
        {"sliding_friction": {"normal": {"mean": 0.3}}},
        "priors.sliding_friction.normal.std",
        "a value (the key is missing)",
    ),
    "unknown key of a normal": (
        {"sliding_friction": {"normal": {"mean": 0.3, "sd": 0.1}}},
        "priors.sliding_friction.normal.sd",
        "a known key (mean, std)",
    ),
    "not a number": ({"bond_number": {"value": "high"}}, "priors.bond_number.value", "a number"),
    "not finite": ({"bond_number": {"value": float("inf")}}, "priors.bond_number.value", "finite"),
    "a normal far outside the range": (
        {"sliding_friction": {"normal": {"mean": 3.0, "std": 0.1}}},
        "priors.sliding_friction.normal",
        "a prior with at least 0.001 of its mass inside surrogate_ranges.sliding_friction",
    ),
    "a lognormal far above the range": (
        {"bond_number": {"lognormal": {"median": 100.0, "sigma": 0.5}}},
        "priors.bond_number.lognormal",
        "of its mass inside surrogate_ranges.bond_number [1e-05, 1]",
    ),
    "all four fixed": (
        {p: {"value": 0.6} for p in PARAMETERS},
        "priors",
        "at most 3 fixed parameters (one at least is calibrated)",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_priors_give_one_line_naming_file_key_and_allowed(tmp_path, case):
    priors, key, allowed = BAD[case]
    assert_one_line_error(_write(tmp_path, priors), key, allowed)


def test_truncated_normal_and_lognormal_are_scipys():
    """The inverse CDFs are scipy's truncated normal (on x, or on log x for the log-normal)."""
    u = np.linspace(0.0, 1.0, 11)
    normal = ParameterPrior.normal(0.3, 0.2)
    exact = stats.truncnorm((0.0 - 0.3) / 0.2, (1.0 - 0.3) / 0.2, loc=0.3, scale=0.2)
    np.testing.assert_allclose(normal.ppf(u, 0.0, 1.0), exact.ppf(u), atol=1e-12)
    assert normal.mass(0.0, 1.0) == pytest.approx(stats.norm.cdf(3.5) - stats.norm.cdf(-1.5))
    lognormal = ParameterPrior.lognormal(0.1, 0.5)
    a, b = -np.inf, (np.log(1.0) - np.log(0.1)) / 0.5
    log_exact = stats.truncnorm(a, b, loc=np.log(0.1), scale=0.5)
    np.testing.assert_allclose(lognormal.ppf(u[1:-1], 0.0, 1.0), np.exp(log_exact.ppf(u[1:-1])))
    assert lognormal.ppf(np.array([0.0, 1.0]), 0.0, 1.0).tolist() == [0.0, 1.0]
    # the median of the truncated log-normal is below the untruncated one's, as it should be
    assert lognormal.ppf(np.array([0.5]), 0.0, 1.0)[0] < 0.1
    # densities integrate to 1 over the range
    x = np.linspace(1e-9, 1.0, 200001)
    for prior in (normal, lognormal):
        assert np.trapezoid(np.exp(prior.logpdf(x, 0.0, 1.0)), x) == pytest.approx(1, abs=2e-3)


def test_the_prior_over_a_box():
    lo, hi = np.array([0.5, 0.0, 0.0, 0.0]), np.ones(4)
    priors = {
        "restitution": ParameterPrior.fixed(0.6),
        "sliding_friction": ParameterPrior.normal(0.3, 0.05),
    }
    prior = Prior.over(lo, hi, priors)
    assert prior.fixed.tolist() == [True, False, False, False]
    assert prior.shaped.tolist() == [False, True, False, False]
    assert prior.fixed_unit() == {0: pytest.approx(0.2)}
    u = np.random.default_rng(0).random((5, 4))
    theta = prior.from_unit(u)
    assert (theta[:, 0] == 0.6).all()
    np.testing.assert_array_equal(theta[:, 2:], u[:, 2:])  # uniform: lo + u (hi - lo)
    weight = prior.weight(np.array([[0.6, 0.3, 0.5, 0.5], [0.6, 0.4, 0.5, 0.5]]))
    assert weight == pytest.approx([1.0, np.exp(-2.0)])
    assert prior.fixed_only().kinds == ("fixed", "uniform", "uniform", "uniform")
    doc = prior.document()
    assert doc["restitution"] == {"kind": "fixed", "given": {"value": 0.6}, "range": [0.5, 1.0],
                                  "p05": 0.6, "p95": 0.6, "width90_fraction": 0.0}  # fmt: skip
    assert doc["sliding_friction"]["width90_fraction"] == pytest.approx(2 * 1.6449 * 0.05, 1e-3)
    assert doc["rolling_friction"]["width90_fraction"] == pytest.approx(0.9)
    assert "given" not in doc["bond_number"]
