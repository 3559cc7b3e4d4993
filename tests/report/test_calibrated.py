"""`demcal calibrated`: one answer per material, chosen by the stated rule; what it says the
measurement identifies comes from the reference-scale posterior alone."""

from __future__ import annotations

import json

import pytest
import yaml

from demcal.calibrate.state import read_state
from demcal.parameters import PARAMETERS
from demcal.posterior import RULE
from demcal.posterior.candidates import extent
from demcal.report.family import reference_entry
from demcal.report.numbers import significant
from demcal.report.posterior import FILTER_NOTE, NO_POSTERIOR
from demcal.report.recommendation import recommend
from tests.report.world import MATERIAL_FILE, build_world, run_report

TOP_KEYS = [
    "format",
    "material",
    "measured_aor",
    "measurements",
    "tolerance",
    "scales",
    "contact",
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
    "filter_ensemble",
]


def calibrated(world, out, references=True, posterior=None, extra=()):
    """Run `demcal calibrated` on the world; `posterior` = posterior_files(...) or None."""
    vals = [world["gl_validation"], *world["validations"].values()]
    args = ["calibrated", "--material", str(MATERIAL_FILE), *extra]
    args += ["--gl-summaries", str(world["gl"]["summary"])]
    args += ["--gl-states", *map(str, world["gl"]["states"])]
    args += ["--validations", *map(str, vals)]
    if references:
        args += ["--references", *map(str, world["references"])]
    if posterior:
        args += ["--posterior", str(posterior["posterior"])]
        args += ["--posterior-draws", str(posterior["draws"])]
    args += ["--out-yaml", str(out / "calibrated.yaml"), "--out-md", str(out / "calibrated.md")]
    args += ["--out-figure", str(out / "figures" / "corner.png")]
    assert run_report(args) == 0
    return yaml.safe_load((out / "calibrated.yaml").read_text())


@pytest.fixture(scope="module")
def doc(world, posterior_run, tmp_path_factory):
    return calibrated(world, tmp_path_factory.mktemp("calibrated"), posterior=posterior_run)


@pytest.fixture(scope="module")
def bare(world, tmp_path_factory):
    """The same inputs without a posterior (the config disabled it)."""
    out = tmp_path_factory.mktemp("calibrated_bare")
    return calibrated(world, out), out


def test_file_holds_every_field(world, doc):
    assert list(doc) == TOP_KEYS and doc["format"] == "demcal-calibrated/2"
    assert doc["scales"] == {"calibration": 8, "reference": 15}
    assert doc["measurements"] == ["heap_aor 33 deg, uncertainty 0.5 deg"]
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
    # the toy heap reads 4.4 deg higher at f = 8: larger heaps read lower still
    for m in doc["family"]:
        block = m["large_heap"]
        assert (block is None) == (m["reference_scale"] is None)
        if block:
            assert block["b"] > 0 and block["aor_limit"] < m["reference_scale"]["aor_mean"]
            assert block["seeds"] == {"calibration": 2, "reference": m["reference_scale"]["seeds"]}
    assert doc["filter_ensemble"]["note"] == FILTER_NOTE
    post = doc["filter_ensemble"]["studies"][0]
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


def test_contact_block_names_the_law_and_the_constants(world, doc, tmp_path):
    """What `demcal export` reads: the law and the material constants the parameters are for."""
    assert doc["contact"] == {
        "law": "linear",
        "adhesion_mass": "mercurydpm",
        "density": 2761.0,
        "d_min": pytest.approx(86.75e-6),
        "d50": pytest.approx(138e-6),
        "collision_time": 6.8e-5,
        "dt_fraction": 0.05,  # the schema's, as no --dt-fraction was given
    }
    extra = ["--contact-law", "hertz", "--dt-fraction", "0.1"]
    hertz = calibrated(world, tmp_path, extra=extra)["contact"]
    assert (
        hertz["law"] == "hertz" and hertz["poisson_ratio"] == 0.25 and hertz["dt_fraction"] == 0.1
    )
    assert hertz["youngs_modulus"] == pytest.approx(9.818e4, rel=1e-3)


