"""Report subcommands: compare, calibrated, gl-plot, surrogate-plot.

Each one reads and checks every input first (a ConfigError names the file and the key), computes
everything, and only then writes its outputs atomically.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from demcal.errors import ConfigError
from demcal.heap.config import HeapConfig

CLI = "<command line>"


def _existing(paths, key: str) -> list[Path]:
    for p in paths:
        if not Path(p).is_file():
            raise ConfigError(p, key, str(p), "an existing file")
    return [Path(p) for p in paths]


def _distinct_outputs(paths: dict[str, str]) -> None:
    seen: dict[str, str] = {}
    for key, path in paths.items():
        resolved = str(Path(path).resolve())
        if resolved in seen:
            raise ConfigError(CLI, key, path, f"a path different from {seen[resolved]}")
        seen[resolved] = key


def _material(path):
    from demcal.materials import load_material

    _existing([path], "--material")
    return load_material(path)


def cmd_compare(args) -> int:
    from demcal.report.comparison import comparison_table
    from demcal.report.comparison_report import write_comparison
    from demcal.report.inputs import read_reference

    for key, paths in (
        ("--gl-summaries", args.gl_summaries),
        ("--surrogate-metrics", args.surrogate_metrics),
        ("--validations", args.validations),
        ("--training-tables", args.training_tables),
        ("--references", args.references),
    ):
        _existing(paths, key)
    header = []
    if args.material:
        material = _material(args.material)
        header = [
            f"# Method comparison: {material.name} (measured AoR {material.measured_aor:g} deg)",
            "",
        ]
    table = comparison_table(
        args.gl_summaries,
        args.surrogate_metrics,
        args.validations,
        args.training_tables,
        args.references,
    )
    refs = sorted((read_reference(p) for p in args.references), key=lambda r: int(r["round"]))
    write_comparison(table, args.out_dir, header, refs, args.training_tables)
    print(table.to_string(index=False))
    return 0


def _last_states(paths) -> list[dict]:
    """The last iteration of each GrainLearning attempt (in the order attempts first appear)."""
    from demcal.calibrate.state import read_state

    last: dict[str, dict] = {}
    for path in paths:
        state = read_state(path)
        known = last.get(state["attempt"])
        if known is None or state["iteration"] > known["iteration"]:
            last[state["attempt"]] = state
    return list(last.values())


def _check_posterior(doc: dict, path, material, refs: list[dict]) -> None:
    """The posterior belongs to this material's measurement and to the rounds' scales."""
    heap = doc["error_model"]["observables"].get("heap_aor")
    if heap is not None and abs(float(heap["value"]) - material.measured_aor) > 1e-9:
        raise ConfigError(
            path,
            "error_model.observables.heap_aor.value",
            heap["value"],
            f"the material's measured AoR {material.measured_aor:g} (a stale posterior)",
        )
    last = max(refs, key=lambda r: int(r["round"]), default=None)
    if last is None:
        return
    for key, ref_key in (("reference", "reference_scale"), ("calibration", "calibration_scale")):
        if abs(float(doc["scales"][key]) - float(last[ref_key])) > 1e-9:
            raise ConfigError(
                path, f"scales.{key}", doc["scales"][key], f"{last[ref_key]} (the rounds' scale)"
            )


def _next_measurement(path, material) -> str:
    """The design report's sentence naming the most informative next test (design.yaml)."""
    import yaml

    from demcal.design.report import next_measurement
    from demcal.design.stage import FORMAT

    _existing([path], "--design")
    doc = yaml.safe_load(Path(path).read_text())
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ConfigError(path, "format", (doc or {}).get("format"), f"{FORMAT!r}")
    if doc.get("material") != material.name:
        raise ConfigError(path, "material", doc.get("material"), f"{material.name!r}")
    if doc.get("status") is not None:
        return f"Next measurement: not assessed ({doc.get('reason')})."
    return next_measurement(doc)


