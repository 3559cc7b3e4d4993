"""The verdict rule at its thresholds."""

from __future__ import annotations

import numpy as np

from demcal.posterior.verdicts import ridges, verdicts


def test_rule_thresholds():
    widths = {
        "restitution": 0.1,
        "sliding_friction": 0.2,
        "rolling_friction": 0.5,
        "bond_number": 0.8,
    }
    intervals = {n: {"p05": 0.0, "p95": w, "width90_fraction": w} for n, w in widths.items()}
    st = {"restitution": 0.01, "sliding_friction": 0.3, "rolling_friction": 0.3, "bond_number": 0.3}
    # a second observable responding to restitution lifts it above the threshold
    sensitivity = {"heap_aor": {n: {"ST": s} for n, s in st.items()}}
    got = {n: v["verdict"] for n, v in verdicts(intervals, sensitivity).items()}
    assert got == {
        "restitution": "not identified",
        "sliding_friction": "identified",
        "rolling_friction": "loosely constrained",
        "bond_number": "not identified",
    }
    sensitivity["drum_aor"] = {n: {"ST": 0.5 if n == "restitution" else 0.0} for n in st}
    assert verdicts(intervals, sensitivity)["restitution"]["verdict"] == "identified"


def test_ridges_strongest_first():
    r = np.eye(4)
    r[0, 1] = r[1, 0] = 0.55
    r[2, 3] = r[3, 2] = -0.8
    r[0, 2] = r[2, 0] = 0.3
    found = ridges(r)
    assert [f["parameters"] for f in found] == [
        ["rolling_friction", "bond_number"],
        ["restitution", "sliding_friction"],
    ]
    assert "lowering" in found[0]["meaning"] and "together" in found[1]["meaning"]
