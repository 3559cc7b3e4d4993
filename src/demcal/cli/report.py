"""Report subcommands: compare, calibrated, gl-plot, surrogate-plot.

Each one parses its options, calls one stage function of `demcal.report.stages` (which reads
and checks every input and computes everything first) and writes the files it returns
atomically.
"""

from __future__ import annotations

import argparse

from demcal import schemas


def _write(output) -> int:
    """Write a stage's files (text or bytes) atomically, then print its message."""
    from demcal.io import write_bytes_atomic, write_text_atomic

    for path, content in output.files.items():
        if isinstance(content, bytes):
            write_bytes_atomic(path, content)
        else:
            write_text_atomic(path, content)
    if output.message:
        print(output.message)
    return 0


def cmd_compare(args) -> int:
    from demcal.report.stages import comparison

    return _write(
        comparison(
            args.material,
            args.gl_summaries,
            args.surrogate_metrics,
            args.validations,
            args.training_tables,
            args.references,
            args.out_dir,
        )
    )


def cmd_calibrated(args) -> int:
    from demcal.report.stages import calibrated

    return _write(
        calibrated(
            args.material,
            gl_summaries=args.gl_summaries,
            gl_states=args.gl_states,
            validations=args.validations,
            references=args.references,
            posterior_path=args.posterior,
            posterior_draws_path=args.posterior_draws,
            posterior_check_path=args.posterior_check,
            design_path=args.design,
            check_table=args.check_table,
            check_scale=args.check_scale,
            draws=args.draws,
            seed=args.seed,
            contact_law=args.contact_law,
            adhesion_mass=args.adhesion_mass,
            dt_fraction=args.dt_fraction,
            out_yaml=args.out_yaml,
            out_md=args.out_md,
            out_figure=args.out_figure,
        )
    )


def cmd_gl_plot(args) -> int:
    from demcal.report.stages import gl_figures

    return _write(gl_figures(args.material, args.attempt, args.states, args.tables, args.out_dir))


def cmd_surrogate_plot(args) -> int:
    from demcal.report.stages import surrogate_figures

    return _write(surrogate_figures(args.metrics, args.validations, args.out_dir))


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the report subcommands to the `demcal` parser."""
    p = subparsers.add_parser("compare", help="method comparison table and figure")
    p.add_argument("--material", help="material YAML (names the material and target)")
    p.add_argument("--gl-summaries", nargs="*", default=[], help="summary.json per GL study")
    p.add_argument("--surrogate-metrics", nargs="*", default=[], help="NN/RF metrics JSONs")
    p.add_argument(
        "--validations",
        nargs="*",
        default=[],
        help="replicate-validation JSONs of every method (GL, NN, RF; every round)",
    )
    p.add_argument(
        "--training-tables",
        nargs="*",
        default=[],
        help="AoR tables of the runs made to train the surrogates (the LHS set, shared by NN and "
        "RF); other tables the models read are counted as reused, not charged again",
    )
    p.add_argument("--references", nargs="*", default=[], help="reference-scale round JSONs")
    p.add_argument("--out-dir", required=True, help="writes comparison.csv, .md, .png")
    p.set_defaults(func=cmd_compare)

    p = subparsers.add_parser("calibrated", help="one answer per material: calibrated.yaml/.md")
    p.add_argument("--material", required=True, help="material YAML")
    p.add_argument("--gl-summaries", nargs="*", default=[], help="summary.json per GL study")
    p.add_argument(
        "--gl-states",
        nargs="*",
        default=[],
        help="GL state JSONs (the last iteration of each attempt is used)",
    )
    p.add_argument(
        "--validations", nargs="*", default=[], help="calibration-scale validation JSONs"
    )
    p.add_argument("--references", nargs="*", default=[], help="reference-scale round JSONs")
    p.add_argument(
        "--posterior",
        help="reference-scale posterior (posterior.json of demcal posterior); with "
        "--posterior-draws, or neither (then no verdicts)",
    )
    p.add_argument("--posterior-draws", help="its resampled draws (draws.csv)")
    p.add_argument(
        "--posterior-check",
        help="the posterior predictive check and the refinement waves (check.json of demcal "
        "posterior-check)",
    )
    p.add_argument(
        "--check-table",
        help="AoR table of the direct check at a large scale (demcal check-scale-samples' runs)",
    )
    p.add_argument("--check-scale", type=float, help="its size factor (with --check-table)")
    p.add_argument(
        "--design", help="design.yaml of demcal design: calibrated.md names the next measurement"
    )
    p.add_argument(
        "--draws", type=int, default=4000, help="draws of each GL study's filter ensemble"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the filter-ensemble draws")
    heap = schemas.defaults("heap")
    p.add_argument(
        "--contact-law",
        default=heap["contact_law"],
        help="the heap runs' contact law (heap.contact_law), recorded in the contact block",
    )
    p.add_argument(
        "--adhesion-mass",
        default=heap["adhesion_mass"],
        help="the heap runs' adhesion mass definition (heap.adhesion_mass)",
    )
    p.add_argument(
        "--dt-fraction",
        type=float,
        default=heap["dt_fraction"],
        help="the heap runs' time step / collision time (heap.dt_fraction), for the export",
    )
    p.add_argument("--out-yaml", required=True)
    p.add_argument("--out-md", required=True)
    p.add_argument("--out-figure", required=True, help="corner plot (PNG)")
    p.set_defaults(func=cmd_calibrated)

    p = subparsers.add_parser("gl-plot", help="figures of one GrainLearning study")
    p.add_argument("--material", required=True)
    p.add_argument("--attempt", required=True)
    p.add_argument("--states", nargs="+", required=True)
    p.add_argument("--tables", nargs="+", required=True)
    p.add_argument("--out-dir", required=True)
    p.set_defaults(func=cmd_gl_plot)

    p = subparsers.add_parser("surrogate-plot", help="parity and candidate figures")
    p.add_argument("--metrics", nargs="*", default=[])
    p.add_argument("--validations", nargs="*", default=[])
    p.add_argument("--out-dir", required=True)
    p.set_defaults(func=cmd_surrogate_plot)
