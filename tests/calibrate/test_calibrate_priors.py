"""GrainLearning under a material's priors: a fixed parameter is never sampled (every sample file
of the study holds its value), a normal prior shapes the initial samples, and the surrogates'
training design holds only the fixed ones."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from demcal.calibrate.state import posterior_draws, read_state
from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS
from demcal.tables.samples import read_sample_file
from tests.calibrate.calibrate_toy import run_toy
from tests.calibrate.conftest import MATERIAL_YAML
from tests.calibrate.test_calibrate_cli import aggregate, cli, update

N = 12
PRIORS = """\
priors:
  restitution: {value: 0.6}
  sliding_friction: {normal: {mean: 0.3, std: 0.05}}
"""


@pytest.fixture
def prior_material(tmp_path):
    path = tmp_path / "toy_priors.yaml"
    path.write_text(MATERIAL_YAML + PRIORS)
    return path


def sample(material, out, n=N, *which):
    which = which or ("--attempt", "default")
    args = f"sample --material {material} --method halton --n {n} --seed 1 --packing-seed 100"
    return cli(f"{args} --out {out}", *which)


def test_every_sample_file_of_the_study_holds_the_fixed_value(prior_material, tmp_path):
    """Iteration 0, the filter's next samples of every iteration, the validation samples and
    the filter ensemble's draws: restitution is 0.6 in every row."""
    assert sample(prior_material, tmp_path / "samples_0.csv") == 0
    tables = []
    for k in range(3):
        samples = tmp_path / f"samples_{k}.csv"
        frame = read_sample_file(samples)
        assert (frame["restitution"] == 0.6).all(), k
        assert frame["sliding_friction"].nunique() == len(frame)  # still sampled
        tables.append(tmp_path / f"table_{k}.csv")
        assert aggregate(samples, run_toy(samples, tmp_path / f"runs_{k}"), tables[-1]) == 0
        assert update(prior_material, tmp_path, k, tables, "--n-next", N) == 0
    state = read_state(tmp_path / "state_2.json")
    assert state["priors"]["restitution"] == {"value": 0.6}
    assert (read_sample_file(tmp_path / "samples_3.csv")["restitution"] == 0.6).all()
    assert (posterior_draws(state, 500, seed=0)[:, 0] == 0.6).all()
    out = tmp_path / "cand"
    code = cli(
        f"gl-candidates --material {prior_material} --attempt default --k 3 --replicates 2"
        f" --packing-seed 900 --out-candidates {out}.csv --out-samples {out}_samples.csv"
        f" --out-json {out}.json --tables",
        *tables,
    )
    assert code == 0
    assert (pd.read_csv(f"{out}_samples.csv")["restitution"] == 0.6).all()


def test_a_table_without_the_fixed_value_is_refused(
    material_file, prior_material, tmp_path, capsys
):
    """A table sampled before the prior was set cannot feed the filter of the fixed material."""
    assert sample(material_file, tmp_path / "s.csv") == 0
    table = tmp_path / "t.csv"
    assert aggregate(tmp_path / "s.csv", run_toy(tmp_path / "s.csv", tmp_path / "r"), table) == 0
    assert update(prior_material, tmp_path, 0, [table], "--n-next", N) == 2
    error = capsys.readouterr().err
    assert "key 'run 0 restitution' has value 0.5; allowed: 0.6, fixed by" in error
    assert "priors.restitution.value" in error and not (tmp_path / "state_0.json").exists()


def test_a_normal_prior_shapes_the_initial_samples(prior_material, tmp_path):
    """512 Halton points through the truncated normal's inverse CDF: their quantiles are the
    prior's; the uniform parameters stay uniform on the attempt's box."""
    out = tmp_path / "many.csv"
    assert sample(prior_material, out, 512) == 0
    frame = read_sample_file(out)
    prior = stats.truncnorm(-0.3 / 0.05, 0.7 / 0.05, loc=0.3, scale=0.05)
    q = [0.05, 0.25, 0.5, 0.75, 0.95]
    np.testing.assert_allclose(np.quantile(frame["sliding_friction"], q), prior.ppf(q), atol=0.004)
    np.testing.assert_allclose(np.quantile(frame["rolling_friction"], q), q, atol=0.01)
    assert frame["sliding_friction"].between(0.0, 1.0).all()


