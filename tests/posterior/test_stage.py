"""reference_posterior on a synthetic run store: an analytic AoR plus seed noise at two scales,
with a known parameter-dependent offset between them."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from demcal.materials.measurements import Measurement
from demcal.materials.priors import ParameterPrior
from demcal.parameters import PARAMETERS
from demcal.posterior import FORMAT, OffsetModel, reference_posterior

LO, HI = np.array([0.1, 0.1, 0.01, 0.0]), np.array([0.9, 1.0, 0.5, 1.0])
F_CAL, F_REF = 8.0, 15.0
TRUTH = np.array([[0.5, 0.5, 0.2, 0.35]])
PRIOR = OffsetModel(LO, HI, F_CAL, F_REF)


def cheap(theta):
    u = (theta - LO) / (HI - LO)
    return 24.0 + 12.0 * u[:, 1] + 9.0 * np.sqrt(u[:, 2]) + 6.0 * u[:, 3]


def offset(theta):
    """The scale law with b = 3.1, plus up to 1.5 deg more where rolling friction is high."""
    u = (theta - LO) / (HI - LO)
    return PRIOR.prior_mean(cheap(theta)) + 1.5 * u[:, 2] - 0.5


def drum(theta):
    u = (theta - LO) / (HI - LO)
    return 35.0 + 6.0 * u[:, 0] + 6.0 * u[:, 1]


def store(combos, seeds, aor, noise, rng, with_drum=False):
    theta = np.repeat(combos, seeds, axis=0)
    frame = pd.DataFrame(theta, columns=list(PARAMETERS))
    frame["seed"] = np.tile(np.arange(seeds), len(combos))
    frame["status"] = "ok"
    frame["aor"] = aor(theta) + rng.normal(0.0, noise, len(theta))
    if with_drum:
        frame["drum_status"] = "ok"
        frame["drum_aor"] = drum(theta) + rng.normal(0.0, 0.4, len(theta))
    return frame


def run_store(with_drum=False):
    rng = np.random.default_rng(7)
    cal = store(LO + rng.random((100, 4)) * (HI - LO), 3, cheap, 0.7, rng, with_drum)
    cal.loc[[5, 17], "status"] = "timeout"  # failed runs are left out
    cal.loc[[5, 17], "aor"] = np.nan
    # four combinations rerun at the reference scale, three seeds each, near the truth's AoR
    picks = cal.groupby(list(PARAMETERS), sort=False).first().reset_index()
    near = np.abs(cheap(picks[list(PARAMETERS)].to_numpy()) - cheap(TRUTH)[0]).argsort()[:4]
    combos = picks.loc[near, list(PARAMETERS)].to_numpy()
    ref = store(combos, 3, lambda t: cheap(t) - offset(t), 0.3, rng)
    return cal, ref


def test_document_contains_the_truth():
    cal, ref = run_store()
    measured = float((cheap(TRUTH) - offset(TRUTH))[0])
    doc, draws, _ = reference_posterior(
        cal,
        ref,
        LO,
        HI,
        F_CAL,
        F_REF,
        [("heap_aor", measured, 0.5)],
        n_meas=3,
        n_points=2**16,
        n_candidates=5,
    )
    json.dumps(doc)  # JSON-able as it is
    assert doc["format"] == FORMAT
    assert draws.shape == (4000, 4)
    assert doc["sampling"]["ess"] > 500
    for j, name in enumerate(PARAMETERS):
        iv = doc["intervals"][name]
        assert iv["p05"] <= TRUTH[0, j] <= iv["p95"], name
    em = doc["error_model"]
    assert em["offset"]["reference_combinations"] == 4
    assert em["observables"]["heap_aor"]["sigma_seed_ref_source"].startswith("pooled")
    assert em["observables"]["heap_aor"]["sigma_seed_ref"] == pytest.approx(0.3, rel=0.5)
    assert em["emulators"]["heap_aor"]["seed_noise"] == pytest.approx(0.7, rel=0.3)
    assert em["emulators"]["heap_aor"]["rows"] == 298
    # restitution does nothing to this heap
    assert doc["verdicts"]["restitution"]["reason"] == "the test does not respond to it"
    assert len(doc["candidates"]) == 5
    assert set(doc["candidates"][0]) == set(PARAMETERS)


def test_no_reference_runs_and_a_drum():
    cal, _ = run_store(with_drum=True)
    measured = float((cheap(TRUTH) - offset(TRUTH))[0])
    doc, _, _ = reference_posterior(
        cal,
        cal.iloc[:0],
        LO,
        HI,
        F_CAL,
        F_REF,
        [
            ("heap_aor", measured, None),
            Measurement("drum_aor", float(drum(TRUTH)[0]), uncertainty=0.5),
        ],
        n_points=2**15,
        sobol_base=256,
    )
    em = doc["error_model"]
    assert em["offset"]["reference_combinations"] == 0
    assert em["observables"]["heap_aor"]["sigma_meas"] == 0.5  # the default
    assert "emulator's seed noise" in em["observables"]["heap_aor"]["sigma_seed_ref_source"]
    assert em["observables"]["drum_aor"]["sigma_seed"] == pytest.approx(0.4, rel=0.3)
    assert set(doc["sensitivity"]) == {"heap_aor", "drum_aor"}
    # the drum responds to restitution: the heap's no-response verdict no longer applies
    assert doc["sensitivity"]["drum_aor"]["restitution"]["ST"] > 0.2
    assert doc["verdicts"]["restitution"]["reason"] != "the test does not respond to it"
    for j, name in enumerate(PARAMETERS):
        iv = doc["intervals"][name]
        assert iv["p05"] <= TRUTH[0, j] <= iv["p95"], name


def test_the_drum_alone_with_a_fixed_parameter():
    """A drum-only posterior (a material measured in the drum alone, studies/lethe_calibration):
    no heap term and no predictions at the draws; Bo fixed by its prior; the drum's ridge
    (AoR = 35 + 6 u_e + 6 u_mu_s) named; the truth inside every 90 % interval."""
    cal, _ = run_store(with_drum=True)
    truth = TRUTH.copy()
    truth[0, 3] = 0.0
    doc, draws, predictions = reference_posterior(
        cal.drop(columns=["status", "aor"]),
        None,
        LO,
        HI,
        1.0,
        1.0,
        [Measurement("drum_aor", float(drum(truth)[0]), uncertainty=0.3)],
        n_points=2**15,
        sobol_base=256,
        priors={"bond_number": ParameterPrior.fixed(0.0)},
    )
    assert predictions is None and "heap_aor" not in doc["error_model"]["observables"]
    assert set(doc["sensitivity"]) == {"drum_aor"}
    assert np.all(draws[:, 3] == 0.0)
    assert doc["verdicts"]["bond_number"]["verdict"] == "fixed by the prior"
    assert doc["verdicts"]["rolling_friction"]["reason"] == "the test does not respond to it"
    ridge = doc["ridges"][0]
    assert set(ridge["parameters"]) == {"restitution", "sliding_friction"} and ridge["r"] < -0.5
    for j, name in enumerate(PARAMETERS[:3]):
        iv = doc["intervals"][name]
        assert iv["p05"] <= truth[0, j] <= iv["p95"], name
