"""`demcal sample | aggregate | gl-update | gl-summary | gl-plot`: sampling and the GL filter.

Every subcommand checks all of its inputs first (ConfigError naming file, key, value and what is
allowed) and writes its outputs atomically only after everything was computed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from demcal.calibrate.grainlearning import PROPOSAL_CORRECTIONS, FilterSettings, run_iteration
from demcal.calibrate.sampling import METHODS, draw_samples, write_sample_file
from demcal.calibrate.state import build_state, read_state, state_mixture
from demcal.calibrate.summary import summarize, summary_markdown
from demcal.calibrate.tables import aggregate, read_table, write_table
from demcal.errors import ConfigError, ResultFileError
from demcal.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from demcal.materials import load_material
from demcal.parameters import PARAMETERS

ARGS = "<command line>"


def _attempt_ranges(material, name: str):
    if name not in material.attempts:
        raise ConfigError(
            material.path,
            "calibration_attempts",
            name,
            f"one of the attempts {', '.join(material.attempts)}",
        )
    return material.attempts[name]


def _require(ok: bool, key: str, value: object, allowed: str) -> None:
    if not ok:
        raise ConfigError(ARGS, key, value, allowed)


def _check_within(table, ranges, path) -> None:
    """Every row of a table must lie in the attempt's box (else the wrong attempt was named)."""
    theta = table[list(PARAMETERS)].to_numpy(dtype=float)
    slack = 1e-12 * np.maximum(1.0, np.abs(ranges.upper_array))
    outside = np.any(
        (theta < ranges.lower_array - slack) | (theta > ranges.upper_array + slack), axis=1
    )
    if outside.any():
        i = int(np.argmax(outside))
        raise ConfigError(
            path,
            f"run {i} parameters",
            theta[i].tolist(),
            f"inside the attempt ranges {ranges.as_dict()}",
        )


def _studies(args):
    """Material, ranges, states and tables of gl-summary / gl-plot, cross-checked."""
    material = load_material(args.material)
    ranges = _attempt_ranges(material, args.attempt)
    _require(
        len(args.states) == len(args.tables),
        "--states/--tables",
        f"{len(args.states)} states, {len(args.tables)} tables",
        "one table per state",
    )
    states = [read_state(p) for p in args.states]
    for k, (state, path) in enumerate(zip(states, args.states, strict=True)):
        if state["iteration"] != k or state["attempt"] != args.attempt:
            raise ConfigError(
                path,
                "iteration/attempt",
                (state["iteration"], state["attempt"]),
                f"iteration {k} of attempt {args.attempt!r} (states in order)",
            )
    tables = [read_table(p) for p in args.tables]
    for state, table, path in zip(states, tables, args.tables, strict=True):
        if state["runs"] != table["run"].tolist():
            raise ConfigError(
                path,
                "run",
                f"{len(table)} rows",
                f"the {len(state['runs'])} runs of state iteration "
                f"{state['iteration']} (tables in iteration order)",
            )
    return material, ranges, states, tables


def cmd_sample(args) -> int:
    material = load_material(args.material)
    ranges = (
        material.surrogate_ranges
        if args.surrogate_ranges
        else _attempt_ranges(material, args.attempt)
    )
    _require(args.method in METHODS, "--method", args.method, f"one of {', '.join(METHODS)}")
    _require(args.n >= 1, "--n", args.n, "an integer >= 1")
    values = draw_samples(ranges, args.method, args.n, args.seed, args.scramble)
    write_sample_file(args.out, values, args.packing_seed)
    return 0


def cmd_aggregate(args) -> int:
    try:
        table = aggregate(args.samples, args.results)
    except ResultFileError as exc:
        bad = next((r for r in args.results if str(r) in str(exc)), "<the file named above>")
        raise ResultFileError(
            f"{exc}. The table was not written. To redo that run, delete the file and rebuild "
            f"the table and what follows from it: rm {bad} && snakemake --cores 2 "
            f"--forcerun {args.out}"
        ) from None
    write_table(args.out, table)
    return 0


