"""The run cache never mixes code generations: the key holds the numerics
(`demcal.fingerprint.numerics`: code-generation target, numba, llvmlite, numpy and scipy
versions), so a result made under another target is recomputed, never returned; results
written before the numerics were recorded still read."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

from demcal import fingerprint
from demcal.drum.config import DrumConfig
from demcal.drum.result import read_result as read_drum_result
from demcal.heap import cache
from demcal.heap.config import HeapConfig
from demcal.heap.result import read_result
from demcal.materials import load_material

REPO = Path(__file__).resolve().parents[2]
LIMESTONE = REPO / "config" / "materials" / "limestone.yaml"
MATERIAL = load_material(LIMESTONE)
PARAMS = {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0.1}
CONFIG = HeapConfig(size_factor=3)
NUMERICS = {
    "target": "x86-64-v3",
    "numba": "0.68.1",
    "llvmlite": "0.50.0",
    "numpy": "2.4.6",
    "scipy": "1.17.1",
}


@pytest.mark.parametrize(
    "change",
    [
        {"target": "host:znver4"},
        {"target": "host:haswell"},
        {"target": "x86-64"},
        {"numba": "0.69.0"},
        {"llvmlite": "0.51.0"},
        {"numpy": "2.5.0"},
        {"scipy": "1.18.0"},
    ],
    ids=lambda change: "-".join(f"{k}={v}" for k, v in change.items()),
)
@pytest.mark.parametrize("protocol", ["heap", "drum"])
def test_key_changes_with_the_numerics(monkeypatch, change, protocol) -> None:
    config = CONFIG if protocol == "heap" else DrumConfig(size_factor=6)

    def key(numerics: dict) -> str:
        monkeypatch.setattr(fingerprint, "numerics", lambda: dict(numerics))
        return cache.run_key(MATERIAL, PARAMS, 1, config, protocol=protocol, engine="e" * 16)

    base = key(NUMERICS)
    assert key(dict(NUMERICS)) == base
    assert key({**NUMERICS, **change}) != base


def test_key_uses_the_numerics_of_this_process() -> None:
    # no monkeypatching: what the key is built from is what the results record
    numerics = fingerprint.numerics()
    assert set(numerics) == {"target", "numba", "llvmlite", "numpy", "scipy", "libc", "python"}
    assert numerics["target"] == fingerprint.codegen_target()


def _without_numerics(tmp_path: Path, result: dict) -> Path:
    old = {k: v for k, v in result.items() if k != "numerics"}
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old))
    return path


def _golden(name: str) -> dict:
    """A golden result with the fields the golden file leaves out, as an older build wrote it
    (engine hash and version but no numerics)."""
    data = json.loads((REPO / "tests" / "data" / f"golden_{name}.json").read_text())
    data["material"]["path"] = str(LIMESTONE)
    return {
        **data,
        "wall_time": 2.5,
        "particle_timesteps_per_second": 1.0e6,
        "startup_time": 0.5,
        "engine_hash": "0123456789abcdef",
        "demcal_version": "0.1.0",
    }


def test_results_without_numerics_still_read(tmp_path: Path) -> None:
    heap = read_result(_without_numerics(tmp_path, _golden("heap")))
    assert "numerics" not in heap and heap["status"] == "ok"
    drum = read_drum_result(_without_numerics(tmp_path, _golden("drum")))
    assert "numerics" not in drum and drum["status"] == "ok"


def _cli_heap(out: Path, store: Path, target: str) -> subprocess.CompletedProcess:
    """`demcal heap --engine-target TARGET` on a tiny heap in a fresh process (numba's target
    is fixed per process), sharing the run cache `store`."""
    args = ["heap", "--material", str(LIMESTONE), "--seed", "1", "--size-factor", "3"]
    args += ["--measure-window", "0.005", "--cache-dir", str(store), "--out", str(out)]
    args += ["--engine-target", target]
    for name, value in PARAMS.items():
        args += [f"--{name.replace('_', '-')}", str(value)]
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("DEMCAL_ENGINE_TARGET", "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")
    }
    code = "import sys; from demcal.cli import main; sys.exit(main())"
    proc = subprocess.run(
        [sys.executable, "-c", code, *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return proc


@pytest.mark.full  # fresh processes per target: compiles the kernels for host tuning
@pytest.mark.skipif(
    platform.machine().lower() not in ("x86_64", "amd64"), reason="portable is x86-64-v3"
)
def test_a_result_of_another_target_is_recomputed_never_returned(tmp_path: Path) -> None:
    store = tmp_path / "store"
    first = _cli_heap(tmp_path / "portable.json", store, "portable")
    assert "finished earlier" not in first.stderr
    portable = read_result(tmp_path / "portable.json")
    assert portable["status"] == "ok" and portable["numerics"]["target"] == "x86-64-v3"
    assert len(list(store.glob("*.json"))) == 1

    # host tuning: another key, so the portable result is not handed back but recomputed
    other = _cli_heap(tmp_path / "host.json", store, "host")
    assert "finished earlier" not in other.stderr, other.stderr
    host = read_result(tmp_path / "host.json")
    assert host["status"] == "ok" and host["numerics"]["target"].startswith("host:")
    assert len(list(store.glob("*.json"))) == 2

    # the same target again: handed back, byte for byte
    again = _cli_heap(tmp_path / "again.json", store, "portable")
    assert "finished earlier" in again.stderr, again.stderr
    assert (tmp_path / "again.json").read_bytes() == (tmp_path / "portable.json").read_bytes()
    assert len(list(store.glob("*.json"))) == 2
