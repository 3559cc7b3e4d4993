"""The heap's entries in the run cache (`bulk.cache`): keys of protocol "heap" with the heap's
engine hash, entries read with the heap's result reader."""

from __future__ import annotations

from pathlib import Path

from demcal import fingerprint
from demcal.bulk import cache
from demcal.bulk.cache import reusable, store
from demcal.heap.result import read_result
from demcal.materials import Material

__all__ = ["lookup", "reusable", "run_key", "store"]


def run_key(
    material: Material,
    parameters: dict,
    seed: int,
    config,
    *,
    protocol: str = "heap",
    engine: str | None = None,
) -> str:
    """`bulk.cache.run_key` of a heap run (`engine` default: `fingerprint.engine_hash()`,
    taken at call time); another test's name and engine hash may be passed instead."""
    return cache.run_key(
        material,
        parameters,
        seed,
        config,
        protocol=protocol,
        engine=engine or fingerprint.engine_hash(),
    )


def lookup(cache_dir: str | Path, key: str, reader=read_result) -> dict | None:
    """`bulk.cache.lookup` reading entries as heap results by default."""
    return cache.lookup(cache_dir, key, reader)
