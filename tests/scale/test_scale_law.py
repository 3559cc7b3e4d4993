"""The scale law tan AoR = a + b / f (`demcal.scale.law`) and the large-heap AoR the report gives
each combination rerun at the reference scale (`demcal.report.large_heap`): known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demcal.report.large_heap import large_heap, scale_sentence
from demcal.scale.law import ScalePoint, fit_law, seed_error

A, B = math.tan(math.radians(26.0)), 2.4


def exact(f: float) -> float:
    return math.degrees(math.atan(A + B / f))


def test_points_on_a_known_law_give_it_back_and_its_limit():
    law = fit_law([ScalePoint(f, exact(f), 0.2) for f in (6, 8, 10, 15, 20)])
    assert law.a == pytest.approx(A, rel=1e-12) and law.b == pytest.approx(B, rel=1e-12)
    assert law.predict(math.inf)[0] == pytest.approx(26.0, abs=1e-9)
    assert law.predict(30)[0] == pytest.approx(exact(30), abs=1e-9)
    assert law.chi2_per_dof == pytest.approx(0.0, abs=1e-12)


def test_two_points_are_an_exact_fit_whose_error_is_the_seeds_alone():
    """Through two scales the limit is a linear map of the two tangents: its sd from the seed
    errors agrees with a Monte Carlo of the means."""
    se = (0.45, 0.12)
    law = fit_law([ScalePoint(8, exact(8), se[0]), ScalePoint(15, exact(15), se[1])])
    assert law.chi2_per_dof is None
    limit, sd = law.predict(math.inf)
    assert limit == pytest.approx(26.0, abs=1e-9)
    rng = np.random.default_rng(3)
    m8 = np.radians(exact(8) + se[0] * rng.standard_normal(200_000))
    m15 = np.radians(exact(15) + se[1] * rng.standard_normal(200_000))
    b = (np.tan(m8) - np.tan(m15)) / (1 / 8 - 1 / 15)
    limits = np.degrees(np.arctan(np.tan(m15) - b / 15))
    assert sd == pytest.approx(float(np.std(limits)), rel=0.03)
    # the limit lies further from the data than either point: its error exceeds both
    assert sd > max(se)


def test_one_scale_is_refused_and_unknown_errors_give_no_sd():
    with pytest.raises(ValueError, match="two scales"):
        fit_law([ScalePoint(8, 38.0, 0.3), ScalePoint(8, 37.0, 0.3)])
    law = fit_law([ScalePoint(8, 38.0, None), ScalePoint(15, 33.0, None)])
    assert law.predict(math.inf)[1] is None
    assert seed_error(0.6, 1) is None and seed_error(0.6, 4) == pytest.approx(0.3)


def member(cal_mean, ref_mean, cal_seeds=2, ref_seeds=3):
    return {
        "calibration_scale": {"scale": 8, "aor_mean": cal_mean, "aor_std": 0.6, "seeds": cal_seeds},
        "reference_scale": {"scale": 15, "aor_mean": ref_mean, "aor_std": 0.2, "seeds": ref_seeds},
    }


def test_the_recommended_combination_of_the_issue_reads_26_deg_in_a_large_heap():
    """38.36 deg at f = 8 and 32.95 at f = 15 (the default run's recommended combination):
    b = 2.46 and a large-heap limit of 25.8 deg, 7 deg below the reference scale's answer."""
    block = large_heap(member(38.36, 32.95))
    assert block["b"] == pytest.approx(2.46, abs=0.005)
    assert block["aor_limit"] == pytest.approx(25.85, abs=0.01)
    assert 0.3 < block["aor_limit_sd"] < 1.5
    assert block["seeds"] == {"calibration": 2, "reference": 3}
    line = scale_sentence(member(38.36, 32.95) | {"large_heap": block}, {"reference": 15})
    assert "32.95 deg (3 seeds)" in line and "about 25.9 +/- 0.7 deg" in line and "f = 15" in line


def test_no_large_heap_figure_without_both_scales_or_from_one_seed():
    assert large_heap({"calibration_scale": member(38, 33)["calibration_scale"],
                       "reference_scale": None}) is None  # fmt: skip
    assert large_heap(member(38.0, 33.0, cal_seeds=1))["aor_limit_sd"] is None
    line = scale_sentence(None, {"reference": 15})
    assert "lower AoR" in line and "f = 15" in line
