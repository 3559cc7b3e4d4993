"""The drum stage (what `demcal drum` calls): validate the inputs (the heap stage's `prepare`
with a DrumConfig), hand back a cached result or run the drum test, keep a finished result in
the run cache (the heap's `cache`, keys of protocol "drum" and the drum's engine hash)."""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from pathlib import Path

from demcal import fingerprint
from demcal.drum.config import DrumConfig
from demcal.heap import cache
from demcal.heap.stage import prepare, run_cached

logger = logging.getLogger("demcal.drum")


def run_key(job) -> str:
    """Run-cache key of a prepared drum job."""
    return cache.run_key(
        job.material,
        job.parameters,
        job.seed,
        job.config,
        protocol="drum",
        engine=fingerprint.drum_engine_hash(),
    )


def run_or_reuse(
    material: str | Path,
    settings: Mapping,
    *,
    parameters: Mapping | None = None,
    seed: object = None,
    samples: str | Path | None = None,
    run: object = None,
    cache_dir: str | Path | None = None,
    snapshot_dir: str | Path | None = None,
    log: Callable[[str], None] | None = None,
    source: object = "command line",
    key_name: Callable[[str], str] = str,
) -> dict:
    """As `demcal.heap.stage.run_or_reuse`, for the drum test: invalid input raises ConfigError
    before anything runs; with `snapshot_dir` the run is always computed (drum.vtp, drum.png)
    and not stored."""
    from demcal.drum.protocol import run_drum_test
    from demcal.drum.result import read_result

    job = prepare(
        material,
        {**settings, "snapshot": snapshot_dir is not None},
        parameters=parameters,
        seed=seed,
        samples=samples,
        run=run,
        source=source,
        key_name=key_name,
        make_config=DrumConfig.from_settings,
    )
    return run_cached(
        job, run_key(job), run_drum_test, cache_dir, snapshot_dir, log or logger.info, read_result
    )
