"""A store of finished bulk-test results, keyed by everything that determines them.

Snakemake marks a job's output incomplete while the job runs and, after a hard kill, cannot
tell a run that finished in its last moments from one that did not: `--rerun-incomplete` then
deletes and redoes it. The store lets `demcal heap` and `demcal drum` hand back such a run
instead of computing it again, so a completed DEM run is never recomputed.

The key (`run_key`) is built from what decides a run's numbers only: the material's physics
(density, collision time, PSD; not its name, description, measured AoR or parameter ranges), the
four parameters, the packing seed, the test's settings except `max_wall_time` and `snapshot`
(`physics_dict()`), the test's name, the fingerprint of the code it runs
(`demcal.fingerprint.engine_hash`, `drum_engine_hash`) and the numerics it ran with
(`demcal.fingerprint.numerics`: code-generation target, numba, llvmlite, numpy and scipy
versions). Editing a material file's target or ranges therefore keeps every stored run;
changing the engine's code retires them all.

Not stored (`reusable`): status `error` (a defect of the code, retried) and timeouts on
`max_wall_time` (a loaded machine, not the physics); a timeout on `max_sim_time` is stored.

`max_overlap_fraction` is not keyed either: it only stops a run (status `unstable`), so a stored
run is also the outcome under another threshold when it did not stop on its own threshold and
its peak overlap stayed within the new one (`fits_overlap_limit`). Raising the threshold keeps
every finished run and redoes only those that stopped on it.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from demcal import fingerprint
from demcal.errors import ResultFileError
from demcal.io import write_json_atomic
from demcal.materials import Material


def run_key(
    material: Material, parameters: dict, seed: int, config, *, protocol: str, engine: str
) -> str:
    """sha256 (hex) of the material's physics, the parameters, the seed, the settings of test
    `protocol` that decide the numbers (`config.physics_dict()`) and `engine`, the hash of the
    test's code: two runs with the same key give the same result. The test's name enters the
    key (as `<protocol>_config`), so the keys of two tests never meet."""
    payload = {
        "material": material.physics(),
        "parameters": {k: float(v) for k, v in sorted(parameters.items())},
        "seed": int(seed),
        f"{protocol}_config": config.physics_dict(),
        "engine": engine,
        # the code-generation target and the compiler / numpy versions: a result made under
        # another target is recomputed, never returned (docs/benchmarks.md, portable numerics)
        "numerics": fingerprint.numerics(),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def reusable(result: dict) -> bool:
    """Whether a result may be handed back for a later run with the same key: not an `error`,
    and not a timeout unless it was on simulated time."""
    status = result.get("status")
    if status == "error":
        return False
    return status != "timeout" or result.get("limit") == "max_sim_time"


#: The words of an `unstable` reason when a run stopped on its overlap threshold
#: (`demcal.dem.simulation`'s message).
OVERLAP_STOP = "exceeds max_overlap_fraction"


def fits_overlap_limit(result: dict, limit: float, config_key: str) -> bool:
    """Whether a stored result (settings under `config_key`) is also the outcome of its run under
    `max_overlap_fraction` = limit: yes under the threshold it ran with; under another one only
    if it did not stop on its threshold and its peak overlap (the largest of its phases'
    `peak_overlap`; results without one: the threshold it ran with) is at most `limit`."""
    ran_with = result.get(config_key, {}).get("max_overlap_fraction")
    if ran_with == limit:
        return True
    if ran_with is None or OVERLAP_STOP in result.get("reason", ""):
        return False
    peaks = [phase.get("peak_overlap") for phase in (result.get("phase_cost") or {}).values()]
    peak = max(peaks) if peaks and None not in peaks else ran_with
    return peak <= limit


def lookup(cache_dir: str | Path, key: str, reader) -> dict | None:
    """The stored result for `key`, or None (also for an unreadable or non-reusable entry,
    which is redone). `reader(path)` reads and validates an entry (the test's result reader)."""
    path = Path(cache_dir) / f"{key}.json"
    if not path.is_file():
        return None
    try:
        result = reader(path)
    except ResultFileError:
        return None
    return result if reusable(result) else None


def store(cache_dir: str | Path, key: str, result: dict) -> bool:
    """Keep `result` under `key` if it is `reusable`; return whether it was stored."""
    if not reusable(result):
        return False
    write_json_atomic(Path(cache_dir) / f"{key}.json", result)
    return True
