"""The iteration state: posterior summary, best and most probable samples, counts, flags."""

from __future__ import annotations

import json

import numpy as np
import pytest

from demcal.calibrate.grainlearning import FilterSettings, run_iteration
from demcal.calibrate.sampling import draw_samples
from demcal.calibrate.state import build_state
from demcal.calibrate.tables import TABLE_COLUMNS, read_table
from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS
from tests.calibrate.calibrate_toy import DEFAULT_BOX, TARGET, table_frame, toy_aor


def make_state(sigma_tol: float = 1e-3):
    theta = draw_samples(DEFAULT_BOX, "halton", 12)
    aor = toy_aor(theta)
    aor[3] = np.nan
    table = table_frame(theta, aor)
    settings = FilterSettings(sigma_tol=sigma_tol)
    result = run_iteration(theta, aor, np.array([TARGET]), DEFAULT_BOX, settings, 12, seed=0)
    state = build_state(
        material="toy",
        attempt="default",
        iteration=0,
        table_path="t.csv",
        table=table,
        target=TARGET,
        ranges=DEFAULT_BOX,
        settings=settings,
        result=result,
        seed=0,
        packing_seed=9,
        next_samples_path="next.csv",
    )
    return theta, aor, state


def test_state_summarises_the_posterior():
    theta, aor, state = make_state()
    json.dumps(state, allow_nan=False)  # strictly JSON-serialisable
    w = np.asarray(state["weights"])
    mean = (w[:, None] * theta).sum(axis=0)
    std = np.sqrt((w[:, None] * (theta - mean) ** 2).sum(axis=0))
    for i, name in enumerate(PARAMETERS):
        assert state["posterior"]["mean"][name] == pytest.approx(mean[i])
        assert state["posterior"]["cov"][name] == pytest.approx(std[i] / mean[i])
    error = np.abs(aor - TARGET)
    assert state["best"]["run"] == int(np.nanargmin(error))
    assert state["best"]["abs_error"] == pytest.approx(np.nanmin(error))
    assert state["most_probable"]["run"] == int(np.argmax(w))
    assert state["counts"] == {"runs": 12, "failed": 1} and w[3] == 0.0
    assert state["sigma_bracket"]["flag"] == "inside" and state["ess"] == pytest.approx(0.3)
    assert state["next_samples"] == {"path": "next.csv", "n": 12}
    assert state["proposal"] == {"correction_requested": "none", "correction_applied": False,
                                 "mode": "uniform"}  # fmt: skip


def test_converged_flag_follows_sigma_tol():
    # Twelve Halton samples of the toy model give sigma ~ 1.3e-3 at ESS = 0.3.
    _, _, state = make_state(sigma_tol=1e-3)
    assert state["sigma"] > 1e-3 and state["converged"] is False
    _, _, loose = make_state(sigma_tol=2e-3)
    assert loose["converged"] is True and loose["sigma"] == state["sigma"]


def test_read_table_rejects_ok_row_without_aor(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text(f"{','.join(TABLE_COLUMNS)}\n0,0.5,0.1,0.1,0.1,0,ok,,,,,10,5,0.1,1.0\n")
    with pytest.raises(ConfigError, match=r"t\.csv.*'aor'"):
        read_table(path)
