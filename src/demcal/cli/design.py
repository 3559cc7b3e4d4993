"""`demcal design`: which measurement to make next, from a material's runs and candidate tests."""

from __future__ import annotations

import argparse
from pathlib import Path

from demcal import schemas
from demcal.cli.calibrate import observables_option
from demcal.errors import ConfigError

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


def _candidate_runs(paths, froudes) -> dict:
    """The drum results grouped by their Froude number; every candidate needs its runs and
    every run must belong to a candidate."""
    from demcal.design.stage import read_drum_runs

    runs = read_drum_runs(paths)
    wanted = {round(float(f), 12) for f in froudes}
    found = {round(float(f), 12) for f in runs["froude"].unique()}
    if found - wanted:
        raise ConfigError(
            CLI, "--drum-runs", sorted(found - wanted), f"runs of the candidates {sorted(wanted)}"
        )
    if wanted - found:
        raise ConfigError(
            CLI, "--candidates", sorted(wanted - found), "Froude numbers with runs in --drum-runs"
        )
    return {f: runs[runs["froude"].round(12) == f].reset_index(drop=True) for f in wanted}


def cmd_design(args) -> int:
    from demcal.design.report import design_figure, design_markdown, next_measurement
    from demcal.design.stage import design_document
    from demcal.io import write_bytes_atomic, write_text_atomic
    from demcal.materials import load_material
    from demcal.posterior.stage import DEFAULT_UNCERTAINTY, NotEnoughRuns
    from demcal.posterior.store import read_runs
    from demcal.report.calibrated import to_yaml

    given = {k: getattr(args, k) for k in OPTIONS if getattr(args, k) is not None}
    settings = schemas.check_section("design", given, CLI, OPTIONS.get)
    given = {k: getattr(args, k) for k in POSTERIOR_OPTIONS}
    post = schemas.check_section("posterior", given, CLI, POSTERIOR_OPTIONS.get)
    slope = schemas.check_section(
        "reference", {"scale_slope": args.scale_slope}, CLI, lambda k: "--scale-slope"
    )["scale_slope"]
    material = load_material(args.material)
    by_name = {m.name: m for m in material.measurements}
    observables = args.observables or ("heap_aor",)
    measurements = [(n, by_name[n].value, by_name[n].uncertainty) for n in observables]
    uncertainty = settings["uncertainty"]
    if uncertainty is None:
        drum = by_name.get("drum_aor")
        uncertainty = drum.uncertainty if drum is not None else DEFAULT_UNCERTAINTY
    candidates = _candidate_runs(args.drum_runs, settings["candidates"])
    ranges = material.surrogate_ranges
    try:
        doc = design_document(
            read_runs(args.tables),
            read_runs(args.reference_tables),
            candidates,
            ranges.lower_array,
            ranges.upper_array,
            (args.calibration_scale, args.reference_scale),
            measurements,
            float(uncertainty),
            n_meas=post["measurement_seeds"],
            b_prior=(slope, post["scale_slope_std"]),
            n_points=post["points"],
            seed=args.seed,
            truths=settings["truths"],
            branches=settings["branches"],
            separated=settings["separated_mass"],
        )
    except NotEnoughRuns as exc:  # too few runs for an emulator: recorded, not a defect
        doc = {"format": "demcal-design/1", "status": "not computed", "reason": str(exc)}
        doc.update(candidates={}, ranking=[], most_informative=None)
    doc = {"material": material.name, **doc}
    figure = Path(args.out_figure).name
    write_text_atomic(args.out_yaml, to_yaml(doc))
    if "status" in doc:
        text = f"# Which measurement next: {material.name}\n\nNot computed: {doc['reason']}\n"
        write_text_atomic(args.out_md, text)
        write_bytes_atomic(args.out_figure, b"")
        print(f"design not computed: {doc['reason']}")
        return 0
    write_text_atomic(args.out_md, design_markdown(doc, material.name, figure))
    write_bytes_atomic(args.out_figure, design_figure(doc))
    print(next_measurement(doc))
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