def cmd_gl_update(args) -> int:
    material = load_material(args.material)
    ranges = _attempt_ranges(material, args.attempt)
    k = args.iteration
    _require(k >= 0, "--iteration", k, "an integer >= 0")
    _require(
        len(args.tables) == k + 1,
        "--tables",
        f"{len(args.tables)} files",
        f"the tables of iterations 0..{k} ({k + 1} files)",
    )
    _require(0.0 < args.ess_target <= 1.0, "--ess-target", args.ess_target, "0 < value <= 1")
    _require(
        0.0 < args.sigma_min < args.sigma_max < np.inf,
        "--sigma-min/--sigma-max",
        (args.sigma_min, args.sigma_max),
        "0 < sigma_min < sigma_max < inf",
    )
    _require(args.sigma_tol > 0.0, "--sigma-tol", args.sigma_tol, "a number > 0")
    _require(
        args.max_components >= 0,
        "--max-components",
        args.max_components,
        "an integer >= 0 (0 = N/10)",
    )
    _require(
        args.proposal_correction in PROPOSAL_CORRECTIONS,
        "--proposal-correction",
        args.proposal_correction,
        f"one of {', '.join(PROPOSAL_CORRECTIONS)}",
    )
    _require(args.n_next >= 1, "--n-next", args.n_next, "an integer >= 1")
    _require(
        (args.previous_state is not None) == (k > 0),
        "--previous-state",
        args.previous_state,
        "the state of iteration K-1 exactly when K > 0",
    )
    previous = None
    if args.previous_state is not None:
        previous = read_state(args.previous_state)
        if (
            previous["iteration"] != k - 1
            or previous["attempt"] != args.attempt
            or previous["ranges"] != ranges.as_dict()
        ):
            raise ConfigError(
                args.previous_state,
                "iteration/attempt/ranges",
                (previous["iteration"], previous["attempt"], previous["ranges"]),
                f"iteration {k - 1} of attempt {args.attempt!r} with ranges {ranges.as_dict()}",
            )
    table = read_table(args.tables[k])
    _check_within(table, ranges, args.tables[k])
    # ESS >= 1/N for any sigma: a target at or below 1/N can never be met from above, and sigma
    # would collapse to sigma_min on the first iteration.
    _require(
        args.ess_target > 1.0 / len(table),
        "--ess-target",
        args.ess_target,
        f"> 1/N = {1.0 / len(table):.3g} for the N = {len(table)} runs of {args.tables[k]}",
    )

    settings = FilterSettings(
        ess_target=args.ess_target,
        sigma_max=args.sigma_max,
        sigma_min=args.sigma_min,
        sigma_tol=args.sigma_tol,
        max_components=args.max_components,
        proposal_correction=args.proposal_correction,
    )
    result = run_iteration(
        table[list(PARAMETERS)].to_numpy(dtype=float),
        table["aor"].to_numpy(dtype=float),
        np.array([material.measured_aor]),
        ranges,
        settings,
        args.n_next,
        args.seed,
        sigma_previous=None if previous is None else float(previous["sigma"]),
        proposal=None if previous is None else state_mixture(previous),
    )
    state = build_state(
        material=material.name,
        attempt=args.attempt,
        iteration=k,
        table_path=args.tables[k],
        table=table,
        target=material.measured_aor,
        ranges=ranges,
        settings=settings,
        result=result,
        seed=args.seed,
        packing_seed=args.packing_seed,
        next_samples_path=args.out_samples,
    )
    write_sample_file(args.out_samples, result.next_samples, args.packing_seed)
    write_json_atomic(args.out_state, state)
    if args.out_table is not None:
        write_text_atomic(args.out_table, table.assign(weight=result.weights).to_csv(index=False))
    return 0


