"""The heap stage (what `demcal heap` and so every workflow heap job calls): validate the inputs,
hand back a cached result or run the heap test, and keep a finished result in the run cache.

>>> result = run_or_reuse(  # doctest: +SKIP
...     "config/materials/limestone.yaml", {"size_factor": 3},
...     parameters={"restitution": 0.5, "sliding_friction": 0.5,
...                 "rolling_friction": 0.1, "bond_number": 0.1}, seed=1)
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from demcal.errors import ConfigError
from demcal.heap.config import HeapConfig, check_settings, validate_parameters
from demcal.heap.samples import read_sample_row
from demcal.materials import Material, load_material
from demcal.parameters import PARAMETERS

logger = logging.getLogger("demcal.heap")


@dataclass(frozen=True)
class HeapJob:
    """Everything one heap run needs, validated."""

    material: Material
    parameters: dict[str, float]
    seed: int
    config: HeapConfig


def _seed(value: object, source: object, key: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise ConfigError(source, key, value, "an integer >= 0")
    return value


def prepare(
    material: str | Path,
    settings: Mapping,
    *,
    parameters: Mapping | None = None,
    seed: object = None,
    samples: str | Path | None = None,
    run: object = None,
    source: object = "command line",
    key_name: Callable[[str], str] = str,
    make_config: Callable | None = None,
) -> HeapJob:
    """Validate a heap job's inputs; the first problem raises one ConfigError.

    The parameters and seed come either from `parameters` and `seed` or from row `run` of the
    sample file `samples` (never both). `settings` are heap settings (any keys of the config
    schema's `heap:` section, plus `snapshot`; missing ones take the defaults). Errors about the
    settings, parameters and seed name `source` and `key_name(key)` (e.g. a CLI option); errors
    in a sample file name that file and `run <i>: <column>`. `make_config(settings, source,
    key_name)` builds another protocol's config instead of a HeapConfig (the drum's).
    """
    job_material = load_material(material)
    if make_config is None:
        config = HeapConfig(**check_settings(settings, source, key_name))
    else:
        config = make_config(settings, source, key_name)
    given = {} if parameters is None else {k: v for k, v in parameters.items() if v is not None}
    if samples is not None:
        extra = [*given, *(["seed"] if seed is not None else [])]
        if extra:
            raise ConfigError(
                source,
                key_name(extra[0]),
                "given",
                f"either {key_name('samples')}/{key_name('run')} or the parameters and "
                f"{key_name('seed')}, not both",
            )
        if run is None:
            raise ConfigError(
                source, key_name("run"), None, f"a row index with {key_name('samples')}"
            )
        row, row_seed = read_sample_row(samples, run)
        params = validate_parameters(row, samples, lambda name: f"run {run}: {name}")
        return HeapJob(job_material, params, _seed(row_seed, samples, f"run {run}: seed"), config)
    if run is not None:
        raise ConfigError(source, key_name("run"), run, f"only together with {key_name('samples')}")
    for name in PARAMETERS:
        if name not in given:
            raise ConfigError(
                source,
                key_name(name),
                None,
                f"a value (or use {key_name('samples')} and {key_name('run')})",
            )
    params = validate_parameters(given, source, key_name)
    return HeapJob(job_material, params, _seed(seed, source, key_name("seed")), config)


@dataclass(frozen=True)
class BulkTest:
    """What differs between the bulk tests that share this stage (heap, drum): the protocol
    `runner(material, parameters, seed, config, log=, snapshot_dir=)`, the run-cache key of a
    prepared job, the settings -> config builder of `prepare` (None: HeapConfig) and the
    result-file reader of the cache (None: the heap's)."""

    runner: Callable
    key: Callable[[HeapJob], str]
    make_config: Callable | None = None
    reader: Callable | None = None


def _heap_test() -> BulkTest:
    from demcal.heap import cache
    from demcal.heap.protocol import run_heap_test

    return BulkTest(
        run_heap_test, lambda job: cache.run_key(job.material, job.parameters, job.seed, job.config)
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
    bulk_test: BulkTest | None = None,
) -> dict:
    """Validate the inputs (see `prepare`), then return the run's result mapping: from the run
    cache `cache_dir` when it holds this run (docs/heap_test.md, "Run cache"), else computed by
    the protocol (`run_heap_test`, or `bulk_test`'s) and stored there when it may be reused
    (`cache.reusable`). With `snapshot_dir` the run is always computed, writes its snapshot
    there and is not stored. Invalid input raises ConfigError before anything runs or is
    written; outcomes of the run (timeout, unstable, error) are returned, never raised."""
    test = bulk_test or _heap_test()
    job = prepare(
        material,
        {**settings, "snapshot": snapshot_dir is not None},
        parameters=parameters,
        seed=seed,
        samples=samples,
        run=run,
        source=source,
        key_name=key_name,
        make_config=test.make_config,
    )
    return run_cached(
        job, test.key(job), test.runner, cache_dir, snapshot_dir, log or logger.info, test.reader
    )


def run_cached(
    job: HeapJob,
    key: str,
    runner: Callable,
    cache_dir: str | Path | None,
    snapshot_dir: str | Path | None,
    log: Callable[[str], None],
    reader: Callable | None = None,
) -> dict:
    """The result of a prepared job: from the run cache when it holds `key` (read with
    `reader`, default the heap's), else `runner(material, parameters, seed, config, log=,
    snapshot_dir=)` and stored when reusable. With `snapshot_dir`: always run, never stored."""
    from demcal.heap import cache

    cached = cache_dir is not None and snapshot_dir is None
    if cached:
        result = cache.lookup(cache_dir, key, **({"reader": reader} if reader else {}))
        if result is not None:
            log(f"finished earlier: result {key} taken from {cache_dir}")
            # What the material file calls itself may have changed; its physics has not.
            return {**result, "material": {"name": job.material.name, "path": job.material.path}}
    result = runner(
        job.material, job.parameters, job.seed, job.config, log=log, snapshot_dir=snapshot_dir
    )
    if cached:
        cache.store(cache_dir, key, result)
    return result
