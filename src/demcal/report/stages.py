"""The report stage functions behind `demcal compare`, `calibrated`, `gl-plot` and
`surrogate-plot`.

Each one reads and checks every input first (a ConfigError names the file and the key) and
computes everything; it returns the files to write, path -> text or PNG bytes, in the order they
are written, and the line the command prints. Nothing is written here: the CLI writes them
atomically, so a failed input leaves no partial output.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from demcal import schemas
from demcal.errors import ConfigError

CLI = "<command line>"


@dataclass(frozen=True)
class ReportOutput:
    """What a report stage produced: `files` (path -> str or bytes, in writing order) and the
    `message` its command prints (empty: nothing)."""

    files: dict[Path, str | bytes] = field(default_factory=dict)
    message: str = ""


def existing(paths: Sequence, key: str) -> list[Path]:
    """The paths, each an existing file, else a ConfigError naming the option `key`."""
    for path in paths:
        if not Path(path).is_file():
            raise ConfigError(path, key, str(path), "an existing file")
    return [Path(path) for path in paths]


def _distinct_outputs(paths: dict[str, str]) -> None:
    seen: dict[str, str] = {}
    for key, path in paths.items():
        resolved = str(Path(path).resolve())
        if resolved in seen:
            raise ConfigError(CLI, key, path, f"a path different from {seen[resolved]}")
        seen[resolved] = key


def _material(path):
    from demcal.materials import load_material

    existing([path], "--material")
    return load_material(path)


def comparison(
    material_path: str | None,
    gl_summaries: Sequence,
    surrogate_metrics: Sequence,
    validations: Sequence,
    training_tables: Sequence,
    references: Sequence,
    out_dir: str | Path,
) -> ReportOutput:
    """The method comparison: DIR/comparison.csv, .md and .png; prints the table."""
    from demcal.report.comparison import comparison_table
    from demcal.report.comparison_report import comparison_files
    from demcal.report.inputs import read_reference

    for key, paths in (
        ("--gl-summaries", gl_summaries),
        ("--surrogate-metrics", surrogate_metrics),
        ("--validations", validations),
        ("--training-tables", training_tables),
        ("--references", references),
    ):
        existing(paths, key)
    header = []
    if material_path:
        material = _material(material_path)
        header = [
            f"# Method comparison: {material.name} (measured AoR {material.measured_aor:g} deg)",
            "",
        ]
    table = comparison_table(
        gl_summaries, surrogate_metrics, validations, training_tables, references
    )
    rounds = sorted((read_reference(p) for p in references), key=lambda r: int(r["round"]))
    files = comparison_files(table, out_dir, header, rounds, training_tables)
    return ReportOutput(files, table.to_string(index=False))


def last_states(paths: Sequence) -> list[dict]:
    """The last iteration of each GrainLearning attempt (in the order attempts first appear)."""
    from demcal.calibrate.state import read_state

    last: dict[str, dict] = {}
    for path in paths:
        state = read_state(path)
        known = last.get(state["attempt"])
        if known is None or state["iteration"] > known["iteration"]:
            last[state["attempt"]] = state
    return list(last.values())


def check_posterior_matches(doc: dict, path, material, references: list[dict]) -> None:
    """The posterior belongs to this material's measurement and priors and to the rounds'
    scales."""
    heap = doc["error_model"]["observables"].get("heap_aor")
    if heap is not None and abs(float(heap["value"]) - material.measured_aor) > 1e-9:
        raise ConfigError(
            path,
            "error_model.observables.heap_aor.value",
            heap["value"],
            f"the material's measured AoR {material.measured_aor:g} (a stale posterior)",
        )
    if "prior" in doc:
        from demcal.materials.priors import document_priors

        stated = {name: prior.as_given() for name, prior in document_priors(doc).items()}
        if stated != material.priors_as_given():
            raise ConfigError(
                path,
                "prior",
                stated,
                f"the material's priors {material.priors_as_given()} (a stale posterior)",
            )
    last = max(references, key=lambda r: int(r["round"]), default=None)
    if last is None:
        return
    for key, ref_key in (("reference", "reference_scale"), ("calibration", "calibration_scale")):
        if abs(float(doc["scales"][key]) - float(last[ref_key])) > 1e-9:
            raise ConfigError(
                path, f"scales.{key}", doc["scales"][key], f"{last[ref_key]} (the rounds' scale)"
            )


def _check_rounds(references: list[dict], paths: Sequence, material) -> None:
    """Every reference round is of this material and of its current measured AoR."""
    for ref, path in zip(references, paths, strict=True):
        if ref["material"] != material.name:
            raise ConfigError(path, "material", ref["material"], f"{material.name!r}")
        if abs(float(ref["measured_aor"]) - material.measured_aor) > 1e-9:
            raise ConfigError(
                path,
                "measured_aor",
                ref["measured_aor"],
                f"the material's measured AoR {material.measured_aor:g} (a stale round)",
            )


def next_measurement_line(path, material) -> str:
    """The design report's sentence naming the most informative next test (design.yaml)."""
    import yaml

    from demcal.design.report import next_measurement
    from demcal.design.stage import FORMAT

    existing([path], "--design")
    doc = yaml.safe_load(Path(path).read_text())
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ConfigError(path, "format", (doc or {}).get("format"), f"{FORMAT!r}")
    if doc.get("material") != material.name:
        raise ConfigError(path, "material", doc.get("material"), f"{material.name!r}")
    if doc.get("status") is not None:
        return f"Next measurement: not assessed ({doc.get('reason')})."
    return next_measurement(doc)


