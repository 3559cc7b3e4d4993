"""Surrogate subcommands: train-nn, train-rf, candidates.

Each command parses, calls one stage function of `demcal.surrogate.stages` and writes its
outputs (atomically). Option defaults, ranges and help texts come from the `surrogate:` section
of the config schema (`demcal.surrogate.settings`); every input is checked before anything is
written.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from demcal.errors import ConfigError
from demcal.io import write_json_atomic, write_text_atomic
from demcal.materials.measurements import OBSERVABLES
from demcal.schemas import check, load, section
from demcal.surrogate.settings import (
    CLI,
    CandidateSettings,
    NNSettings,
    RFSettings,
    option_name,
)

TYPES = {"integer": int, "number": float, "string": str}


def _add_setting(parser, field: str, key: str, default_text: str | None = None) -> None:
    """One option for a settings field, typed, defaulted and described by its schema key."""
    spec = section("surrogate")["properties"][key]
    description = " ".join(spec.get("description", "").split())
    default = spec.get("default")
    if spec["type"] == "boolean":
        parser.add_argument(
            option_name(field),
            action=argparse.BooleanOptionalAction,
            default=default,
            help=f"{description} (config key surrogate.{key}; default {default})",
        )
        return
    shown = default_text or str(default)
    parser.add_argument(
        option_name(field),
        dest=field,
        type=TYPES[spec["type"]],
        choices=spec.get("enum"),
        default=None if default_text else default,
        metavar=field.upper() if "enum" not in spec else None,
        help=f"{description} (config key surrogate.{key}; default {shown})",
    )


def _settings(cls, args, **context):
    values = {field: getattr(args, field) for field in cls.schema_keys(**context)}
    return cls.from_values(values, CLI, **context)


def _check_seed(value: int, option: str) -> int:
    check(value, load("config")["properties"]["seed"], CLI, lambda _key: option)
    return value


def _check_threads(value: int) -> int:
    spec = section("surrogate")["properties"]["train_threads"]
    check(value, spec, CLI, lambda _key: "--threads")
    return value


def _distinct_outputs(args, keys: list[str]) -> None:
    seen: dict[str, str] = {}
    for key in keys:
        path = str(Path(getattr(args, key.strip("-").replace("-", "_"))).resolve())
        if path in seen:
            raise ConfigError(CLI, key, path, f"a path different from {seen[path]}")
        seen[path] = key


def _material(path):
    from demcal.materials import load_material

    return load_material(path)


def _train(kind: str, cls, args) -> int:
    from demcal.surrogate.stages import train

    settings = _settings(cls, args)
    _check_seed(args.seed, "--seed")
    _check_threads(args.threads)
    _distinct_outputs(args, ["--out-model", "--out-metrics"])
    trained = train(
        kind,
        _material(args.material),
        settings,
        tables=args.tables,
        train_only_tables=args.train_only_tables,
        seed=args.seed,
        threads=args.threads,
        observable=args.observable,
    )
    trained.save(args.out_model)
    write_json_atomic(args.out_metrics, trained.metrics)
    m = trained.metrics
    print(
        f"{trained.label}: test MAE {m['test_mae']:.3f} deg, RMSE {m['test_rmse']:.3f} deg "
        f"({m['training_rows']} train / {m['validation_rows']} validation / "
        f"{m['test_rows']} test rows, {m['training_time']:.1f} s)"
    )
    return 0


def cmd_train_nn(args) -> int:
    return _train("nn", NNSettings, args)


def cmd_train_rf(args) -> int:
    return _train("rf", RFSettings, args)


def cmd_candidates(args) -> int:
    from demcal.surrogate.stages import candidates

    settings = _settings(CandidateSettings, args, kind=args.kind)
    _check_seed(args.packing_seed, "--packing-seed")
    _check_threads(args.threads)
    _distinct_outputs(args, ["--out-candidates", "--out-samples", "--out-json"])
    for option, value in (
        ("--drum-target", args.drum_target),
        ("--drum-seed-noise", args.drum_seed_noise),
    ):
        if value is not None and args.drum_model is None:
            raise ConfigError(CLI, option, value, "given only with --drum-model")
    if args.drum_seed_noise is not None:
        spec = section("grainlearning")["properties"]["drum_noise"]
        check(args.drum_seed_noise, spec, CLI, lambda _key: "--drum-seed-noise")
    result = candidates(
        _material(args.material),
        args.model,
        settings,
        target=args.target,
        packing_seed=args.packing_seed,
        exclude_tables=args.exclude_tables,
        failure_tables=args.failure_tables,
        threads=args.threads,
        drum_model_path=args.drum_model,
        drum_target=args.drum_target,
        drum_seed_noise=args.drum_seed_noise,
    )
    write_text_atomic(args.out_candidates, result.candidates.to_csv(index=False))
    write_text_atomic(args.out_samples, result.samples.to_csv(index=False))
    write_json_atomic(args.out_json, result.summary)
    s = result.summary
    print(
        f"{s['method']} grid {s['grid_points_per_parameter']}^4 = {s['grid_size']} in "
        f"{s['grid_time']:.1f} s; {s['selected']} candidates ({s['rule']} rule, threshold "
        f"{s['threshold_used']:.4g}, fallback {s['fallback']}); predicted hit rate "
        f"{s['predicted_hit_rate']:.0%}"
    )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the surrogate subcommands to the `demcal` parser."""
    threads_default = section("surrogate")["properties"]["train_threads"]["default"]

    def training(name: str, help_text: str, cls, func) -> None:
        p = subparsers.add_parser(name, help=help_text)
        p.add_argument("--material", required=True, help="material YAML file")
        p.add_argument(
            "--tables",
            nargs="+",
            required=True,
            help="AoR tables split into train / validation / test parts (training design, "
            "GrainLearning runs); failed rows are excluded and reported",
        )
        p.add_argument(
            "--train-only-tables",
            nargs="*",
            default=[],
            help="AoR tables whose ok rows always train, never held out (active learning: "
            "validation runs of earlier rounds)",
        )
        p.add_argument("--seed", type=int, required=True, help="split and model seed")
        p.add_argument(
            "--observable",
            choices=OBSERVABLES,
            default=OBSERVABLES[0],
            help="the AoR the model learns: the heap's, or the drum's in a two-test study "
            "(tables with drum columns; default %(default)s)",
        )
        p.add_argument(
            "--threads",
            type=int,
            default=threads_default,
            help=f"worker processes (default surrogate.train_threads = {threads_default})",
        )
        for field, key in cls.KEYS.items():
            _add_setting(p, field, key)
        p.add_argument("--out-model", required=True)
        p.add_argument("--out-metrics", required=True)
        p.set_defaults(func=func)

    training(
        "train-nn",
        "NN surrogate: architecture search, ensemble of the best, test error",
        NNSettings,
        cmd_train_nn,
    )
    training("train-rf", "random-forest surrogate, test error", RFSettings, cmd_train_rf)

    p = subparsers.add_parser(
        "candidates", help="grid prediction + K distinct candidates likely to validate"
    )
    p.add_argument("--material", required=True, help="material YAML file")
    p.add_argument("--kind", required=True, choices=("nn", "rf"))
    p.add_argument("--model", required=True, help="model file of train-nn or train-rf")
    p.add_argument(
        "--target",
        type=float,
        default=None,
        help="target AoR in degrees (default: the material's measured_aor)",
    )
    _add_setting(
        p, "grid_points", "nn_grid_points", "surrogate.nn_grid_points or rf_grid_points by --kind"
    )
    for field, key in CandidateSettings.KEYS.items():
        _add_setting(p, field, key)
    p.add_argument(
        "--drum-model",
        default=None,
        help="two-test calibration: a model trained with --observable drum_aor; every "
        "candidate must then meet the drum target too",
    )
    p.add_argument(
        "--drum-target",
        type=float,
        default=None,
        help="drum AoR target in degrees (default: the material's measurements.drum_aor)",
    )
    p.add_argument(
        "--drum-seed-noise",
        type=float,
        default=None,
        help="seed std of the drum AoR in degrees (default grainlearning.drum_noise = "
        f"{section('grainlearning')['properties']['drum_noise']['default']})",
    )
    p.add_argument(
        "--exclude-tables",
        nargs="*",
        default=[],
        help="AoR tables of points validated before (candidates keep --min-distance away)",
    )
    p.add_argument(
        "--failure-tables",
        nargs="*",
        default=[],
        help="AoR tables (ok and failed runs) to fit the failure classifier on "
        "(none: no classifier)",
    )
    p.add_argument(
        "--packing-seed",
        type=int,
        required=True,
        help="packing seed of replicate 0 (replicate r gets P + r); also seeds the classifier",
    )
    p.add_argument(
        "--threads",
        type=int,
        default=threads_default,
        help=f"RF prediction threads (default surrogate.train_threads = {threads_default})",
    )
    p.add_argument("--out-candidates", required=True)
    p.add_argument("--out-samples", required=True)
    p.add_argument("--out-json", required=True)
    p.set_defaults(func=cmd_candidates)