def test_a_time_step_out_of_range_is_refused_before_anything_is_written(world, tmp_path, capsys):
    args = ["calibrated", "--material", str(MATERIAL_FILE), "--dt-fraction", "1.5"]
    args += ["--gl-summaries", str(world["gl"]["summary"])]
    args += ["--out-yaml", str(tmp_path / "calibrated.yaml"), "--out-md", str(tmp_path / "c.md")]
    assert run_report([*args, "--out-figure", str(tmp_path / "corner.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--dt-fraction" in err and "1.5" in err
    assert not (tmp_path / "calibrated.yaml").exists()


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


def test_posterior_block_is_the_reference_scale_posterior(doc, posterior_run):
    post, full = doc["posterior"], posterior_run["doc"]
    assert (post["scale"], post["calibration_scale"], post["draws"]) == (15, 8, 4000)
    for p in PARAMETERS:
        for key, value in full["intervals"][p].items():
            assert post["intervals"][p][key] == significant(value)
        for obs in full["sensitivity"]:
            assert post["sensitivity"][obs][p]["ST"] == round(full["sensitivity"][obs][p]["ST"], 2)
    assert set(post["sampling"]) == {"method", "ess", "mc_error_fraction", "converged"}
    assert post["sampling"]["converged"] is True
    heap = post["error_model"]["observables"]["heap_aor"]
    assert (heap["value"], heap["sigma_meas"], heap["n_meas"]) == (33.0, 0.5, 1)
    assert heap["sigma_seed_scale"] == "reference"
    assert heap["sigma_seed_source"].startswith("pooled")
    offset = post["error_model"]["offset"]
    assert (offset["b_mean"], offset["b_std"], offset["reference_combinations"]) == (2.0, 1.0, 4)
    emulator = post["error_model"]["emulators"]["heap_aor"]
    assert emulator["runs"] == full["error_model"]["emulators"]["heap_aor"]["rows"] > 90
    assert emulator["holdout_mae"] > 0


def test_identification_comes_from_the_posterior(doc, posterior_run):
    ident, full = doc["identification"], posterior_run["doc"]
    assert ident["rule"] == RULE == full["rule"]
    assert ident["statement"] == full["statement"]
    assert set(ident["parameters"]) == set(PARAMETERS)
    for p, v in ident["parameters"].items():
        assert (v["verdict"], v["reason"]) == (full["verdicts"][p]["verdict"],
                                               full["verdicts"][p]["reason"])  # fmt: skip
        assert v["width90_fraction"] == significant(full["intervals"][p]["width90_fraction"])
        st = max(full["sensitivity"][obs][p]["ST"] for obs in full["sensitivity"])
        assert v["total_sobol"] == round(st, 2)
    # the toy's reference-scale AoR 20 + 10 mu_s + 15 mu_r + 2 Bo - e = 33: a mu_s / mu_r ridge,
    # restitution and Bo barely move it
    assert [r["parameters"] for r in ident["ridge_pairs"]] == [
        r["parameters"] for r in full["ridges"]
    ]
    assert ident["ridge_pairs"][0]["parameters"] == ["sliding_friction", "rolling_friction"]
    assert ident["ridge_pairs"][0]["r"] <= -0.5
    assert ident["parameters"]["restitution"]["reason"] == "the test does not respond to it"
    # the family's reach (members valid at f = 15) beside the posterior's 5-95 % interval
    members = [m for m in doc["family"] if (m["reference_scale"] or {}).get("valid")]
    assert ident["family_basis"].startswith(f"{len(members)} combinations valid at the reference")
    points = [[m["parameters"][p] for p in PARAMETERS] for m in members]
    box = [[full["box"][p][i] for p in PARAMETERS] for i in (0, 1)]
    for p, e in extent(points, box).items():
        assert ident["family_extent"][p] == {k: significant(x) for k, x in e.items()}
        post = ident["posterior_extent"][p]
        assert (post["min"], post["max"]) == (significant(full["intervals"][p]["p05"]),
                                              significant(full["intervals"][p]["p95"]))  # fmt: skip


def test_without_a_posterior_there_are_no_verdicts(bare):
    doc, out = bare
    assert list(doc) == TOP_KEYS and doc["posterior"] is None
    ident = doc["identification"]
    assert ident["parameters"] == {} and ident["ridge_pairs"] == []
    assert ident["statement"] == NO_POSTERIOR and ident["posterior_extent"] is None
    assert set(ident["family_extent"]) == set(PARAMETERS)  # the family's reach, no verdict
    page = (out / "calibrated.md").read_text()
    assert NO_POSTERIOR in page and "| verdict |" not in page
    for word in ("identified", "loosely"):
        section = page.split("## Posterior at the reference scale")[1].split("## GrainLearning")[0]
        assert word not in section
    assert (out / "figures" / "corner.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_corner_title_names_what_the_grey_draws_are(doc, bare):
    from demcal.report.corner import _title

    assert "posterior at the reference scale f = 15 (grey, 4000 draws" in _title(doc, 4000)
    text = _title(bare[0], 4000)
    assert "filter ensemble" in text and "not a posterior" in text and "calibration scale" in text


def test_page_and_figure(world, posterior_run, tmp_path):
    out = tmp_path / "a"
    calibrated(world, out, posterior=posterior_run)
    page = (out / "calibrated.md").read_text()
    assert page.startswith("# Calibrated contact parameters: limestone")
    for text in ("## Recommended combination", "Rule: Among", "## Validated combinations",
                 "## Posterior at the reference scale", "| S_T | verdict |",
                 "mu_s - mu_r: r = -0.", "family min - max", "Error model: heap_aor 33 deg",
                 "b ~ N(2, 1^2)", "4 combinations run at both scales", "hold-out MAE",
                 "Sampling: importance sampling", "ESS", "4000 resampled draws",
                 "## GrainLearning's filter ensemble (calibration scale; not a posterior)",
                 FILTER_NOTE, "mean of 3 seeds", "1 of 3 failed", "not rerun",
                 "**Scale: the answer holds in a heap of pedestal radius f = 15",
                 "large heap (deg, extrapolated)"):  # fmt: skip
        assert text in page, text
    assert doc_statement(posterior_run) in page
    assert (out / "figures" / "corner.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # same inputs, same bytes
    again = tmp_path / "b"
    calibrated(world, again, posterior=posterior_run)
    for name in ("calibrated.yaml", "calibrated.md"):
        assert (again / name).read_bytes() == (out / name).read_bytes()


def doc_statement(posterior_run) -> str:
    return posterior_run["doc"]["statement"]


def test_posterior_options_come_together_and_must_match(world, posterior_run, tmp_path, capsys):
    base = ["calibrated", "--material", str(MATERIAL_FILE)]
    base += ["--references", *map(str, world["references"])]
    base += ["--out-yaml", str(tmp_path / "o.yaml"), "--out-md", str(tmp_path / "o.md")]
    base += ["--out-figure", str(tmp_path / "o.png")]
    assert run_report([*base, "--posterior", str(posterior_run["posterior"])]) == 2
    assert "--posterior-draws" in capsys.readouterr().err
    stale = json.loads(posterior_run["posterior"].read_text())
    stale["error_model"]["observables"]["heap_aor"]["value"] = 34.0
    bad = tmp_path / "posterior.json"
    bad.write_text(json.dumps(stale))
    args = [*base, "--posterior", str(bad), "--posterior-draws", str(posterior_run["draws"])]
    assert run_report(args) == 2
    assert "stale posterior" in capsys.readouterr().err
    stale = json.loads(posterior_run["posterior"].read_text())
    stale["scales"]["reference"] = 12.0
    bad.write_text(json.dumps(stale))
    assert run_report(args) == 2
    assert "scales.reference" in capsys.readouterr().err
    draws = tmp_path / "draws.csv"
    draws.write_text("restitution,sliding_friction\n0.5,0.5\n")
    args = [*base, "--posterior", str(posterior_run["posterior"]), "--posterior-draws", str(draws)]
    assert run_report(args) == 2
    assert "rolling_friction" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["draws.csv", "posterior.json"]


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
