"""A store of finished heap-run results, keyed by everything that determines them.

Snakemake marks a job's output incomplete while the job runs and, after a hard kill, cannot
tell a run that finished in its last moments from one that did not: `--rerun-incomplete` then
deletes and redoes it. The store lets `demcal heap` hand back such a run instead of computing
it again, so a completed DEM run is never recomputed. Results with status `error` (a defect of
the code, not an outcome of the physics) are not stored, so they are retried.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from demcal import __version__
from demcal.errors import ResultFileError
from demcal.heap.config import HeapConfig
from demcal.heap.result import read_result
from demcal.io import write_json_atomic


def run_key(material_path: str | Path, parameters: dict, seed: int, config: HeapConfig) -> str:
    """sha256 of the material file's bytes, the parameters, the seed, the heap config and the
    demcal version: two runs with the same key give the same result."""
    material = hashlib.sha256(Path(material_path).read_bytes()).hexdigest()
    payload = {
        "material": material,
        "parameters": {k: float(v) for k, v in parameters.items()},
        "seed": int(seed),
        "heap_config": config.as_dict(),
        "demcal_version": __version__,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def lookup(cache_dir: str | Path, key: str) -> dict | None:
    """The stored result for `key`, or None (also for an unreadable entry, which is redone)."""
    path = Path(cache_dir) / f"{key}.json"
    if not path.is_file():
        return None
    try:
        return read_result(path)
    except ResultFileError:
        return None


def store(cache_dir: str | Path, key: str, result: dict) -> None:
    if result["status"] != "error":
        write_json_atomic(Path(cache_dir) / f"{key}.json", result)
