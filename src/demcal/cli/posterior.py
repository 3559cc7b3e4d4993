"""`demcal posterior`: the reference-scale posterior of one material from its AoR tables."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from demcal import schemas
from demcal.cli.calibrate import observables_option
from demcal.io import write_text_atomic

#: CLI option of each posterior setting (also the key named in a ConfigError).
OPTIONS = {
    "points": "--points",
    "draws": "--draws",
    "measurement_seeds": "--measurement-seeds",
    "scale_slope_std": "--scale-slope-std",
}


def target_scale_option(p: argparse.ArgumentParser) -> None:
    """--target-scale (heap.target_scale): the scale the heap AoR was measured at."""
    p.add_argument(
        "--target-scale",
        default=schemas.defaults("heap")["target_scale"],
        metavar="F",
        help="the scale the heap AoR was measured at: 'reference', a size factor, the lab "
        "heap's pedestal radius ('25mm') or 'limit' (docs/scale_transfer.md, 'Target scale')",
    )


def target_scale(args, material) -> float:
    """The target scale f of --target-scale for `material` (its d_num50 converts mm)."""
    from demcal.posterior.target import parse_target_scale

    return parse_target_scale(
        args.target_scale, material.psd.d_num50, args.reference_scale, "--target-scale"
    )


def cmd_posterior(args) -> int:
    import pandas as pd

    from demcal.materials import load_material
    from demcal.parameters import PARAMETERS
    from demcal.posterior.stage import FORMAT, NOT_COMPUTED, NotEnoughRuns
    from demcal.posterior.store import material_posterior

    given = {k: getattr(args, k) for k in OPTIONS if getattr(args, k) is not None}
    settings = schemas.check_section("posterior", given, "command line", OPTIONS.get)
    slope = schemas.check_section(
        "reference", {"scale_slope": args.scale_slope}, "command line", lambda k: "--scale-slope"
    )["scale_slope"]
    heap = {"size_factor": args.calibration_scale, "reference_scale": args.reference_scale}
    schemas.check_section("heap", heap, "command line", {"size_factor": "--calibration-scale"}.get)
    material = load_material(args.material)
    target = target_scale(args, material)
    try:
        document, draws, predictions = material_posterior(
            material,
            args.tables,
            args.reference_tables,
            {
                **settings,
                "b_std": settings["scale_slope_std"],
                "scale_slope": slope,
                "calibration_scale": args.calibration_scale,
                "reference_scale": args.reference_scale,
                "target_scale": target,
            },
            observables=args.observables or ("heap_aor",),
            seed=args.seed,
        )
    except NotEnoughRuns as exc:  # a recorded outcome: the reports say why there is none
        reason = str(exc)
        document = {"format": FORMAT, "material": material.name, "status": NOT_COMPUTED}
        write_text_atomic(args.out, json.dumps({**document, "reason": reason}, indent=1) + "\n")
        write_text_atomic(args.out_draws, ",".join(PARAMETERS) + "\n")
        print(f"posterior not computed: {reason}")
        return 0
    write_text_atomic(args.out, json.dumps(document, indent=1) + "\n")
    frame = pd.DataFrame(draws, columns=list(PARAMETERS))
    if predictions is not None:  # the error model at each draw (refinement waves, checks)
        frame = pd.concat([frame, predictions], axis=1)
    write_text_atomic(args.out_draws, frame.to_csv(index=False))
    sampling = document["sampling"]
    print(
        f"posterior at f = {target:g}: ESS {sampling['ess']:.0f}, "
        f"MC error {sampling['mc_error_fraction']:.3f} of the box, {document['seconds']:.1f} s; "
        f"{document['statement']}"
    )
    return 0


def register(subparsers) -> None:
    default = schemas.defaults("posterior")
    p = subparsers.add_parser(
        "posterior",
        help="the reference-scale posterior of the parameters from a material's AoR tables",
        description="Fit the emulators and the scale-transfer offset model on every run, sample "
        "the posterior over the prior box (the material's surrogate_ranges) and write its "
        "document (intervals, Sobol indices, verdicts, ridges; docs/posterior.md) and draws.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--material", required=True, type=Path, metavar="FILE", help="material YAML")
    p.add_argument(
        "--tables", nargs="+", required=True, metavar="CSV", help="AoR tables, calibration scale"
    )
    p.add_argument(
        "--reference-tables",
        nargs="*",
        default=[],
        metavar="CSV",
        help="AoR tables of the reference rounds (reference scale)",
    )
    p.add_argument("--calibration-scale", type=float, required=True, metavar="F")
    target_scale_option(p)
    p.add_argument("--reference-scale", type=float, required=True, metavar="F")
    p.add_argument(
        "--scale-slope",
        type=float,
        default=schemas.defaults("reference")["scale_slope"],
        metavar="B",
        help="prior mean of the scale-law slope b (reference.scale_slope)",
    )
    for key, option in OPTIONS.items():
        kind = int if isinstance(default[key], int) else float
        p.add_argument(option, dest=key, type=kind, default=default[key], metavar="N")
    observables_option(p)
    p.add_argument("--seed", type=int, default=0, help="seed of the points and the emulators")
    p.add_argument("--out", required=True, type=Path, help="posterior document (JSON)")
    p.add_argument("--out-draws", required=True, type=Path, help="resampled draws (CSV)")
    p.set_defaults(func=cmd_posterior)
