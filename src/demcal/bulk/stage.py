"""The stage of every bulk test (what `demcal heap`, `demcal drum` and so every workflow run
job calls): validate the inputs, hand back a cached result or run the test, and keep a finished
result in the run cache. A test describes itself to it with a `BulkTest` (heap.stage,
drum.stage)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from demcal.bulk import cache
from demcal.bulk.parameters import validate_parameters
from demcal.bulk.samples import read_sample_row
from demcal.errors import ConfigError
from demcal.materials import Material, load_material
from demcal.parameters import PARAMETERS


@dataclass(frozen=True)
class Job:
    """Everything one run needs, validated; `config` is the test's (HeapConfig, DrumConfig)."""

    material: Material
    parameters: dict[str, float]
    seed: int
    config: object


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
    make_config: Callable,
    source: object = "command line",
    key_name: Callable[[str], str] = str,
) -> Job:
    """Validate a job's inputs; the first problem raises one ConfigError.

    The parameters and seed come either from `parameters` and `seed` or from row `run` of the
    sample file `samples` (never both). `make_config(settings, source, key_name)` validates the
    test's `settings` (plus `snapshot`; missing ones take the defaults) and builds its config.
    Errors about the settings, parameters and seed name `source` and `key_name(key)` (e.g. a
    CLI option); errors in a sample file name that file and `run <i>: <column>`.
    """
    job_material = load_material(material, measured=())  # a run needs the physics alone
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
        return Job(job_material, params, _seed(row_seed, samples, f"run {run}: seed"), config)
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
    return Job(job_material, params, _seed(seed, source, key_name("seed")), config)


@dataclass(frozen=True)
class BulkTest:
    """What differs between the bulk tests that share this stage (heap, drum): the protocol
    `runner(material, parameters, seed, config, log=, snapshot_dir=)`, the run-cache key of a
    prepared job, the settings -> config builder of `prepare`, the result-file reader of the
    cache, where progress lines go unless the caller says (the test's logger) and the result's
    settings key."""

    runner: Callable
    key: Callable[[Job], str]
    make_config: Callable
    reader: Callable
    log: Callable[[str], None]
    #: where a result records its settings (heap_config, drum_config)
    config_key: str


def run_or_reuse(
    test: BulkTest,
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
    """Validate the inputs (see `prepare`), then return the result mapping of a run of `test`:
    from the run cache `cache_dir` when it holds this run (docs/heap_test.md, "Run cache"),
    else computed by the test's runner and stored there when it may be reused
    (`cache.reusable`). With `snapshot_dir` the run is always computed, writes its snapshot
    there and is not stored. Progress lines go to `log` (default `test.log`). Invalid input
    raises ConfigError before anything runs or is written; outcomes of the run (timeout,
    unstable, error) are returned, never raised."""
    job = prepare(
        material,
        {**settings, "snapshot": snapshot_dir is not None},
        parameters=parameters,
        seed=seed,
        samples=samples,
        run=run,
        make_config=test.make_config,
        source=source,
        key_name=key_name,
    )
    return run_cached(test, job, cache_dir, snapshot_dir, log or test.log)


def run_cached(
    test: BulkTest,
    job: Job,
    cache_dir: str | Path | None,
    snapshot_dir: str | Path | None,
    log: Callable[[str], None],
) -> dict:
    """The result of a prepared job: from the run cache when it holds the job's key (read with
    the test's reader) and fits the job's overlap threshold (`cache.fits_overlap_limit`), else
    `test.runner(material, parameters, seed, config, log=, snapshot_dir=)` and stored when
    reusable. With `snapshot_dir`: always run, never stored."""
    key = test.key(job)
    cached = cache_dir is not None and snapshot_dir is None
    if cached:
        result = cache.lookup(cache_dir, key, test.reader)
        limit = job.config.max_overlap_fraction
        if result is not None and cache.fits_overlap_limit(result, limit, test.config_key):
            log(f"finished earlier: result {key} taken from {cache_dir}")
            # What the material file calls itself may have changed; its physics has not.
            return {**result, "material": {"name": job.material.name, "path": job.material.path}}
    result = test.runner(
        job.material, job.parameters, job.seed, job.config, log=log, snapshot_dir=snapshot_dir
    )
    if cached:
        cache.store(cache_dir, key, result)
    return result
