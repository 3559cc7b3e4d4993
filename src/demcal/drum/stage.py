"""The drum stage (what `demcal drum` calls): the bulk-test stage (`bulk.stage`) with the drum's
config, protocol, result reader and run-cache keys (protocol "drum", the drum's engine hash)."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path

from demcal import fingerprint
from demcal.bulk import cache, stage
from demcal.bulk.stage import BulkTest, Job
from demcal.drum.config import DrumConfig
from demcal.drum.protocol import run_drum_test
from demcal.drum.result import read_result


def run_key(job: Job) -> str:
    """Run-cache key of a prepared drum job."""
    return cache.run_key(
        job.material,
        job.parameters,
        job.seed,
        job.config,
        protocol="drum",
        engine=fingerprint.drum_engine_hash(),
    )


DRUM = BulkTest(
    runner=run_drum_test,
    key=run_key,
    make_config=DrumConfig.from_settings,
    reader=read_result,
    log=logging.getLogger("demcal.drum").info,
    config_key="drum_config",
)


def run_or_reuse(material: str | Path, settings: Mapping, **inputs) -> dict:
    """`bulk.stage.run_or_reuse` of the drum test (the same keyword inputs); with
    `snapshot_dir` the run writes drum.vtp and drum.png there."""
    return stage.run_or_reuse(DRUM, material, settings, **inputs)
