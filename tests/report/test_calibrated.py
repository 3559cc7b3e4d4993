"""`demcal calibrated`: one answer per material, chosen by the stated rule."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from demcal.calibrate.state import read_state
from demcal.parameters import PARAMETERS
from demcal.report.family import reference_entry
from demcal.report.recommendation import recommend
from tests.report.world import MATERIAL_FILE, build_world, run_report

TOP_KEYS = [
    "format",
    "material",
    "measured_aor",
    "tolerance",
    "scales",
    "calibration_target",
    "correction",
    "dem_runs",
    "wall_time_dem",
    "rule",
    "recommended",
    "recommendation",
    "closest",
    "family",
    "posterior",
    "identification",
]


def calibrated(world, out, references=True):
    vals = [world["gl_validation"], *world["validations"].values()]
    args = ["calibrated", "--material", str(MATERIAL_FILE)]
    args += ["--gl-summaries", str(world["gl"]["summary"])]
    args += ["--gl-states", *map(str, world["gl"]["states"])]
    args += ["--validations", *map(str, vals)]
    if references:
        args += ["--references", *map(str, world["references"])]
    args += ["--out-yaml", str(out / "calibrated.yaml"), "--out-md", str(out / "calibrated.md")]
    args += ["--out-figure", str(out / "figures" / "corner.png")]
    assert run_report(args) == 0
    return yaml.safe_load((out / "calibrated.yaml").read_text())


@pytest.fixture(scope="module")
def doc(world, tmp_path_factory):
    return calibrated(world, tmp_path_factory.mktemp("calibrated"))


def test_file_holds_every_field(world, doc):
    assert list(doc) == TOP_KEYS and doc["format"] == "demcal-calibrated/1"
    assert doc["scales"] == {"calibration": 8, "reference": 15}
    assert doc["correction"] == {"method": "scale-law prior", "value_deg": 4.4, "round": 0}
    assert doc["dem_runs"] == {"calibration_scale": 212, "reference_scale": 12}
    # the family: every distinct calibration-valid row of every method (all rerun ones among them)
    rows = [
        r
        for p in [world["gl_validation"], *world["validations"].values()]
        for r in json.loads(p.read_text())["rows"]
        if r["valid"]
    ]
    distinct = {tuple(round(r[p], 9) for p in PARAMETERS) for r in rows}
    assert len(doc["family"]) == len(distinct)
    assert {m["method"] for m in doc["family"]} == {"grainlearning", "nn", "rf"}
    for m in doc["family"]:
        assert set(m["parameters"]) == set(PARAMETERS)
        assert m["calibration_scale"]["seeds"] == 2 and m["calibration_scale"]["scale"] == 8
    rerun = [m for m in doc["family"] if m["reference_scale"]]
    assert len(rerun) == 4 and all(m["reference_scale"]["seeds_run"] == 3 for m in rerun)
    post = doc["posterior"][0]
    assert (post["study"], post["scale"], post["target"], post["draws"]) == (
        "gl_default",
        8,
        37.4,
        4000,
    )
    assert post["iteration"] == read_state(world["gl"]["states"][-1])["iteration"]
    for p in PARAMETERS:
        q, (lo, hi) = post["intervals"][p], post["prior_ranges"][p]
        assert lo <= q["p05"] <= q["p50"] <= q["p95"] <= hi


def test_recommendation_is_the_closest_valid_never_a_failed_seed(world, doc):
    combos = json.loads(world["references"][0].read_text())["combinations"]
    failed = next(c for c in combos if "timeout" in c["reference_statuses"])
    complete = [
        c
        for c in combos
        if c["reference_statuses"] == "ok;ok;ok" and abs(c["reference_aor_mean"] - 33.0) <= 1.0
    ]
    best = min(complete, key=lambda c: abs(c["reference_aor_mean"] - 33.0))
    # the failed one is nearer the target than any complete one: the rule must pass it over
    assert abs(failed["reference_aor_mean"] - 33) < abs(best["reference_aor_mean"] - 33)
    chosen = doc["recommended"]
    for p in PARAMETERS:
        assert chosen["parameters"][p] == pytest.approx(best[p], rel=1e-3)
    assert chosen["reference_scale"]["valid"] and chosen["reference_scale"]["statuses"] == (
        "ok;ok;ok"
    )
    assert (
        doc["closest"] == []
        and "Recommended for the reference scale f = 15" in (doc["recommendation"])
    )
    timed_out = next(m for m in doc["family"] if "timeout" in str(m["reference_scale"]))
    assert timed_out["reference_scale"]["valid"] is False
    assert timed_out["reference_scale"]["seeds"] == 2


def test_ridge_statement_flags_the_correlated_pair(world, doc, posterior_draws):
    ident = doc["identification"]
    draws = posterior_draws(read_state(world["gl"]["states"][-1]), 4000, 0)
    r = np.corrcoef(draws[:, 1], draws[:, 2])[0, 1]
    assert r <= -0.6  # the toy's ridge: 10 mu_s + 15 mu_r = const
    assert ["sliding_friction", "rolling_friction"] in ident["ridge_pairs"]
    assert "mu_s and mu_r lie along a ridge" in ident["statement"]
    assert ident["parameters"]["sliding_friction"]["verdict"] == "not identified"


def test_page_and_figure(world, doc, tmp_path):
    out = tmp_path / "a"
    calibrated(world, out)
    page = (out / "calibrated.md").read_text()
    assert page.startswith("# Calibrated contact parameters: limestone")
    for text in ("## Recommended combination", "Rule: Among", "## Validated combinations",
                 "## Credible intervals", "## What one AoR identifies", "mean of 3 seeds",
                 "1 of 3 failed", "not rerun"):  # fmt: skip
        assert text in page
    assert (out / "figures" / "corner.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # same inputs, same bytes
    again = tmp_path / "b"
    calibrated(world, again)
    for name in ("calibrated.yaml", "calibrated.md"):
        assert (again / name).read_bytes() == (out / name).read_bytes()


def test_nothing_valid_at_the_reference_scale_recommends_nothing(tmp_path):
    bad = [[33.0, 33.1, None], [35.0, 35.1, 35.2], [31.0, 30.9, 31.1], [34.5, 34.6, 34.4]]
    doc = calibrated(build_world(tmp_path / "w", reference_aor=bad), tmp_path)
    assert doc["recommended"] is None
    assert doc["recommendation"].startswith("No combination is valid at the reference scale")
    assert len(doc["closest"]) == 3
    assert doc["closest"][0]["reference_scale"]["aor_mean"] == 34.5  # complete, nearest
    assert "Nothing is recommended" in (tmp_path / "calibrated.md").read_text()


def test_without_reference_rounds_nothing_is_recommended(world, tmp_path):
    doc = calibrated(world, tmp_path, references=False)
    assert doc["recommended"] is None and doc["scales"]["reference"] is None
    assert doc["recommendation"].startswith("No reference-scale reruns were given")
    assert all(m["reference_scale"] is None for m in doc["family"])


def _member(i, error, std):
    ref = {"valid": True, "abs_error": error, "aor_std": std}
    return {"id": f"F{i}", "reference_scale": ref}


def test_ties_go_to_the_smaller_seed_spread():
    members = [_member(1, 0.204, 0.5), _member(2, 0.201, 0.1), _member(3, 0.3, 0.0)]
    assert recommend(members)["id"] == "F2"
    assert recommend([_member(1, 0.1, 0.9), _member(2, 0.3, 0.0)])["id"] == "F1"


def test_validity_is_recomputed_from_the_seeds():
    ref = {"reference_scale": 15, "round": 0, "measured_aor": 33.0, "tolerance": 1.0,
           "replicates": 3}  # fmt: skip
    combo = {"reference_aor_mean": 33.0, "reference_aor_std": 0.1, "reference_replicates": 3,
             "reference_statuses": "ok;timeout;ok", "valid": True}  # fmt: skip
    assert reference_entry(ref, combo)["valid"] is False
    assert reference_entry(ref, combo | {"reference_statuses": "ok;ok"})["valid"] is False
    assert reference_entry(ref, combo | {"reference_statuses": "ok;ok;ok"})["valid"] is True


@pytest.mark.parametrize("change", [{"material": "quartz_sand"}, {"measured_aor": 34.0}])
def test_foreign_or_stale_reference_is_an_error_and_writes_nothing(world, tmp_path, capsys, change):
    data = json.loads(world["references"][0].read_text()) | change
    bad = tmp_path / "round_0.json"
    bad.write_text(json.dumps(data))
    args = ["calibrated", "--material", str(MATERIAL_FILE), "--references", str(bad)]
    args += ["--out-yaml", str(tmp_path / "o.yaml"), "--out-md", str(tmp_path / "o.md")]
    assert run_report([*args, "--out-figure", str(tmp_path / "o.png")]) == 2
    assert next(iter(change)) in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["round_0.json"]
