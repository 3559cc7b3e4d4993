"""The heap test: geometry, insertion, protocol, AoR measurement, snapshots, result files."""

from demcal.heap.config import HeapConfig, validate_parameters
from demcal.heap.geometry import HeapGeometry, insert_particles
from demcal.heap.measure import aor_center_of_mass, aor_profile
from demcal.heap.protocol import run_heap_test
from demcal.heap.result import read_result
from demcal.heap.stage import run_or_reuse

__all__ = [
    "HeapConfig",
    "HeapGeometry",
    "aor_center_of_mass",
    "aor_profile",
    "insert_particles",
    "read_result",
    "run_heap_test",
    "run_or_reuse",
    "validate_parameters",
]
