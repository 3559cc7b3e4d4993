"""`demcal reference-candidates | reference-verdict`: one round of the reference-scale stage;
`demcal check-scale-samples`: the sample file of the direct check at a large scale."""

from __future__ import annotations

import argparse
from pathlib import Path

from demcal import schemas
from demcal.cli.calibrate import observables_option
from demcal.cli.posterior import target_scale, target_scale_option
from demcal.io import write_json_atomic, write_text_atomic

#: CLI option of each setting (also the key named in a ConfigError).
OPTIONS = {
    "scale_slope": "--scale-slope",
    "combinations": "--combinations",
    "replicates": "--replicates",
    "required": "--required",
    "spare": "--spare",
    "tolerance": "--tolerance",
    "min_distance": "--min-distance",
}


def _settings(args) -> dict:
    """The reference settings of the command line, checked against the config schema."""
    given = {k: getattr(args, k) for k in OPTIONS if getattr(args, k, None) is not None}
    settings = schemas.check_section("reference", given, "command line", OPTIONS.get)
    heap = {"size_factor": args.calibration_scale, "reference_scale": args.reference_scale}
    schemas.check_section("heap", heap, "command line", {"size_factor": "--calibration-scale"}.get)
    if getattr(args, "scale_slope_std", None) is not None:
        checked = schemas.check_section(
            "posterior", {"scale_slope_std": args.scale_slope_std}, "command line",
            {"scale_slope_std": "--scale-slope-std"}.get,
        )  # fmt: skip
        settings["scale_slope_std"] = checked["scale_slope_std"]
    return settings | {
        "calibration_scale": args.calibration_scale,
        "reference_scale": args.reference_scale,
    }


def cmd_candidates(args) -> int:
    from demcal.materials import load_material
    from demcal.scale import plan_round

    settings = _settings(args)
    material = load_material(args.material)
    settings["target_scale"] = target_scale(args, material)
    candidates, samples = plan_round(
        material,
        args.validations,
        args.tables,
        args.previous,
        args.round,
        settings,
        args.packing_seed,
        args.observables,
    )
    write_text_atomic(args.out_candidates, candidates.to_csv(index=False))
    write_text_atomic(args.out_samples, samples.to_csv(index=False))
    return 0


def cmd_verdict(args) -> int:
    from demcal.materials import load_material
    from demcal.scale import judge_round

    settings = _settings(args)
    material = load_material(args.material)
    settings["target_scale"] = target_scale(args, material)
    verdict = judge_round(
        material,
        args.candidates,
        args.table,
        args.previous,
        args.calibration_tables,
        args.round,
        settings,
        args.observables,
    )
    write_json_atomic(args.out, verdict)
    valid = verdict["validation"]["n_valid"]
    print(
        f"round {args.round}: {valid} of {len(verdict['combinations'])} combinations valid at "
        f"f = {settings['target_scale']:g} ({verdict['valid_so_far']} so far, "
        f"{'converged' if verdict['converged'] else 'not converged'})"
    )
    return 0


def cmd_check_samples(args) -> int:
    from demcal.scale.check import plan_check

    given = {"combinations": args.combinations, "replicates": args.replicates}
    checked = schemas.check_section(
        "check_scale", given, "command line", {k: f"--{k}" for k in given}.get
    )
    samples = plan_check(
        args.references, checked["combinations"], checked["replicates"], args.packing_seed
    )
    write_text_atomic(args.out, samples.to_csv(index=False))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    heap = schemas.defaults("heap")
    ref = schemas.defaults("reference")

    def common(p, names):
        p.add_argument("--material", required=True, type=Path, help="material YAML file")
        p.add_argument("--round", type=int, required=True, help="round index j >= 0")
        p.add_argument("--previous", nargs="*", default=[], help="round files 0..j-1 (in order)")
        p.add_argument("--calibration-scale", type=float, default=heap["size_factor"])
        p.add_argument("--reference-scale", type=float, default=heap["reference_scale"])
        target_scale_option(p)
        for name in names:
            kind = type(ref[name])
            p.add_argument(OPTIONS[name], type=kind, default=ref[name], dest=name)
        observables_option(p)

    p = subparsers.add_parser(
        "reference-candidates",
        help="combinations of one reference-scale round and their sample file",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    common(
        p,
        [
            "scale_slope", "combinations", "required", "spare", "replicates", "tolerance",
            "min_distance",
        ],
    )  # fmt: skip
    p.add_argument(
        "--scale-slope-std",
        type=float,
        default=schemas.defaults("posterior")["scale_slope_std"],
        help="std of the scale-law slope b (the offset model's prior, as in the posterior)",
    )
    p.add_argument(
        "--validations", nargs="+", required=True, help="cheap-scale validation JSONs (the pool)"
    )
    p.add_argument(
        "--tables",
        nargs="*",
        default=[],
        help="cheap-scale AoR tables: their single runs fill up the pool",
    )
    p.add_argument("--packing-seed", type=int, required=True, help="seed of replicate 0")
    p.add_argument("--out-candidates", required=True)
    p.add_argument("--out-samples", required=True)
    p.set_defaults(func=cmd_candidates)

    p = subparsers.add_parser(
        "reference-verdict",
        help="verdict, measured offsets and next target of one reference-scale round",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    common(p, ["required", "tolerance"])
    p.add_argument("--candidates", required=True, help="candidates CSV of the round")
    p.add_argument("--table", required=True, help="AoR table of the round's runs")
    p.add_argument(
        "--calibration-tables", nargs="+", required=True, help="every cheap-scale AoR table"
    )
    p.add_argument("--out", required=True, help="round file (JSON)")
    p.set_defaults(func=cmd_verdict)

    check = schemas.defaults("check_scale")
    p = subparsers.add_parser(
        "check-scale-samples",
        help="the combinations to check directly at a large scale, and their sample file",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--references", nargs="+", required=True, help="the reference round files")
    p.add_argument("--combinations", type=int, default=check["combinations"])
    p.add_argument("--replicates", type=int, default=check["replicates"])
    p.add_argument("--packing-seed", type=int, required=True, help="seed of run 0")
    p.add_argument("--out", required=True, help="sample file (CSV)")
    p.set_defaults(func=cmd_check_samples)