def contact_settings(contact_law: str, adhesion_mass: str):
    """The heap runs' contact settings as the command line gives them, checked against the
    config schema's `heap:` section."""
    from demcal.bulk.contact import ContactSettings

    values = {"contact_law": contact_law, "adhesion_mass": adhesion_mass}
    schemas.check_section("heap", values, CLI, lambda name: f"heap.{name}")
    return ContactSettings(**values)


def calibrated(
    material_path,
    *,
    gl_summaries: Sequence = (),
    gl_states: Sequence = (),
    validations: Sequence = (),
    references: Sequence = (),
    posterior_path=None,
    posterior_draws_path=None,
    posterior_check_path=None,
    design_path=None,
    check_table=None,
    check_scale: float | None = None,
    draws: int = 4000,
    seed: int = 0,
    contact_law: str,
    adhesion_mass: str,
    dt_fraction: float,
    out_yaml,
    out_md,
    out_figure,
) -> ReportOutput:
    """One answer per material: calibrated.yaml, calibrated.md and the corner plot; prints the
    recommendation."""
    from demcal.bulk.contact import contact_record
    from demcal.calibrate import state as gl_state
    from demcal.report.calibrated import calibrated_document, to_yaml
    from demcal.report.calibrated_page import calibrated_markdown
    from demcal.report.corner import corner_figure
    from demcal.report.inputs import (
        read_gl_summary,
        read_json,
        read_posterior,
        read_posterior_draws,
        read_reference,
        read_validation,
    )
    from demcal.report.posterior import not_computed

    if draws < 100:
        raise ConfigError(CLI, "--draws", draws, "an integer >= 100")
    _distinct_outputs({"--out-yaml": out_yaml, "--out-md": out_md, "--out-figure": out_figure})
    material = _material(material_path)
    for key, paths in (
        ("--gl-summaries", gl_summaries),
        ("--gl-states", gl_states),
        ("--validations", validations),
        ("--references", references),
    ):
        existing(paths, key)
    summaries = {s["study"]: s for s in map(read_gl_summary, gl_summaries)}
    states = last_states(gl_states)
    filter_draws = [gl_state.posterior_draws(s, draws, seed) for s in states]
    method_validations = [
        v for v in map(read_validation, validations) if v["method"] != "reference"
    ]
    rounds = [read_reference(p) for p in references]
    _check_rounds(rounds, references, material)
    if (posterior_path is None) != (posterior_draws_path is None):
        given, other = (
            ("--posterior", "--posterior-draws")
            if posterior_path
            else ("--posterior-draws", "--posterior")
        )
        raise ConfigError(CLI, other, None, f"given together with {given}")
    posterior = posterior_draws = None
    if posterior_path is not None:
        existing([posterior_path], "--posterior")
        existing([posterior_draws_path], "--posterior-draws")
        posterior = read_posterior(posterior_path)
        if not_computed(posterior) is None:
            posterior_draws = read_posterior_draws(posterior_draws_path)
            check_posterior_matches(posterior, posterior_path, material, rounds)
    checks = []
    if check_table is not None:  # the direct check at a large scale
        from demcal.scale.check import checked_aor
        from demcal.tables import read_table

        if check_scale is None:
            raise ConfigError(CLI, "--check-scale", None, "given together with --check-table")
        existing([check_table], "--check-table")
        checks = checked_aor(read_table(check_table), check_scale)
    contact = contact_record(material, contact_settings(contact_law, adhesion_mass))
    # the step the runs were calibrated at: at t_c / 10 a collision is up to 4 % less elastic
    # than e (docs/heap_test.md, "Time step"), so the export names it
    step = schemas.check_section(
        "heap", {"dt_fraction": dt_fraction}, CLI, lambda _: "--dt-fraction"
    )
    contact["dt_fraction"] = step["dt_fraction"]
    doc = calibrated_document(
        material,
        states,
        filter_draws,
        method_validations,
        rounds,
        seed,
        summaries,
        posterior,
        posterior_draws,
        contact,
        checks,
    )
    if posterior_check_path is not None:  # DEM at the posterior's draws
        from demcal.report.check import FORMAT as CHECK_FORMAT
        from demcal.report.check import check_summary

        existing([posterior_check_path], "--posterior-check")
        check = read_json(posterior_check_path, "--posterior-check")
        if check.get("format") != CHECK_FORMAT:
            raise ConfigError(posterior_check_path, "format", check.get("format"), CHECK_FORMAT)
        doc["predictive_check"] = check_summary(check)
    if design_path is not None:  # the design stage's verdict: which test to buy next
        doc["next_measurement"] = next_measurement_line(design_path, material)
    files = {
        Path(out_yaml): to_yaml(doc),
        Path(out_md): calibrated_markdown(doc, Path(out_figure).name),
        Path(out_figure): corner_figure(doc, filter_draws, posterior_draws),
    }
    return ReportOutput(files, doc["recommendation"])


