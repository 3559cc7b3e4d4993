"""The rotating-drum test (dynamic angle of repose): geometry, protocol, measures, result."""

from demcal.drum.config import DrumConfig
from demcal.drum.measure import aor_center_of_mass, aor_profile, aor_surface
from demcal.drum.protocol import DrumGeometry, run_drum_test
from demcal.drum.result import read_result
from demcal.drum.stage import run_or_reuse

__all__ = [
    "DrumConfig",
    "DrumGeometry",
    "aor_center_of_mass",
    "aor_profile",
    "aor_surface",
    "read_result",
    "run_drum_test",
    "run_or_reuse",
]
