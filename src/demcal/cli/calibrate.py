"""`demcal sample | aggregate | gl-update | gl-summary | gl-plot`: sampling and the GL filter.

Every subcommand checks all of its inputs first (ConfigError naming file, key, value and what is
allowed) and writes its outputs atomically only after everything was computed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from demcal.calibrate.grainlearning import PROPOSAL_CORRECTIONS, FilterSettings, run_iteration
from demcal.calibrate.sampling import METHODS, draw_samples, samples_frame
from demcal.calibrate.state import build_state, read_state, state_mixture
from demcal.calibrate.summary import summarize, summary_markdown
from demcal.calibrate.tables import aggregate, read_table, write_table
from demcal.errors import ConfigError
from demcal.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from demcal.parameters import PARAMETERS

ARGS = "<command line>"


def _material(path: str):
    from demcal.materials import load_material

    return load_material(path)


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
    material = _material(args.material)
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
    return material, ranges, states, tables


def cmd_sample(args) -> int:
    material = _material(args.material)
    ranges = (
        material.surrogate_ranges
        if args.surrogate_ranges
        else _attempt_ranges(material, args.attempt)
    )
    _require(args.method in METHODS, "--method", args.method, f"one of {', '.join(METHODS)}")
    _require(args.n >= 1, "--n", args.n, "an integer >= 1")
    values = draw_samples(ranges, args.method, args.n, args.seed, args.scramble)
    write_text_atomic(args.out, samples_frame(values, args.packing_seed).to_csv(index=False))
    return 0


def cmd_aggregate(args) -> int:
    write_table(args.out, aggregate(args.samples, args.results))
    return 0


def cmd_gl_update(args) -> int:
    material = _material(args.material)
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
        0.0 < args.sigma_min < args.sigma_max,
        "--sigma-min/--sigma-max",
        (args.sigma_min, args.sigma_max),
        "0 < sigma_min < sigma_max",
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
    csv = samples_frame(result.next_samples, args.packing_seed).to_csv(index=False)
    write_text_atomic(args.out_samples, csv)
    write_json_atomic(args.out_state, state)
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
