"""The heap stage (what `demcal heap` and so every workflow heap job calls): the bulk-test stage
(`bulk.stage`) with the heap's config, protocol, run-cache key and result reader.

>>> result = run_or_reuse(  # doctest: +SKIP
...     "config/materials/limestone.yaml", {"size_factor": 3},
...     parameters={"restitution": 0.5, "sliding_friction": 0.5,
...                 "rolling_friction": 0.1, "bond_number": 0.1}, seed=1)
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from pathlib import Path

from demcal.bulk import stage
from demcal.bulk.stage import BulkTest, Job
from demcal.heap import cache
from demcal.heap.config import HeapConfig, check_settings
from demcal.heap.protocol import run_heap_test
from demcal.heap.result import read_result


def make_config(
    settings: Mapping, source: object = "<heap config>", key_name: Callable[[str], str] = str
) -> HeapConfig:
    """A HeapConfig from heap settings (any keys of the config schema's `heap:` section, plus
    `snapshot`); errors name `source` and `key_name(key)`."""
    return HeapConfig(**check_settings(settings, source, key_name))


def run_key(job: Job) -> str:
    """Run-cache key of a prepared heap job."""
    return cache.run_key(job.material, job.parameters, job.seed, job.config)


HEAP = BulkTest(
    runner=run_heap_test,
    key=run_key,
    make_config=make_config,
    reader=read_result,
    log=logging.getLogger("demcal.heap").info,
    config_key="heap_config",
)


def prepare(material: str | Path, settings: Mapping, **inputs) -> Job:
    """`bulk.stage.prepare` of a heap job (the same keyword inputs)."""
    return stage.prepare(material, settings, make_config=make_config, **inputs)


def run_or_reuse(material: str | Path, settings: Mapping, **inputs) -> dict:
    """`bulk.stage.run_or_reuse` of the heap test (the same keyword inputs); with
    `snapshot_dir` the run writes heap.vtp and heap.png there."""
    return stage.run_or_reuse(HEAP, material, settings, **inputs)
