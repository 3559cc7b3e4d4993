"""The heap test: geometry, protocol, AoR measurement, side view, result files (on the
bulk-test layer, `demcal.bulk`)."""

from demcal.heap.config import HeapConfig
from demcal.heap.geometry import HeapGeometry
from demcal.heap.measure import aor_center_of_mass, aor_profile
from demcal.heap.protocol import run_heap_test
from demcal.heap.result import read_result
from demcal.heap.stage import run_or_reuse

__all__ = [
    "HeapConfig",
    "HeapGeometry",
    "aor_center_of_mass",
    "aor_profile",
    "read_result",
    "run_heap_test",
    "run_or_reuse",
]