def cmd_gl_summary(args) -> int:
    _require(args.tolerance > 0.0, "--tolerance", args.tolerance, "a number > 0 (degrees)")
    material, _, states, tables = _studies(args)
    summary = summarize(
        states,
        tables,
        material.measured_aor,
        args.tolerance,
        material=material.name,
        attempt=args.attempt,
    )
    markdown = summary_markdown(summary)
    write_json_atomic(args.out_json, summary)
    write_text_atomic(args.out_md, markdown)
    return 0


def cmd_gl_plot(args) -> int:
    from demcal.report.gl_figures import FIGURE_NAMES, render_figures

    material, ranges, states, tables = _studies(args)
    figures = render_figures(
        states, tables, material.measured_aor, ranges, title=f"{material.name} / {args.attempt}"
    )
    for name in FIGURE_NAMES:
        write_bytes_atomic(Path(args.out_dir) / name, figures[name])
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the sampling and GrainLearning subcommands to the `demcal` parser."""
    p = subparsers.add_parser("sample", help="write a sample file over a material's ranges")
    p.add_argument("--material", required=True)
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--attempt", help="name of a calibration attempt of the material")
    which.add_argument(
        "--surrogate-ranges", action="store_true", help="use the material's surrogate_ranges"
    )
    p.add_argument("--method", required=True, help=f"one of {', '.join(METHODS)}")
    p.add_argument("--n", type=int, required=True, help="number of samples")
    p.add_argument("--seed", type=int, required=True, help="sampler seed")
    p.add_argument(
        "--packing-seed", type=int, required=True, help="packing seed of run 0 (run i gets P + i)"
    )
    p.add_argument("--scramble", action="store_true", help="scrambled Halton (seeded)")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_sample)

    p = subparsers.add_parser("aggregate", help="join a sample file with its run results")
    p.add_argument("--samples", required=True)
    p.add_argument("--results", nargs="+", required=True, help="result files in run order")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_aggregate)

    p = subparsers.add_parser("gl-update", help="one GrainLearning iteration on table K")
    p.add_argument("--material", required=True)
    p.add_argument("--attempt", required=True)
    p.add_argument("--iteration", type=int, required=True)
    p.add_argument("--tables", nargs="+", required=True, help="tables of iterations 0..K")
    p.add_argument("--previous-state", default=None)
    p.add_argument("--ess-target", type=float, default=0.3)
    p.add_argument("--sigma-max", type=float, default=1e6)
    p.add_argument("--sigma-min", type=float, default=1e-12)
    p.add_argument("--sigma-tol", type=float, default=1e-3)
    p.add_argument("--max-components", type=int, default=0, help="0 = round(N/10)")
    p.add_argument(
        "--proposal-correction", default="none", help=f"one of {', '.join(PROPOSAL_CORRECTIONS)}"
    )
    p.add_argument("--n-next", type=int, required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--packing-seed", type=int, required=True)
    p.add_argument("--out-state", required=True)
    p.add_argument("--out-samples", required=True)
    p.add_argument(
        "--out-table",
        default=None,
        help="optional: table K with its posterior weight per run (CSV)",
    )
    p.set_defaults(func=cmd_gl_update)

    for name, helptext in (
        ("gl-summary", "best combinations and posterior of one study"),
        ("gl-plot", "figures of one study"),
    ):
        p = subparsers.add_parser(name, help=helptext)
        p.add_argument("--material", required=True)
        p.add_argument("--attempt", required=True)
        p.add_argument("--states", nargs="+", required=True)
        p.add_argument("--tables", nargs="+", required=True)
        if name == "gl-summary":
            p.add_argument("--tolerance", type=float, default=1.0, help="degrees")
            p.add_argument("--out-json", required=True)
            p.add_argument("--out-md", required=True)
            p.set_defaults(func=cmd_gl_summary)
        else:
            p.add_argument("--out-dir", required=True)
            p.set_defaults(func=cmd_gl_plot)
