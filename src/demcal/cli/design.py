"""`demcal design`: which measurement to make next, from a material's runs and candidate tests."""

from __future__ import annotations

import argparse
from pathlib import Path

from demcal import schemas
from demcal.cli.calibrate import observables_option
from demcal.cli.posterior import target_scale, target_scale_option

#: CLI option of each design setting (also the key named in a ConfigError).
OPTIONS = {
    "candidates": "--candidates",
    "truths": "--truths",
    "branches": "--branches",
    "separated_mass": "--separated-mass",
    "uncertainty": "--uncertainty",
}
POSTERIOR_OPTIONS = {
    "points": "--points",
    "measurement_seeds": "--measurement-seeds",
    "scale_slope_std": "--scale-slope-std",
}
CLI = "command line"


def cmd_design(args) -> int:
    from demcal.design.stage import design_stage
    from demcal.io import write_bytes_atomic, write_text_atomic
    from demcal.report.calibrated import to_yaml

    given = {k: getattr(args, k) for k in OPTIONS if getattr(args, k) is not None}
    settings = schemas.check_section("design", given, CLI, OPTIONS.get)
    given = {k: getattr(args, k) for k in POSTERIOR_OPTIONS}
    posterior = schemas.check_section("posterior", given, CLI, POSTERIOR_OPTIONS.get)
    slope = schemas.check_section(
        "reference", {"scale_slope": args.scale_slope}, CLI, lambda k: "--scale-slope"
    )["scale_slope"]
    from demcal.materials import load_material

    target = target_scale(args, load_material(args.material))
    output = design_stage(
        args.material,
        args.tables,
        args.reference_tables,
        args.drum_runs,
        scales=(args.calibration_scale, args.reference_scale, target),
        settings=settings,
        posterior=posterior,
        scale_slope=slope,
        observables=args.observables or ("heap_aor",),
        seed=args.seed,
        figure_name=Path(args.out_figure).name,
    )
    write_text_atomic(args.out_yaml, to_yaml(output.document))
    write_text_atomic(args.out_md, output.markdown)
    write_bytes_atomic(args.out_figure, output.figure)
    print(output.message)
    return 0


def register(subparsers) -> None:
    default = schemas.defaults("design")
    post = schemas.defaults("posterior")
    p = subparsers.add_parser(
        "design",
        help="which measurement next: the expected posterior after each candidate drum test",
        description="Rebuild the material's reference-scale posterior from its runs (as "
        "demcal posterior does), fit an emulator per candidate drum test on its runs of the "
        "training design, and estimate the posterior expected after adding each candidate's "
        "measurement (docs/design.md): 90 %% widths, volume, information gain, branch "
        "separation. Writes design.yaml, design.md and a figure.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--material", required=True, type=Path, metavar="FILE", help="material YAML")
    p.add_argument(
        "--tables", nargs="+", required=True, metavar="CSV", help="AoR tables, cheap scale"
    )
    p.add_argument("--reference-tables", nargs="*", default=[], metavar="CSV")
    p.add_argument(
        "--drum-runs", nargs="+", required=True, metavar="JSON", help="the candidates' drum results"
    )
    p.add_argument("--calibration-scale", type=float, required=True, metavar="F")
    p.add_argument("--reference-scale", type=float, required=True, metavar="F")
    target_scale_option(p)
    p.add_argument(
        "--scale-slope", type=float, default=schemas.defaults("reference")["scale_slope"]
    )
    for key, option in POSTERIOR_OPTIONS.items():
        kind = int if isinstance(post[key], int) else float
        p.add_argument(option, dest=key, type=kind, default=post[key])
    p.add_argument("--candidates", nargs="+", type=float, default=default["candidates"])
    p.add_argument("--truths", type=int, default=default["truths"])
    p.add_argument("--branches", type=int, default=default["branches"])
    p.add_argument("--separated-mass", type=float, default=default["separated_mass"])
    p.add_argument(
        "--uncertainty",
        type=float,
        default=None,
        help="deg; default: the material's drum_aor uncertainty, else the material default",
    )
    observables_option(p)
    p.add_argument("--seed", type=int, default=0, help="seed of the points, emulators, truths")
    p.add_argument("--out-yaml", required=True, type=Path)
    p.add_argument("--out-md", required=True, type=Path)
    p.add_argument("--out-figure", required=True, type=Path, help="widths figure (PNG)")
    p.set_defaults(func=cmd_design)
