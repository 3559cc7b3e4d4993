"""The store of finished heap runs: keys, reuse by the CLI, and what is never reused."""

from __future__ import annotations

from pathlib import Path

from demcal.cli import main
from demcal.heap import cache
from demcal.heap.config import HeapConfig

REPO = Path(__file__).resolve().parents[2]
LIMESTONE = REPO / "config" / "materials" / "limestone.yaml"
PARAMS = {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0.1}


def test_key_changes_with_every_input(tmp_path: Path) -> None:
    config = HeapConfig(size_factor=3)
    base = cache.run_key(LIMESTONE, PARAMS, 1, config)
    assert base == cache.run_key(LIMESTONE, dict(PARAMS), 1, HeapConfig(size_factor=3))
    assert base != cache.run_key(LIMESTONE, PARAMS, 2, config)
    assert base != cache.run_key(LIMESTONE, {**PARAMS, "bond_number": 0.2}, 1, config)
    assert base != cache.run_key(LIMESTONE, PARAMS, 1, HeapConfig(size_factor=4))
    edited = tmp_path / "limestone.yaml"
    edited.write_text(LIMESTONE.read_text().replace("2761", "2762"))
    assert base != cache.run_key(edited, PARAMS, 1, config)


def _heap(out: Path, store: Path, *extra: str) -> int:
    args = [
        "heap",
        "--material",
        str(LIMESTONE),
        "--seed",
        "1",
        "--size-factor",
        "3",
        "--measure-window",
        "0.005",
        "--quiet",
        "--cache-dir",
        str(store),
        "--out",
        str(out),
    ]
    for name, option in (
        ("restitution", "--restitution"),
        ("sliding_friction", "--sliding-friction"),
        ("rolling_friction", "--rolling-friction"),
        ("bond_number", "--bond-number"),
    ):
        args += [option, str(PARAMS[name])]
    return main(args + list(extra))


def test_cli_hands_back_a_finished_run_instead_of_recomputing(tmp_path: Path) -> None:
    store = tmp_path / "store"
    assert _heap(tmp_path / "a.json", store) == 0
    assert len(list(store.glob("*.json"))) == 1
    assert _heap(tmp_path / "b.json", store) == 0
    # A recomputed run would differ at least in its wall time.
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_garbled_entry_is_recomputed_and_errors_are_not_stored(tmp_path: Path) -> None:
    store = tmp_path / "store"
    assert _heap(tmp_path / "a.json", store) == 0
    entry = next(store.glob("*.json"))
    entry.write_text("{ truncated")
    assert _heap(tmp_path / "b.json", store) == 0
    assert (tmp_path / "b.json").read_bytes() != (tmp_path / "a.json").read_bytes()
    cache.store(store, "k", {"status": "error"})
    assert not (store / "k.json").exists()
