"""The named parameter sets the studies and benchmarks run (docs/heap_test.md, docs/drum_test.md).

Each set is the four calibrated parameters; the Bond numbers mean F_max = Bo g m_a with m_a the
heap's `adhesion_mass` (default mercurydpm, 8 x the d50 particle's mass).

    >>> from studies.parameter_sets import PARAMETER_SETS
    >>> PARAMETER_SETS["A"]["sliding_friction"]
    0.5
"""

from __future__ import annotations


def parameter_set(e: float, mu_s: float, mu_r: float, bo: float) -> dict[str, float]:
    """{"restitution", "sliding_friction", "rolling_friction", "bond_number"}."""
    return {"restitution": e, "sliding_friction": mu_s, "rolling_friction": mu_r, "bond_number": bo}


PARAMETER_SETS = {
    "A": parameter_set(0.5, 0.5, 0.1, 0.0),  # frictional, no adhesion
    "B": parameter_set(0.7, 0.2, 0.3, 0.2),  # rolling-dominated, mildly adhesive
    # a default run's recommended combination (Bo 0.6 with m_a = the d50 particle, i.e. 0.075
    # mercurydpm): low sliding, high rolling friction, adhesive
    "C": parameter_set(0.91, 0.10, 0.87, 0.075),
    "D": parameter_set(0.5, 0.3, 0.1, 0.3),  # cohesive (0.6 leaves a standing column at f = 6)
    "E": parameter_set(0.8, 0.3, 0.05, 0.1),  # little rolling resistance: a flat heap
    # the recommended combination of the default run (seed 2026) on a 2-core AVX2 machine
    "R": parameter_set(0.730, 0.081, 0.649, 0.162),
}
