"""The CPU a benchmark or study ran on: model and vector extensions (from /proc/cpuinfo), for
every row it writes, because speeds (and round-off) are only comparable on the same CPU.

    >>> from studies.machine import cpu_record, cpu_label  # doctest: +SKIP
    >>> cpu_label()  # doctest: +SKIP
    'AMD EPYC (znver4; avx2 fma avx512f avx512dq avx512bw avx512vl ...)'
"""

from __future__ import annotations

import functools
import os
import platform
import re
from pathlib import Path

#: /proc/cpuinfo flags that are vector extensions (SSE*, AVX*, FMA, F16C, AMX); on arm64, NEON
#: (asimd*), SVE and SME.
VECTOR_FLAG = re.compile(r"^(sse\w*|ssse3|avx\w*|fma4?|f16c|amx\w*|asimd\w*|sve\w*|sme(?!p$)\w*)$")
#: The ones a one-line label names (the rest are in the record).
LABEL_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512bw", "avx512vl", "avx512_fp16")


def _cpuinfo() -> dict[str, str]:
    """The first processor's fields of /proc/cpuinfo (empty where there is none)."""
    try:
        text = Path("/proc/cpuinfo").read_text(encoding="utf-8")
    except OSError:
        return {}
    fields: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            if fields:
                break
            continue
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    return fields


def _llvm_host_cpu() -> str | None:
    try:
        from llvmlite import binding
    except ImportError:
        return None
    return binding.get_host_cpu_name()


@functools.cache
def cpu_record() -> dict:
    """{"cpu_model", "cpu_llvm_name", "cpu_vector_extensions", "cpu_count"}: the CPU model
    name, what LLVM calls this CPU (the `host` target's), its vector extensions in
    /proc/cpuinfo order, and the number of logical CPUs."""
    info = _cpuinfo()
    flags = (info.get("flags") or info.get("Features") or "").split()
    model = info.get("model name") or info.get("Hardware") or platform.processor()
    return {
        "cpu_model": model or platform.machine(),
        "cpu_llvm_name": _llvm_host_cpu(),
        "cpu_vector_extensions": [f for f in flags if VECTOR_FLAG.match(f)],
        "cpu_count": os.cpu_count(),
    }


def cpu_label() -> str:
    """One line: model (LLVM name; the main vector extensions)."""
    record = cpu_record()
    have = set(record["cpu_vector_extensions"])
    main = [f for f in LABEL_FLAGS if f in have] or record["cpu_vector_extensions"][:6]
    name = f"{record['cpu_llvm_name']}; " if record["cpu_llvm_name"] else ""
    return f"{record['cpu_model']} ({name}{' '.join(main) or 'no vector extensions listed'})"


if __name__ == "__main__":
    print(cpu_label())
    print(" ".join(cpu_record()["cpu_vector_extensions"]))
