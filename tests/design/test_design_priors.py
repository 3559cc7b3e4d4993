"""`demcal design` under a material's priors: the current posterior is refitted with the prior, so
a fixed parameter stays fixed in today's and in every expected posterior."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import yaml

from demcal.cli import main
from demcal.parameters import PARAMETERS
from tests.design.test_design_cli import HI, LIMESTONE, LO, RESPONSES, drum_result, heap

FIXED_E = 0.75


def test_a_fixed_parameter_stays_fixed_in_every_expected_posterior(tmp_path) -> None:
    data = yaml.safe_load(LIMESTONE.read_text())
    data["priors"] = {"restitution": {"value": FIXED_E}}
    material = tmp_path / "limestone.yaml"
    material.write_text(yaml.safe_dump(data))
    rng = np.random.default_rng(11)
    design = LO + rng.random((40, 4)) * (HI - LO)
    design[:, 0] = FIXED_E  # the training design under the prior
    frame = pd.DataFrame(design, columns=list(PARAMETERS))
    frame["seed"], frame["status"] = np.arange(40), "ok"
    frame["aor"] = heap(design) + rng.normal(0, 0.5, 40)
    frame.to_csv(tmp_path / "train.csv", index=False)
    froude, runs = 0.03, []
    for i, (theta, y) in enumerate(zip(design, RESPONSES[froude](design), strict=True)):
        path = tmp_path / f"run_{i}.json"
        path.write_text(json.dumps(drum_result(theta, i, froude, y + rng.normal(0, 0.3))))
        runs.append(str(path))
    out = tmp_path / "design.yaml"
    args = [
        "design", "--material", str(material), "--tables", str(tmp_path / "train.csv"),
        "--drum-runs", *runs, "--calibration-scale", "8", "--reference-scale", "8",
        "--points", "4096", "--truths", "20", "--candidates", str(froude),
        "--out-yaml", str(out), "--out-md", str(tmp_path / "design.md"),
        "--out-figure", str(tmp_path / "design.png"),
    ]  # fmt: skip
    assert main(args) == 0
    doc = yaml.safe_load(out.read_text())
    assert doc["prior"]["restitution"]["kind"] == "fixed"
    assert doc["current"]["sensitivity"]["heap_aor"]["restitution"] == {"S1": 0.0, "ST": 0.0}
    candidate = doc["candidates"]["drum_fr0.03"]
    assert candidate["sensitivity"]["restitution"] == {"S1": 0.0, "ST": 0.0}
    widths = candidate["expected"]["width90_fraction"]["restitution"]
    assert widths["before"] == widths["after"] == widths["after_p90"] == 0.0
    # the drum still cuts the heap's ridge in the parameters left free
    mu_s = candidate["expected"]["width90_fraction"]["sliding_friction"]
    assert mu_s["after"] < 0.7 * mu_s["before"]
