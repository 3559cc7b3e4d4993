"""Bad input always gets one clear error naming the file and the key, a non-zero exit code, and
nothing written: a table of config, material-file and CLI mistakes.

The tables run in this process (the workflow's checks through the Snakemake API, the CLI through
`demcal.cli.main`); the unparsable material file goes through a real `snakemake` process."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from demcal.cli import main
from tests.workflow.helpers import dry_run_in_process, prepare_workdir, run_snakemake

CONFIG = "config/config.yaml"
LIMESTONE = "config/materials/limestone.yaml"


def _set(tree: dict, dotted: str, value) -> None:
    *parents, last = dotted.split(".")
    for key in parents:
        tree = tree.setdefault(key, {})
    if value is _DELETE:
        del tree[last]
    else:
        tree[last] = value


_DELETE = object()

# (id, file to edit, dotted key, new value, text the error must contain besides the file)
WORKFLOW_CASES = [
    ("unknown-key", CONFIG, "colour", "blue", "colour"),
    ("unknown-nested-key", CONFIG, "heap.colour", "blue", "heap.colour"),
    ("wrong-type", CONFIG, "heap.size_factor", "big", "heap.size_factor"),
    ("size-factor-zero", CONFIG, "heap.size_factor", 0, "heap.size_factor"),
    (
        "zero-samples",
        CONFIG,
        "grainlearning.samples_per_iteration",
        0,
        "grainlearning.samples_per_iteration",
    ),
    ("zero-training", CONFIG, "surrogate.training_samples", 0, "surrogate.training_samples"),
    ("ess-above-one", CONFIG, "grainlearning.ess_target", 1.5, "grainlearning.ess_target"),
    ("unknown-sampler", CONFIG, "grainlearning.sampler", "magic", "grainlearning.sampler"),
    ("unknown-criterion", CONFIG, "heap.rest_criterion", "sleepy", "heap.rest_criterion"),
    ("unknown-material", CONFIG, "materials", ["granite"], "granite"),
    ("unknown-attempt", CONFIG, "grainlearning.attempts", ["nowhere"], "nowhere"),
    ("missing-material-dir", CONFIG, "material_dir", "no/such/dir", "material_dir"),
    ("material-missing-key", LIMESTONE, "density", _DELETE, "density"),
    ("material-unknown-key", LIMESTONE, "colour", "grey", "colour"),
    ("material-wrong-type", LIMESTONE, "density", "heavy", "density"),
    (
        "restitution-above-one",
        LIMESTONE,
        "calibration_attempts.default.restitution",
        [0.5, 1.5],
        "restitution",
    ),
    (
        "negative-friction",
        LIMESTONE,
        "calibration_attempts.default.sliding_friction",
        [-0.1, 1.0],
        "sliding_friction",
    ),
    (
        "min-above-max",
        LIMESTONE,
        "surrogate_ranges.rolling_friction",
        [0.8, 0.2],
        "rolling_friction",
    ),
    ("psd-diameters-not-monotone", LIMESTONE, "psd.diameters_um", [97, 194, 138], "diameters_um"),
    (
        "psd-percent-not-monotone",
        LIMESTONE,
        "psd.cumulative_volume_percent",
        [10, 90, 50],
        "cumulative_volume_percent",
    ),
    (
        "psd-percent-above-100",
        LIMESTONE,
        "psd.cumulative_volume_percent",
        [10, 50, 120],
        "cumulative_volume_percent",
    ),
    ("negative-aor", LIMESTONE, "measured_aor", -5, "measured_aor"),
    (
        "material-range-of-three",
        LIMESTONE,
        "surrogate_ranges.bond_number",
        [0, 0.5, 1],
        "bond_number",
    ),
    ("material-psd-kind", LIMESTONE, "psd.kind", "weibull", "psd.kind"),
    (
        "measurement-weight-zero",
        LIMESTONE,
        "measurements",
        {"heap_aor": {"value": 33.0}, "drum_aor": {"value": 38.5, "weight": 0}},
        "measurements.drum_aor.weight",
    ),
    (
        "measurement-unknown-observable",
        LIMESTONE,
        "measurements",
        {"bulk_density": {"value": 1.2}},
        "measurements.bulk_density",
    ),
    (
        "measurement-heap-disagrees",
        LIMESTONE,
        "measurements",
        {"heap_aor": {"value": 35.0}},
        "measurements.heap_aor.value",
    ),
]


@pytest.mark.parametrize(
    ("file", "key", "value", "expected"),
    [case[1:] for case in WORKFLOW_CASES],
    ids=[case[0] for case in WORKFLOW_CASES],
)
def test_bad_workflow_input_stops_before_any_job(tmp_path: Path, file, key, value, expected):
    workdir = prepare_workdir(tmp_path)
    path = workdir / file
    tree = yaml.safe_load(path.read_text())
    _set(tree, key, value)
    path.write_text(yaml.safe_dump(tree, sort_keys=False))
    code, message = dry_run_in_process(workdir)
    assert code != 0
    assert expected in message
    assert Path(file).name in message or (key == "material_dir" and "no/such/dir" in message)
    assert not (workdir / "results").exists()


def test_unparsable_material_file(tmp_path: Path) -> None:
    workdir = prepare_workdir(tmp_path)
    (workdir / LIMESTONE).write_text("name: limestone\ndensity: [2761\n")
    proc = run_snakemake(workdir, "--dry-run")
    assert proc.returncode != 0
    assert "limestone.yaml" in proc.stdout + proc.stderr
    assert not (workdir / "results").exists()


HEAP_ARGS = [
    "--restitution",
    "0.5",
    "--sliding-friction",
    "0.5",
    "--rolling-friction",
    "0.1",
    "--bond-number",
    "0.1",
    "--seed",
    "1",
    "--size-factor",
    "3",
]

CLI_CASES = [
    ("restitution-above-one", ["--restitution", "1.5"], "restitution"),
    ("negative-sliding-friction", ["--sliding-friction", "-0.1"], "sliding"),
    ("negative-bond-number", ["--bond-number", "-1"], "bond"),
    ("size-factor-zero", ["--size-factor", "0"], "size"),
    ("unknown-adhesion-mass", ["--adhesion-mass", "grams"], "--adhesion-mass"),
    ("size-factor-text", ["--size-factor", "big"], "--size-factor"),
    ("missing-material", ["--material", "config/materials/granite.yaml"], "granite"),
]


@pytest.mark.parametrize(
    ("override", "expected"), [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES]
)
def test_bad_cli_input_writes_nothing(tmp_path: Path, monkeypatch, capsys, override, expected):
    workdir = prepare_workdir(tmp_path)
    monkeypatch.chdir(workdir)
    args = dict(zip(HEAP_ARGS[::2], HEAP_ARGS[1::2], strict=True))
    args["--material"] = LIMESTONE
    args.update(dict(zip(override[::2], override[1::2], strict=True)))
    out = workdir / "results" / "run.json"
    code = main(["heap", *[x for kv in args.items() for x in kv], "--out", str(out)])
    assert code != 0
    assert expected in capsys.readouterr().err.lower()
    assert not out.exists() and not (workdir / "results").exists()


def test_sample_row_out_of_range(tmp_path: Path, monkeypatch, capsys) -> None:
    workdir = prepare_workdir(tmp_path)
    monkeypatch.chdir(workdir)
    samples = workdir / "samples.csv"
    samples.write_text(
        "run,restitution,sliding_friction,rolling_friction,bond_number,seed\n0,0.5,0.5,0.1,0.1,1\n"
    )
    out = workdir / "results" / "run.json"
    code = main(
        [
            "heap",
            "--material",
            LIMESTONE,
            "--samples",
            str(samples),
            "--run",
            "5",
            "--size-factor",
            "3",
            "--out",
            str(out),
        ]
    )
    err = capsys.readouterr().err
    assert code != 0
    assert "samples.csv" in err and "run" in err
    assert not out.exists()