def cmd_calibrated(args) -> int:
    from demcal.bulk.contact import contact_record
    from demcal.calibrate import state as gl_state
    from demcal.io import write_bytes_atomic, write_text_atomic
    from demcal.report.calibrated import calibrated_document, to_yaml
    from demcal.report.calibrated_page import calibrated_markdown
    from demcal.report.corner import corner_figure
    from demcal.report.inputs import (
        read_gl_summary,
        read_posterior,
        read_posterior_draws,
        read_reference,
        read_validation,
    )
    from demcal.report.posterior import not_computed

    if args.draws < 100:
        raise ConfigError(CLI, "--draws", args.draws, "an integer >= 100")
    _distinct_outputs(
        {"--out-yaml": args.out_yaml, "--out-md": args.out_md, "--out-figure": args.out_figure}
    )
    material = _material(args.material)
    for key, paths in (
        ("--gl-summaries", args.gl_summaries),
        ("--gl-states", args.gl_states),
        ("--validations", args.validations),
        ("--references", args.references),
    ):
        _existing(paths, key)
    summaries = {s["study"]: s for s in map(read_gl_summary, args.gl_summaries)}
    states = _last_states(args.gl_states)
    draws = [gl_state.posterior_draws(s, args.draws, args.seed) for s in states]
    vals = [v for v in map(read_validation, args.validations) if v["method"] != "reference"]
    refs = [read_reference(p) for p in args.references]
    for ref, path in zip(refs, args.references, strict=True):
        if ref["material"] != material.name:
            raise ConfigError(path, "material", ref["material"], f"{material.name!r}")
        if abs(float(ref["measured_aor"]) - material.measured_aor) > 1e-9:
            raise ConfigError(
                path,
                "measured_aor",
                ref["measured_aor"],
                f"the material's measured AoR {material.measured_aor:g} (a stale round)",
            )
    if (args.posterior is None) != (args.posterior_draws is None):
        given, other = (
            ("--posterior", "--posterior-draws")
            if args.posterior
            else ("--posterior-draws", "--posterior")
        )
        raise ConfigError(CLI, other, None, f"given together with {given}")
    posterior = post_draws = None
    if args.posterior is not None:
        _existing([args.posterior], "--posterior")
        _existing([args.posterior_draws], "--posterior-draws")
        posterior = read_posterior(args.posterior)
        if not_computed(posterior) is None:
            post_draws = read_posterior_draws(args.posterior_draws)
            _check_posterior(posterior, args.posterior, material, refs)
    heap = HeapConfig.from_mapping(
        {"contact_law": args.contact_law, "adhesion_mass": args.adhesion_mass}, CLI
    )
    doc = calibrated_document(
        material,
        states,
        draws,
        vals,
        refs,
        args.seed,
        summaries,
        posterior,
        post_draws,
        contact_record(material, heap),
    )
    if args.design is not None:  # the design stage's verdict: which test to buy next
        doc["next_measurement"] = _next_measurement(args.design, material)
    text = to_yaml(doc)
    markdown = calibrated_markdown(doc, Path(args.out_figure).name)
    figure = corner_figure(doc, draws, post_draws)
    write_text_atomic(args.out_yaml, text)
    write_text_atomic(args.out_md, markdown)
    write_bytes_atomic(args.out_figure, figure)
    print(doc["recommendation"])
    return 0


def cmd_gl_plot(args) -> int:
    from demcal.calibrate.stages import load_study
    from demcal.io import write_bytes_atomic
    from demcal.report.gl_figures import FIGURE_NAMES, render_figures
    from demcal.report.inputs import state_drum_target

    study = load_study(args.material, args.attempt, args.states, args.tables)
    # the target the study calibrated against (shifted at a cheap scale), from its last state;
    # a heap + drum study's state also records its drum target
    target = study.states[-1]["target"]["aor"]
    figures = render_figures(
        study.states,
        study.tables,
        target,
        study.ranges,
        title=f"{study.material.name} / {args.attempt}",
        drum_target=state_drum_target(study.states[-1]),
    )
    for name in FIGURE_NAMES:
        write_bytes_atomic(Path(args.out_dir) / name, figures[name])
    return 0


def cmd_surrogate_plot(args) -> int:
    from demcal.report.surrogate_figures import write_surrogate_figures

    _existing(args.metrics, "--metrics")
    _existing(args.validations, "--validations")
    for path in write_surrogate_figures(args.metrics, args.validations, args.out_dir):
        print(path)
    return 0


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
        "--design", help="design.yaml of demcal design: calibrated.md names the next measurement"
    )
    p.add_argument(
        "--draws", type=int, default=4000, help="draws of each GL study's filter ensemble"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the filter-ensemble draws")
    heap = HeapConfig()
    p.add_argument(
        "--contact-law",
        default=heap.contact_law,
        help="the heap runs' contact law (heap.contact_law), recorded in the contact block",
    )
    p.add_argument(
        "--adhesion-mass",
        default=heap.adhesion_mass,
        help="the heap runs' adhesion mass definition (heap.adhesion_mass)",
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
