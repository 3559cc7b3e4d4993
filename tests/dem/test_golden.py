"""Golden results: one small heap and one small drum (limestone, set C, seed 1; a few seconds
each) must give exactly the numbers stored in tests/data/golden_heap.json and golden_drum.json,
bit for bit, under every code-generation target this CPU can execute (portable numerics;
docs/benchmarks.md, "Portable numerics").

numba fixes its target once per process, so each target runs both cases in one subprocess of
tests/data/make_golden.py (--out): the portable default (x86-64-v3), host tuning (e.g. znver4
with AVX-512), the SSE2 baseline x86-64, and the portable target on an emulated AVX2-only
machine (numpy's AVX-512 dispatch disabled, OpenBLAS pinned to Haswell), the case that once
moved the AoR. Compiling the kernels for a new target takes ~35-45 s per process the first
time; later runs load them from numba's cache (one folder per target, so sharing it is safe).

Regenerate the golden files only when the engine's numbers change on purpose, and say so in
the commit:

    python tests/data/make_golden.py
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "data"
SCRIPT = DATA / "make_golden.py"
REPO = DATA.parents[1]

#: What the emulated AVX2-only machine disables (numpy >= 2 names its AVX-512 dispatch targets
#: X86_V4 and AVX512_ICL, AVX512_SPR needs FP16 and is rarely present).
AVX2_MACHINE = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL", "OPENBLAS_CORETYPE": "Haswell"}
TARGETS = {
    "portable": {"DEMCAL_ENGINE_TARGET": "portable"},
    "host": {"DEMCAL_ENGINE_TARGET": "host"},
    "x86-64": {"DEMCAL_ENGINE_TARGET": "x86-64"},
    "portable-avx2-machine": {"DEMCAL_ENGINE_TARGET": "portable", **AVX2_MACHINE},
}
#: Inherited variables that would change what a subprocess computes or how.
CLEARED = (
    "DEMCAL_ENGINE_TARGET",
    "NUMBA_CPU_NAME",
    "NUMBA_CPU_FEATURES",
    "NUMBA_OPT",
    "NUMBA_FASTMATH",
    "NPY_DISABLE_CPU_FEATURES",
    "NPY_ENABLE_CPU_FEATURES",
    "OPENBLAS_CORETYPE",
)


def _x86_64_v3() -> bool:
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    from llvmlite import binding

    features = binding.get_host_cpu_features()
    return all(features.get(f, False) for f in ("avx2", "fma"))


pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not _x86_64_v3(), reason="the portable target needs AVX2 + FMA (x86-64)"),
]


def _golden(name: str) -> dict:
    return json.loads((DATA / f"golden_{name}.json").read_text())


@pytest.fixture(scope="module", params=list(TARGETS))
def rerun(request, tmp_path_factory) -> tuple[str, dict]:
    """Both golden cases rerun in a subprocess under one target."""
    out = tmp_path_factory.mktemp(f"golden-{request.param}") / "results.json"
    env = {k: v for k, v in os.environ.items() if k not in CLEARED}
    env.update(TARGETS[request.param])
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--out", str(out)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, f"{request.param}: {proc.stdout[-2000:]}\n{proc.stderr[-4000:]}"
    return request.param, json.loads(out.read_text())


def _differences(golden, again, path: str = "") -> list[str]:
    """Where two JSON values differ: floats by == and by sign (0.0 against -0.0), no
    tolerance; a bool is not a number."""
    if isinstance(golden, dict) and isinstance(again, dict):
        out = [f"{path}/{k}: missing" for k in golden.keys() - again.keys()]
        out += [f"{path}/{k}: not in the golden file" for k in again.keys() - golden.keys()]
        for k in sorted(golden.keys() & again.keys()):
            out += _differences(golden[k], again[k], f"{path}/{k}")
        return out
    if isinstance(golden, list) and isinstance(again, list) and len(golden) == len(again):
        pairs = enumerate(zip(golden, again, strict=True))
        return [d for k, (g, a) in pairs for d in _differences(g, a, f"{path}/{k}")]
    same = type(golden) is type(again) and golden == again
    if same and isinstance(golden, float):
        same = math.copysign(1.0, golden) == math.copysign(1.0, again)
    return [] if same else [f"{path}: golden {golden!r}, now {again!r}"]


def test_differences_are_exact() -> None:
    assert _differences({"a": [1.0, 2]}, {"a": [1.0, 2]}) == []
    assert _differences({"a": 0.1 + 0.2}, {"a": 0.3})  # one ulp apart
    assert _differences({"a": 0.0}, {"a": -0.0})
    assert _differences({"a": 1}, {"a": 1.0})
    assert _differences({"a": 1}, {"b": 1})


def test_golden_files_hold_finished_runs() -> None:
    for name in ("heap", "drum"):
        golden = _golden(name)
        assert golden["status"] == "ok" and golden["phase"] == "done", name
        assert isinstance(golden["aor"], float) and golden["steps"] > 0, name
        assert 0 < golden["particles_kept"] <= golden["particles_inserted"], name


@pytest.mark.parametrize("case", ["heap", "drum"])
def test_rerun_equals_the_golden_result_bit_for_bit(rerun, case) -> None:
    target, results = rerun
    if target == "portable-avx2-machine" and results["numpy_dispatch"]:
        assert not {"X86_V4", "AVX512_ICL"} & set(results["numpy_dispatch"]), results
    differences = _differences(_golden(case), results[case])
    assert not differences, (
        f"{case} under {target} ({results['numerics']}) differs from the golden file "
        f"(regenerate it only if the engine changed on purpose: python {SCRIPT.relative_to(REPO)}"
        "):\n" + "\n".join(differences[:20])
    )


def test_each_target_ran_as_asked(rerun) -> None:
    target, results = rerun
    recorded = results["numerics"]["target"]
    expected = {"portable": "x86-64-v3", "portable-avx2-machine": "x86-64-v3", "x86-64": "x86-64"}
    if target == "host":
        assert recorded.startswith("host:"), recorded
    else:
        assert recorded == expected[target]
