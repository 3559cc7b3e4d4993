"""Fixtures of the calibration tests."""

from __future__ import annotations

from pathlib import Path

import pytest

MATERIAL_YAML = """\
name: toy
description: toy material for the calibration tests
density: 2700
collision_time: 6.8e-5
measured_aor: 33.0
psd:
  kind: table
  diameters_um: [97, 138, 194]
  cumulative_volume_percent: [10, 50, 90]
calibration_attempts:
  default:
    {restitution: [0.5, 1.0], sliding_friction: [0.0, 1.0], rolling_friction: [0.0, 1.0],
     bond_number: [0.0, 1.0]}
  narrowed:
    {restitution: [0.5, 1.0], sliding_friction: [0.0, 0.5], rolling_friction: [0.0, 0.5],
     bond_number: [0.0, 0.5]}
surrogate_ranges:
  {restitution: [0.5, 1.0], sliding_friction: [1.0e-5, 1.0], rolling_friction: [1.0e-5, 1.0],
   bond_number: [1.0e-5, 1.0]}
"""


@pytest.fixture
def material_file(tmp_path: Path) -> Path:
    path = tmp_path / "toy.yaml"
    path.write_text(MATERIAL_YAML)
    return path
