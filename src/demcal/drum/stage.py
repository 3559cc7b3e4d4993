"""The drum stage (what `demcal drum` calls): validate the inputs (the heap stage's `prepare`
with a DrumConfig), hand back a cached result or run the drum test, keep a finished result in
the run cache (the heap's `cache`, keys of protocol "drum" and the drum's engine hash)."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path

from demcal import fingerprint
from demcal.drum.config import DrumConfig
from demcal.heap import cache
from demcal.heap import stage as heap_stage
from demcal.heap.stage import BulkTest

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


def run_or_reuse(material: str | Path, settings: Mapping, **inputs) -> dict:
    """`demcal.heap.stage.run_or_reuse` (the same keyword inputs) for the drum test: invalid
    input raises ConfigError before anything runs; with `snapshot_dir` the run is always
    computed (drum.vtp, drum.png) and not stored."""
    from demcal.drum.protocol import run_drum_test
    from demcal.drum.result import read_result

    drum = BulkTest(run_drum_test, run_key, DrumConfig.from_settings, read_result)
    return heap_stage.run_or_reuse(
        material, settings, log=inputs.pop("log", None) or logger.info, bulk_test=drum, **inputs
    )
