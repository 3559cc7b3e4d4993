"""Surrogate subcommands: train-nn, train-rf, candidates, validation-table, compare,
surrogate-plot. Every input is checked before anything is written; outputs are atomic."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.errors import ConfigError
from demcal.io import write_json_atomic, write_text_atomic
from demcal.parameters import PARAMETERS

CLI = "<command line>"


def _int_in(value: int, key: str, lo: int, hi: int | None = None) -> int:
    if value < lo or (hi is not None and value > hi):
        raise ConfigError(CLI, key, value, f"an integer in [{lo}, {hi if hi else 'inf'}]")
    return value


def _float_in(value: float, key: str, lo: float, hi: float = np.inf, lo_open: bool = True) -> float:
    bad = not np.isfinite(value) or value > hi or (value <= lo if lo_open else value < lo)
    if bad:
        raise ConfigError(CLI, key, value, f"a number in {'(' if lo_open else '['}{lo}, {hi}]")
    return value


def _existing(paths, key: str) -> list[Path]:
    for p in paths:
        if not Path(p).is_file():
            raise ConfigError(p, key, str(p), "an existing file")
    return [Path(p) for p in paths]


def _distinct_outputs(args, keys: list[str]) -> None:
    seen: dict[str, str] = {}
    for key in keys:
        path = str(Path(getattr(args, key.strip("-").replace("-", "_"))).resolve())
        if path in seen:
            raise ConfigError(CLI, key, path, f"a path different from {seen[path]}")
        seen[path] = key


def _material(path):
    from demcal.materials import load_material

    _existing([path], "--material")
    return load_material(path)


def _tables(args):
    return [str(p) for p in _existing(args.tables, "--tables")]


def _model_extra(material, tables) -> dict:
    ranges = material.surrogate_ranges
    return {
        "lower": list(ranges.lower),
        "upper": list(ranges.upper),
        "parameters": list(PARAMETERS),
        "material": str(material.name),
        "tables": list(tables),
    }


def _dataset_summary(data) -> dict:
    return {
        "training_rows": len(data.y_train),
        "heldout_rows": len(data.y_test),
        "rows_used": data.n_used,
        "excluded": data.excluded,
        "tables": list(data.sources),
    }


def cmd_train_nn(args) -> int:
    from demcal.surrogate.dataset import load_dataset
    from demcal.surrogate.nn import search_nn

    _int_in(args.seed, "--seed", 0, 2**31 - 1)
    _int_in(args.search_size, "--search-size", 1, 1000)
    _int_in(args.epochs, "--epochs", 1, 100_000)
    _int_in(args.batch_size, "--batch-size", 1, 1_000_000)
    _int_in(args.threads, "--threads", 1, 256)
    _float_in(args.learning_rate, "--learning-rate", 0.0, 10.0)
    _float_in(args.test_fraction, "--test-fraction", 0.0, 0.9)
    _distinct_outputs(args, ["--out-model", "--out-metrics"])
    material = _material(args.material)
    tables = _tables(args)
    data = load_dataset(tables, material.surrogate_ranges, args.seed, args.test_fraction)
    model, metrics = search_nn(
        data,
        args.search_size,
        epochs=args.epochs,
        batch_size=args.batch_size,
        seed=args.seed,
        threads=args.threads,
        learning_rate=args.learning_rate,
    )
    return _save_trained(
        args, material, tables, data, model, metrics, f"nn {model.layers}x{model.neurons}"
    )


def _save_trained(args, material, tables, data, model, metrics, label: str) -> int:
    """Write a trained surrogate and its metrics (both atomically) and print its error."""
    metrics |= {"material": str(material.name), "threads": args.threads, **_dataset_summary(data)}
    model.save(args.out_model, _model_extra(material, tables))
    write_json_atomic(args.out_metrics, metrics)
    print(
        f"{label}: held-out MAE {metrics['mae']:.3f} deg, "
        f"RMSE {metrics['rmse']:.3f} deg ({metrics['training_time']:.1f} s)"
    )
    return 0


def cmd_train_rf(args) -> int:
    from demcal.surrogate.dataset import load_dataset
    from demcal.surrogate.rf import train_rf

    _int_in(args.seed, "--seed", 0, 2**31 - 1)
    _int_in(args.n_trees, "--n-trees", 1, 100_000)
    _int_in(args.max_depth, "--max-depth", 0, 1000)
    _int_in(args.min_samples_leaf, "--min-samples-leaf", 1, 1_000_000)
    if args.cv_folds:
        _int_in(args.cv_folds, "--cv-folds", 2, 20)
    _int_in(args.threads, "--threads", 1, 256)
    _float_in(args.test_fraction, "--test-fraction", 0.0, 0.9)
    _distinct_outputs(args, ["--out-model", "--out-metrics"])
    material = _material(args.material)
    tables = _tables(args)
    data = load_dataset(tables, material.surrogate_ranges, args.seed, args.test_fraction)
    model, metrics = train_rf(
        data,
        n_trees=args.n_trees,
        max_depth=args.max_depth or None,
        min_samples_leaf=args.min_samples_leaf,
        seed=args.seed,
        threads=args.threads,
        cv_folds=args.cv_folds,
    )
    return _save_trained(args, material, tables, data, model, metrics, f"rf {args.n_trees} trees")


def cmd_candidates(args) -> int:
    from demcal.surrogate.candidates import select_candidates, validation_samples
    from demcal.surrogate.dataset import read_aor_table
    from demcal.surrogate.failures import fit_failure_model
    from demcal.surrogate.grid import evaluate_grid
    from demcal.surrogate.models import load_surrogate

    grid_points = args.grid_points or (30 if args.kind == "nn" else 38)
    _int_in(grid_points, "--grid-points", 2, 200)
    _int_in(args.k, "--k", 1, min(10_000, grid_points**4))
    _float_in(args.tolerance_fraction, "--tolerance-fraction", 0.0, 1.0)
    _float_in(args.min_distance, "--min-distance", 0.0, 2.0, lo_open=False)
    _int_in(args.replicates, "--replicates", 1, 1000)
    _int_in(args.packing_seed, "--packing-seed", 0, 2**31 - 1)
    _int_in(args.threads, "--threads", 1, 256)
    _int_in(args.keep, "--keep", args.k, 10_000_000)
    _int_in(args.chunk, "--chunk", 1, 100_000_000)
    _float_in(args.max_failure_probability, "--max-failure-probability", 0.0, 1.0)
    _distinct_outputs(args, ["--out-candidates", "--out-samples", "--out-json"])
    material = _material(args.material)
    predict, ranges, saved = load_surrogate(args.kind, args.model, args.threads)
    if not (
        np.allclose(ranges.lower, material.surrogate_ranges.lower)
        and np.allclose(ranges.upper, material.surrogate_ranges.upper)
    ):
        raise ConfigError(
            args.model,
            "lower/upper",
            ranges.as_dict(),
            f"the surrogate_ranges of {args.material}: "
            f"{material.surrogate_ranges.as_dict()} (retrain the model)",
        )
    exclude = [
        read_aor_table(p, "--exclude-tables")
        for p in _existing(args.exclude_tables, "--exclude-tables")
    ]
    failure_tables = [
        read_aor_table(p, "--failure-tables")
        for p in _existing(args.failure_tables, "--failure-tables")
    ]
    exclude_unit = (
        ranges.to_unit(pd.concat(exclude)[list(PARAMETERS)].to_numpy(dtype=float))
        if exclude
        else None
    )
    target = float(material.measured_aor)
    tolerance = args.tolerance_fraction * target
    ladder = tolerance * 2.0 ** np.arange(16)
    grid = evaluate_grid(
        predict, grid_points, target, tolerances=ladder, keep=args.keep, chunk=args.chunk
    )
    avoid, failure_info = None, None
    if failure_tables:
        failures = fit_failure_model(failure_tables, ranges, seed=args.packing_seed)
        avoid = failures.probability(grid.points()) > args.max_failure_probability
        failure_info = {
            "tables": [str(p) for p in args.failure_tables],
            "rows": failures.n_rows,
            "failed": failures.n_failed,
            "max_failure_probability": args.max_failure_probability,
            "kept_points_avoided": int(avoid.sum()),
        }
    selection = select_candidates(
        grid,
        args.k,
        tolerance,
        exclude_unit=exclude_unit,
        min_distance=args.min_distance,
        avoid=avoid,
    )
    candidates = selection.frame(ranges, args.kind)
    samples = validation_samples(candidates, args.replicates, args.packing_seed)
    summary = {
        "method": args.kind,
        "model": str(args.model),
        "material": str(material.name),
        "target": target,
        "grid_points_per_parameter": grid_points,
        "grid_size": grid.size,
        "grid_time": grid.seconds,
        "chunk": args.chunk,
        "kept": len(grid.index),
        "prediction_range": [grid.pred_min, grid.pred_max],
        "tolerance_fraction": args.tolerance_fraction,
        "base_tolerance": tolerance,
        "tolerance_used": selection.tolerance,
        "widenings": selection.widenings,
        "count_within_tolerance": grid.count_within(selection.tolerance),
        # False: the tolerance reaches past the kept points, so the pool was the kept set only
        "tolerance_complete": bool(selection.tolerance <= grid.complete_below),
        "count_within_base_tolerance": grid.count_within(tolerance),
        "eligible_after_exclusion": selection.eligible,
        "excluded_points": 0 if exclude_unit is None else len(exclude_unit),
        "min_distance": args.min_distance,
        "distinct": selection.distinct,
        "k": args.k,
        "selected": len(candidates),
        "replicates": args.replicates,
        "packing_seed": args.packing_seed,
        "failure_model": failure_info,
    }
    write_text_atomic(args.out_candidates, candidates.to_csv(index=False))
    write_text_atomic(args.out_samples, samples.to_csv(index=False))
    write_json_atomic(args.out_json, summary)
    print(
        f"{args.kind} grid {grid_points}^4 = {grid.size} in {grid.seconds:.1f} s; "
        f"{len(candidates)} candidates at tolerance {selection.tolerance:.4g} deg"
    )
    return 0


def cmd_validation_table(args) -> int:
    from demcal.surrogate.dataset import read_aor_table
    from demcal.surrogate.validation import read_candidates, validation_table

    _float_in(args.tolerance, "--tolerance", 0.0, 90.0)
    _distinct_outputs(args, ["--out-csv", "--out-json"])
    material = _material(args.material)
    candidates = read_candidates(_existing([args.candidates], "--candidates")[0])
    table = read_aor_table(args.table, "--table")
    frame, summary = validation_table(
        candidates, table, float(material.measured_aor), args.tolerance, args.table
    )
    summary |= {
        "material": str(material.name),
        "candidates_file": str(args.candidates),
        "table": str(args.table),
    }
    write_text_atomic(args.out_csv, frame.to_csv(index=False))
    write_json_atomic(args.out_json, summary)
    print(
        f"{summary['method']}: {summary['n_valid']} of {summary['n_candidates']} valid "
        f"(hit rate {summary['hit_rate']:.0%})"
    )
    return 0


def cmd_compare(args) -> int:
    from demcal.report.comparison import (
        comparison_table,
        pure_training_tables,
        read_json,
        write_comparison,
    )

    for key, paths in (
        ("--gl-summaries", args.gl_summaries),
        ("--surrogate-metrics", args.surrogate_metrics),
        ("--validations", args.validations),
        ("--training-tables", args.training_tables),
    ):
        _existing(paths, key)
    vals = [read_json(p, "--validations") for p in args.validations]
    header = []
    if args.material:
        material = _material(args.material)
        header = [
            f"# Method comparison: {material.name} (target AoR {material.measured_aor:g} deg)",
            "",
        ]
    header += [
        "DEM runs: surrogates are charged the training runs plus their own validation runs;",
        "wall time: summed DEM run wall times plus surrogate training time.",
        f"Training runs from: {', '.join(pure_training_tables(args.training_tables, vals)) or '-'}",
        "",
    ]
    table = comparison_table(
        args.gl_summaries, args.surrogate_metrics, args.validations, args.training_tables
    )
    write_comparison(table, args.out_dir, header)
    print(table.to_string(index=False))
    return 0


def cmd_surrogate_plot(args) -> int:
    from demcal.report.surrogate_figures import write_surrogate_figures

    _existing(args.metrics, "--metrics")
    _existing(args.validations, "--validations")
    for path in write_surrogate_figures(args.metrics, args.validations, args.out_dir):
        print(path)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the surrogate subcommands to the `demcal` parser."""

    def common(p, tables: bool = True):
        p.add_argument("--material", required=True, help="material YAML file")
        if tables:
            p.add_argument("--tables", nargs="+", required=True, help="AoR table CSVs (pooled)")
            p.add_argument("--seed", type=int, default=0, help="split and model seed")
            p.add_argument("--threads", type=int, default=1)
            p.add_argument(
                "--test-fraction", type=float, default=0.2, help="held-out fraction (default 0.2)"
            )

    p = subparsers.add_parser("train-nn", help="NN surrogate: architecture search + training")
    common(p)
    p.add_argument(
        "--search-size",
        type=int,
        default=10,
        help="models tried: a seeded subset of the 154 (layers 2-15 x neurons 5-15) "
        "architectures, or all plus repeats with new init seeds",
    )
    p.add_argument("--epochs", type=int, default=50)
    p.add_argument("--batch-size", type=int, default=32)
    p.add_argument("--learning-rate", type=float, default=1e-3, help="Adam step size")
    p.add_argument("--out-model", required=True)
    p.add_argument("--out-metrics", required=True)
    p.set_defaults(func=cmd_train_nn)

    p = subparsers.add_parser("train-rf", help="random-forest surrogate")
    common(p)
    p.add_argument("--n-trees", type=int, default=200)
    p.add_argument("--max-depth", type=int, default=0, help="0 = unlimited")
    p.add_argument("--min-samples-leaf", type=int, default=1)
    p.add_argument(
        "--cv-folds",
        type=int,
        default=0,
        help="k >= 2: choose max depth and leaf size by k-fold CV on the training split "
        "(default 0: no search)",
    )
    p.add_argument("--out-model", required=True)
    p.add_argument("--out-metrics", required=True)
    p.set_defaults(func=cmd_train_rf)

    p = subparsers.add_parser("candidates", help="grid prediction + K distinct candidates")
    common(p, tables=False)
    p.add_argument("--kind", required=True, choices=("nn", "rf"))
    p.add_argument("--model", required=True)
    p.add_argument(
        "--grid-points",
        type=int,
        default=0,
        help="values per parameter (default 30 for nn, 38 for rf)",
    )
    p.add_argument("--k", type=int, default=10, help="distinct candidates to select")
    p.add_argument(
        "--tolerance-fraction",
        type=float,
        default=0.001,
        help="tolerance as a fraction of the target AoR",
    )
    p.add_argument(
        "--exclude-tables",
        nargs="*",
        default=[],
        help="AoR tables of points already run (kept min-distance away)",
    )
    p.add_argument(
        "--min-distance",
        type=float,
        default=0.05,
        help="minimum distance in the unit box between candidates and to excluded",
    )
    p.add_argument(
        "--failure-tables",
        nargs="*",
        default=[],
        help="AoR tables (with failed runs) to fit a failure classifier on; grid points with "
        "P(fail) above --max-failure-probability are skipped (default: no classifier)",
    )
    p.add_argument("--max-failure-probability", type=float, default=0.5)
    p.add_argument("--replicates", type=int, default=2)
    p.add_argument("--packing-seed", type=int, default=1000)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument(
        "--keep", type=int, default=20_000, help="grid points kept (smallest |pred - target|)"
    )
    p.add_argument("--chunk", type=int, default=65_536, help="grid points per chunk")
    p.add_argument("--out-candidates", required=True)
    p.add_argument("--out-samples", required=True)
    p.add_argument("--out-json", required=True)
    p.set_defaults(func=cmd_candidates)

    p = subparsers.add_parser("validation-table", help="candidates joined with their DEM runs")
    common(p, tables=False)
    p.add_argument("--candidates", required=True)
    p.add_argument("--table", required=True, help="AoR table of the validation runs")
    p.add_argument("--tolerance", type=float, default=1.0, help="degrees")
    p.add_argument("--out-csv", required=True)
    p.add_argument("--out-json", required=True)
    p.set_defaults(func=cmd_validation_table)

    p = subparsers.add_parser("compare", help="method comparison table and figure")
    p.add_argument("--material", help="material YAML (names the material and target)")
    p.add_argument("--gl-summaries", nargs="*", default=[])
    p.add_argument("--surrogate-metrics", nargs="*", default=[])
    p.add_argument("--validations", nargs="*", default=[])
    p.add_argument(
        "--training-tables",
        nargs="*",
        default=[],
        help="AoR tables the surrogates were trained on (DEM runs they cost)",
    )
    p.add_argument("--out-dir", required=True)
    p.set_defaults(func=cmd_compare)

    p = subparsers.add_parser("surrogate-plot", help="parity and candidate figures")
    p.add_argument("--metrics", nargs="*", default=[])
    p.add_argument("--validations", nargs="*", default=[])
    p.add_argument("--out-dir", required=True)
    p.set_defaults(func=cmd_surrogate_plot)
