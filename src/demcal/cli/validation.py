"""`demcal validation-table`: candidates + their replicate runs -> verdict (every method)."""

from __future__ import annotations

import argparse

from demcal.io import write_json_atomic, write_text_atomic


def cmd_validation_table(args) -> int:
    from demcal.tables import read_table
    from demcal.validation import read_candidates, validation_table

    candidates = read_candidates(args.candidates)
    table = read_table(args.table)
    frame, summary = validation_table(
        candidates,
        table,
        args.target,
        args.tolerance,
        args.method,
        args.table,
        drum_target=args.drum_target,
    )
    summary = {
        **{k: v for k, v in summary.items() if k != "rows"},
        "study": args.study,
        "round": args.round,
        "scale": args.scale,
        "candidates_file": str(args.candidates),
        "table": str(args.table),
        "rows": summary["rows"],
    }
    write_text_atomic(args.out_csv, frame.to_csv(index=False))
    write_json_atomic(args.out_json, summary)
    print(
        f"{args.method}: {summary['n_valid']} of {summary['n_candidates']} valid "
        f"({summary['replicates']} replicates each; hit rate {summary['hit_rate']:.0%})"
    )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "validation-table",
        help="join candidates with their replicate DEM runs: valid when every replicate is ok "
        "and the replicate mean is within the tolerance",
    )
    p.add_argument("--candidates", required=True, help="candidates CSV (candidate, parameters)")
    p.add_argument("--table", required=True, help="AoR table of the replicate runs")
    p.add_argument("--target", type=float, required=True, help="target AoR at this scale (deg)")
    p.add_argument("--tolerance", type=float, required=True, help="degrees")
    p.add_argument(
        "--drum-target",
        type=float,
        default=None,
        metavar="DEG",
        help="also validate the drum runs of the table (heap + drum study): valid only when "
        "both tests of every replicate are ok and both means are within the tolerance",
    )
    p.add_argument("--method", required=True, help="grainlearning, nn, rf or reference")
    p.add_argument("--study", default=None, help="e.g. gl_default or surrogate")
    p.add_argument("--round", type=int, default=None, help="active-learning round")
    p.add_argument("--scale", type=float, default=None, help="heap size factor of the runs")
    p.add_argument("--out-csv", required=True)
    p.add_argument("--out-json", required=True)
    p.set_defaults(func=cmd_validation_table)