def test_the_training_design_is_space_filling_but_holds_the_fixed_value(
    material_file, prior_material, tmp_path
):
    """--surrogate-ranges: restitution fixed, sliding friction uniform over the box (the
    surrogates' design is not shaped by the normal prior); the other columns are exactly those
    of the material without priors."""
    plain, fixed = tmp_path / "plain.csv", tmp_path / "fixed.csv"
    assert sample(material_file, plain, 64, "--surrogate-ranges") == 0
    assert sample(prior_material, fixed, 64, "--surrogate-ranges") == 0
    a, b = read_sample_file(plain), read_sample_file(fixed)
    assert (b["restitution"] == 0.6).all()
    pd.testing.assert_frame_equal(a.drop(columns="restitution"), b.drop(columns="restitution"))


def test_without_priors_the_samples_are_unchanged(material_file, tmp_path):
    """A file without priors samples exactly as before (the same rows, bit for bit)."""
    from demcal.calibrate.sampling import draw_samples
    from demcal.materials import load_material

    out = tmp_path / "s.csv"
    assert sample(material_file, out) == 0
    expected = draw_samples(load_material(material_file).attempts["default"], "halton", N, 1)
    np.testing.assert_array_equal(read_sample_file(out)[list(PARAMETERS)].to_numpy(), expected)


def test_an_attempt_whose_box_excludes_the_fixed_value_is_refused(tmp_path, capsys):
    """The attempt `narrowed` (sliding friction [0, 0.5]) cannot hold mu_s = 0.7; the message
    names the file, the prior's key and the attempt's range."""
    path = tmp_path / "m.yaml"
    path.write_text(MATERIAL_YAML + "priors:\n  sliding_friction: {value: 0.7}\n")
    assert sample(path, tmp_path / "ok.csv") == 0  # the default attempt holds it
    assert sample(path, tmp_path / "bad.csv", N, "--attempt", "narrowed") == 2
    assert capsys.readouterr().err.strip() == (
        f"demcal sample: error: {path}: key 'priors.sliding_friction.value' has value 0.7; "
        "allowed: a value inside calibration_attempts.narrowed.sliding_friction [0, 0.5]"
    )
    with pytest.raises(ConfigError, match="calibration_attempts.narrowed"):
        from demcal.materials import load_material

        load_material(path).attempt_prior("narrowed")


def test_gmm_weights_carry_the_prior_density(prior_material, tmp_path):
    """With the importance correction the weights are L p / q: a sample the normal prior finds
    implausible weighs less than under the uniform prior (same table, same proposal)."""
    from demcal.calibrate.grainlearning import FilterSettings, run_iteration
    from demcal.calibrate.mixture import Mixture
    from demcal.materials import load_material

    material = load_material(prior_material)
    ranges = material.attempts["default"]
    theta = np.array([[0.6, 0.3, 0.5, 0.5], [0.6, 0.6, 0.5, 0.5], [0.6, 0.2, 0.5, 0.6]])
    x = np.array([33.0, 33.0, 33.5])
    proposal = Mixture(np.ones(1), np.full((1, 4), 0.5), np.eye(4)[None] * 0.1)
    settings = FilterSettings(proposal_correction="gmm", aor_noise=0.0, ess_target=0.5)
    args = (theta, x, np.array([33.0]), ranges, settings, 4, 0)
    flat = run_iteration(*args, proposal=proposal)
    shaped = run_iteration(*args, proposal=proposal, prior=material.attempt_prior("default"))
    # mu_s = 0.6 lies 6 prior std above the mean: its weight all but vanishes
    assert shaped.weights[1] < 1e-6 < flat.weights[1]
    assert (shaped.next_samples[:, 0] == 0.6).all()
    json.dumps(shaped.weights.tolist())