def gl_figures(material_path, attempt: str, states: Sequence, tables: Sequence, out_dir):
    """The figures of one GrainLearning study (gl_figures.FIGURE_NAMES in DIR)."""
    from demcal.calibrate.stages import load_study
    from demcal.report.gl_figures import FIGURE_NAMES, render_figures
    from demcal.report.inputs import state_drum_target

    study = load_study(material_path, attempt, states, tables)
    # the target the study calibrated against (shifted at a cheap scale), from its last state;
    # a heap + drum study's state also records its drum target
    target = study.states[-1]["target"]["aor"]
    figures = render_figures(
        study.states,
        study.tables,
        target,
        study.ranges,
        title=f"{study.material.name} / {attempt}",
        drum_target=state_drum_target(study.states[-1]),
    )
    return ReportOutput({Path(out_dir) / name: figures[name] for name in FIGURE_NAMES})


def surrogate_figures(metrics: Sequence, validations: Sequence, out_dir) -> ReportOutput:
    """Parity figures per surrogate and the candidates figure; prints the paths."""
    from demcal.report.surrogate_figures import surrogate_figure_files

    existing(metrics, "--metrics")
    existing(validations, "--validations")
    files = surrogate_figure_files(metrics, validations, out_dir)
    return ReportOutput(files, "\n".join(str(path) for path in files))
