"""Rule-level test of the hertz law through the workflow: the tiny heap + drum
calibration with `heap.contact_law: hertz` and `drum.contact_law: hertz` runs every job of its
DAG under the Hertz-Mindlin law, and calibrated.yaml names the law and its constants (what
`demcal export` reads). Surrogates and the reference scale off: the linear workflow tests run
those stages, and they do not depend on the law."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from demcal.bulk.contact import contact_record
from demcal.heap.config import HeapConfig
from demcal.materials import load_material
from tests.workflow import test_workflow_drum as drum_workflow
from tests.workflow.helpers import REPO, deep_update, finished_run
from tests.workflow.test_workflow_drum import MATERIAL, TINY_DRUM

GL_DIR = Path("results") / MATERIAL / "gl_default"
#: test_workflow_drum.py's tiny heap + drum calibration, both tests under the hertz law
OVERRIDES = deep_update(
    drum_workflow.OVERRIDES,
    {"heap": {"contact_law": "hertz"}, "drum": {**TINY_DRUM, "contact_law": "hertz"}},
)


@pytest.fixture(scope="module")
def hertz_run(tmp_path_factory) -> Path:
    return finished_run(tmp_path_factory, "hertz", OVERRIDES)


def test_every_run_of_the_dag_used_the_hertz_law(hertz_run: Path) -> None:
    material = load_material(REPO / "config" / "materials" / f"{MATERIAL}.yaml")
    runs = sorted((hertz_run / GL_DIR).glob("*runs/*/run_*.json"))
    assert len(runs) >= 2 * (4 + 2)  # heap + drum of every sample and validation run
    for path in runs:
        result = json.loads(path.read_text())
        config = result.get("heap_config") or result["drum_config"]
        assert result["contact_law"] == config["contact_law"] == "hertz", path
        # the time step: dt_fraction of the Hertz contact time of two d_min particles at the
        # impact velocity, equal to the material's collision time with the matched modulus
        assert result["time_step"] == pytest.approx(
            material.collision_time * config["dt_fraction"], rel=1e-9
        )
    assert any(json.loads(p.read_text())["status"] == "ok" for p in runs)


def test_calibrated_yaml_names_the_law_and_its_constants(hertz_run: Path) -> None:
    doc = yaml.safe_load((hertz_run / "results" / MATERIAL / "calibrated.yaml").read_text())
    material = load_material(hertz_run / "config" / "materials" / f"{MATERIAL}.yaml")
    heap_run = min((hertz_run / GL_DIR).glob("runs/*/run_*.json"))
    step = json.loads(heap_run.read_text())["heap_config"]["dt_fraction"]  # the runs' time step
    expected = {**contact_record(material, HeapConfig(contact_law="hertz")), "dt_fraction": step}
    assert doc["contact"] == pytest.approx(expected) and doc["contact"]["law"] == "hertz"
