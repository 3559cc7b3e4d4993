"""`demcal calibrated` for a material whose priors fix the restitution and shape the sliding
friction: the fixed parameter is written as given and reported as fixed by the prior, never as
"not identified"; the priors are stated in calibrated.yaml and calibrated.md."""

from __future__ import annotations

import json

import pytest
import yaml

from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from tests.report.world import MATERIAL_FILE, build_world, posterior_files, run_report

#: the toy's surrogate candidates hold e = 0.8, the value fixed here
FIXED_E = 0.8
PRIORS = {
    "restitution": {"value": FIXED_E},
    "sliding_friction": {"normal": {"mean": 0.3, "std": 0.2}},
}


@pytest.fixture(scope="module")
def answer(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("priors")
    data = yaml.safe_load(MATERIAL_FILE.read_text())
    data["priors"] = PRIORS
    material_file = tmp / "limestone.yaml"
    material_file.write_text(yaml.safe_dump(data))
    material = load_material(material_file)
    world = build_world(tmp / "w", material=material)
    posterior = posterior_files(world, tmp / "posterior")
    out = tmp / "out"
    vals = [world["gl_validation"], *world["validations"].values()]
    args = ["calibrated", "--material", str(material_file)]
    args += ["--gl-summaries", str(world["gl"]["summary"])]
    args += ["--gl-states", *map(str, world["gl"]["states"])]
    args += ["--validations", *map(str, vals), "--references", *map(str, world["references"])]
    args += ["--posterior", str(posterior["posterior"])]
    args += ["--posterior-draws", str(posterior["draws"])]
    args += ["--out-yaml", str(out / "calibrated.yaml"), "--out-md", str(out / "calibrated.md")]
    args += ["--out-figure", str(out / "figures" / "corner.png")]
    assert run_report(args) == 0
    return {
        "doc": yaml.safe_load((out / "calibrated.yaml").read_text()),
        "page": (out / "calibrated.md").read_text(),
        "posterior": posterior,
        "world": world,
        "args": args,
        "material_file": material_file,
    }


def test_every_run_of_the_world_holds_the_fixed_value(answer):
    runs = answer["world"]["gl"]["runs"]
    assert (runs["restitution"] == FIXED_E).all()
    state = json.loads(answer["world"]["gl"]["states"][-1].read_text())
    assert state["priors"] == PRIORS


def test_the_fixed_parameter_is_written_as_given(answer):
    doc = answer["doc"]
    assert list(doc)[5:7] == ["scales", "priors"]
    assert doc["priors"]["restitution"] == {"kind": "fixed", "value": FIXED_E,
                                            "range": [0.5, 1.0]}  # fmt: skip
    assert doc["priors"]["sliding_friction"]["normal"] == {"mean": 0.3, "std": 0.2}
    assert doc["recommended"]["parameters"]["restitution"] == FIXED_E
    assert all(m["parameters"]["restitution"] == FIXED_E for m in doc["family"])
    iv = doc["posterior"]["intervals"]["restitution"]
    assert [iv[k] for k in ("p05", "p25", "p50", "p75", "p95")] == [FIXED_E] * 5
    assert iv["width90_fraction"] == 0.0
    assert doc["posterior"]["sensitivity"]["heap_aor"]["restitution"] == {"S1": 0.0, "ST": 0.0}
    for study in doc["filter_ensemble"]["studies"]:
        assert study["intervals"]["restitution"]["p50"] == FIXED_E


def test_the_fixed_parameter_is_fixed_by_the_prior_not_unidentified(answer):
    ident = answer["doc"]["identification"]
    e = ident["parameters"]["restitution"]
    assert e["verdict"] == "fixed by the prior"
    assert e["reason"] == (
        "fixed at 0.8 by the material's prior (priors.restitution.value); not calibrated"
    )
    assert "restitution is fixed by the prior at 0.8." in ident["statement"]
    assert "restitution" not in {p for r in ident["ridge_pairs"] for p in r["parameters"]}
    assert ident["family_extent"]["restitution"]["fraction"] == 0.0
    # the shaped parameter: judged by its width, its reason quoting the prior's own width
    assert "normal prior alone spans" in ident["parameters"]["sliding_friction"]["reason"]
    assert set(ident["parameters"]) == set(PARAMETERS)


def test_the_page_states_the_priors(answer):
    page = answer["page"]
    assert "Priors from the material file: e fixed at 0.8; mu_s normal(0.3, 0.2)" in page
    head = "| parameter | box | prior | 5 % | 50 % | 95 % | 90 % width / box | S_T | verdict |"
    row = "| e | [0.5, 1] | fixed at 0.8 | 0.8 | 0.8 | 0.8 | 0% | 0.00 | fixed by the prior |"
    assert head in page and row in page
    assert "over the prior below (the material file's priors" in page


def test_a_posterior_of_other_priors_is_refused(answer, tmp_path, capsys):
    """The posterior must be of the material's priors: one fitted under a uniform prior is a
    stale posterior."""
    stale = json.loads(answer["posterior"]["posterior"].read_text())
    stale["prior"]["restitution"] = {"kind": "uniform", "range": [0.5, 1.0]}
    path = tmp_path / "posterior.json"
    path.write_text(json.dumps(stale))
    args = list(answer["args"])
    args[args.index("--posterior") + 1] = str(path)
    assert run_report(args) == 2
    assert "key 'prior' has value" in capsys.readouterr().err
