"""`demcal refine-samples | check-samples | posterior-check`: the posterior's refinement waves
and its predictive check (demcal.posterior.refine, docs/posterior.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from demcal import schemas
from demcal.io import write_json_atomic, write_text_atomic

#: CLI option of each posterior setting these commands take (the key named in a ConfigError)
OPTIONS = {
    "wave_draws": "--n",
    "wave_reference_draws": "--n-reference",
    "implausibility_cut": "--implausibility-cut",
    "check_draws": "--n",
}


def _read(document_path, draws_path=None):
    """A posterior document and (optionally) its draws with predictions."""
    import json

    import pandas as pd

    document = json.loads(Path(document_path).read_text())
    draws = None if draws_path is None else pd.read_csv(draws_path)
    return document, draws


def _write_pair(samples, predictions, samples_path, predictions_path) -> None:
    write_text_atomic(samples_path, samples.to_csv(index=False))
    write_text_atomic(predictions_path, predictions.to_csv(index=False))


def cmd_refine_samples(args) -> int:
    from demcal.posterior.refine import refine_samples

    keys = ("wave_draws", "wave_reference_draws", "implausibility_cut")
    given = {"wave_draws": args.n, "wave_reference_draws": args.n_reference,
             "implausibility_cut": args.implausibility_cut}  # fmt: skip
    settings = schemas.check_section("posterior", given, "command line", OPTIONS.get)
    document, draws = _read(args.posterior, args.draws)
    files, info = refine_samples(
        document, draws, *(settings[k] for k in keys), args.seed,
        (args.packing_seed, args.reference_packing_seed),
    )  # fmt: skip
    _write_pair(*files["calibration"], args.out_samples, args.out_predictions)
    _write_pair(*files["reference"], args.out_reference_samples, args.out_reference_predictions)
    print(
        f"wave: {info['points']} points among {info['plausible_draws']} plausible of "
        f"{info['draws']} draws, {info['reference_points']} also at the reference scale"
    )
    return 0


def cmd_check_samples(args) -> int:
    from demcal.posterior.refine import check_samples

    n = schemas.check_section("posterior", {"check_draws": args.n}, "command line", OPTIONS.get)[
        "check_draws"
    ]
    _, draws = _read(args.posterior, args.draws)
    samples, predictions = check_samples(draws, n, args.seed, args.packing_seed)
    _write_pair(samples, predictions, args.out_samples, args.out_predictions)
    return 0


def cmd_posterior_check(args) -> int:
    import json

    import pandas as pd

    from demcal.posterior.refine import check, measured_value, wave_history

    tolerance = schemas.check_section(
        "reference", {"tolerance": args.tolerance}, "command line", lambda k: "--tolerance"
    )["tolerance"]
    document, _ = _read(args.posterior)
    result = {"format": "demcal-posterior-check/1", "status": "computed"}
    if document.get("status") is not None:
        result = {**result, "status": document["status"], "reason": document.get("reason")}
    elif args.predictions is not None:
        result.update(
            check(
                pd.read_csv(args.predictions),
                pd.read_csv(args.table),
                measured_value(document),
                tolerance,
                args.scale,
            )  # fmt: skip
        )
    else:
        result["status"] = "no runs (posterior.check_draws is 0)"
    if args.wave_posteriors:
        posteriors = [json.loads(Path(p).read_text()) for p in args.wave_posteriors]
        checks = [json.loads(Path(p).read_text()) for p in args.waves]
        result["waves"] = wave_history(posteriors, checks)
    write_json_atomic(args.out, result)
    print(f"posterior check ({args.scale} scale): {result.get('reason', result['status'])}")
    return 0


def register(subparsers) -> None:
    default = schemas.defaults("posterior")
    fmt = argparse.ArgumentDefaultsHelpFormatter

    def posterior_inputs(p, draws=True):
        p.add_argument("--posterior", required=True, type=Path, help="posterior document")
        if draws:
            p.add_argument(
                "--draws", required=True, type=Path, help="its draws with predictions (CSV)"
            )

    p = subparsers.add_parser(
        "refine-samples",
        help="a refinement wave's sample files: points spread over the posterior",
        description="Choose a refinement wave's points among a posterior's plausible draws "
        "(spread over its long directions) and write their sample files and predictions.",
        formatter_class=fmt,
    )
    posterior_inputs(p)
    p.add_argument("--n", type=int, default=default["wave_draws"], help="calibration-scale runs")
    p.add_argument(
        "--n-reference", type=int, default=default["wave_reference_draws"],
        help="of them, also run at the reference scale",
    )  # fmt: skip
    p.add_argument("--implausibility-cut", type=float, default=default["implausibility_cut"])
    p.add_argument("--seed", type=int, default=0, help="seed of the spread's tie-breaking")
    p.add_argument("--packing-seed", type=int, required=True, help="first calibration seed")
    p.add_argument("--reference-packing-seed", type=int, required=True)
    for name in ("samples", "predictions", "reference-samples", "reference-predictions"):
        p.add_argument(f"--out-{name}", required=True, type=Path)
    p.set_defaults(func=cmd_refine_samples)

    p = subparsers.add_parser(
        "check-samples",
        help="the posterior predictive check's sample file: random posterior draws",
        formatter_class=fmt,
    )
    posterior_inputs(p)
    p.add_argument("--n", type=int, default=default["check_draws"], help="draws to rerun")
    p.add_argument("--seed", type=int, default=0, help="seed of the random choice")
    p.add_argument("--packing-seed", type=int, required=True, help="first packing seed")
    p.add_argument("--out-samples", required=True, type=Path)
    p.add_argument("--out-predictions", required=True, type=Path)
    p.set_defaults(func=cmd_check_samples)

    p = subparsers.add_parser(
        "posterior-check",
        help="runs at posterior points against the predictions made for them",
        description="Compare heap runs at posterior points with the error model's predictions "
        "(a refinement wave at the calibration scale, or the predictive check at the "
        "reference scale), optionally with the waves' history.",
        formatter_class=fmt,
    )
    posterior_inputs(p, draws=False)
    p.add_argument("--predictions", type=Path, help="predictions of the runs' points (CSV)")
    p.add_argument("--table", type=Path, help="the AoR table of their runs")
    p.add_argument("--scale", choices=("calibration", "reference"), required=True)
    p.add_argument("--tolerance", type=float, default=schemas.defaults("reference")["tolerance"])
    p.add_argument("--wave-posteriors", nargs="*", default=[], type=Path)
    p.add_argument("--waves", nargs="*", default=[], type=Path, help="the waves' checks")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(func=cmd_posterior_check)
