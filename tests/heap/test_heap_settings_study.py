"""studies.heap_settings: variants parse, label and pair with their reference runs."""

import json

import pytest

from studies.heap_settings import REFERENCE, parse_variant, summary_table, variant_of


def test_a_variant_reads_back_as_its_label_and_defaults_are_the_reference():
    settings = parse_variant("dt_fraction=0.1,fill_height=2.5")
    assert settings == {"dt_fraction": 0.1, "fill_height": 2.5}
    assert variant_of(settings) == "fill_height=2.5,dt_fraction=0.1"
    assert parse_variant(REFERENCE) == {}
    # a row at the defaults (or one that does not name the setting) is a reference run
    assert variant_of({"dt_fraction": 0.05, "fill_height": 3.0}) == REFERENCE
    assert variant_of({"size_factor": 30}) == REFERENCE


@pytest.mark.parametrize("text", ["dt_fraction", "size_factor=30", "max_wall_time=5"])
def test_a_variant_outside_the_protocol_settings_is_refused(text):
    with pytest.raises(SystemExit, match="setting=value"):
        parse_variant(text)


def _row(seed, aor, cpu, **settings):
    cost = {"fill": {"particle_steps": cpu * 1e6}, "settle": {"particle_steps": 0}}
    return {"size_factor": 15.0, "set": "R", "seed": seed, "status": "ok", "aor": aor,
            "particles_inserted": 100, "particles_kept": 20, "phase_cost": cost,
            "cpu_time": cpu, **settings}  # fmt: skip


def test_the_summary_pairs_each_variant_with_the_reference_runs_of_its_seeds(tmp_path):
    runs = [
        _row(1, 33.0, 60.0),
        _row(2, 34.0, 60.0),
        _row(1, 33.5, 30.0, dt_fraction=0.1),
        _row(2, 33.9, 20.0, dt_fraction=0.1),
        _row(3, 40.0, 20.0, dt_fraction=0.1),  # no reference for seed 3: not paired
        {**_row(1, 45.0, 50.0), "set": "B"},  # a set with reference runs only: left out
    ]
    path = tmp_path / "runs.jsonl"
    path.write_text("".join(json.dumps(row) + "\n" for row in runs))
    table = summary_table([path])
    assert set(table["set"]) == {"R"}
    table = table.set_index("variant")
    variant = table.loc["dt_fraction=0.1"]
    assert variant.seeds == 3
    assert variant["shift"] == pytest.approx((33.5 + 33.9 + 40.0) / 3 - 33.5)
    assert (variant.paired_shift_min, variant.paired_shift_max) == pytest.approx((-0.1, 0.5))
    assert variant.cpu_ratio == pytest.approx((0.5 + 1 / 3) / 2)
    assert table.loc[REFERENCE, "shift"] == 0
