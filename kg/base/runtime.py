"""Process-wide settings that make the array work fast on the machine it runs on.

**numpy and transparent huge pages.** numpy asks the kernel for transparent huge pages
(``madvise(MADV_HUGEPAGE)``) on every array of 4 MiB or more. When the kernel's THP
*defrag* policy is ``always`` or ``madvise`` (``/sys/kernel/mm/transparent_hugepage/defrag``),
a fault in such a region compacts memory synchronously to find a free 2 MiB page. The
grounding allocates many large short-lived arrays, each first touched once; on the 2-core
reference machine (defrag ``madvise``) the relation benchmark's whole scene spent 1.14 s of
5.7 s in the kernel with numpy's default and 0.38 s of 5.1 s without the advice (same code,
same results; ``bench/relations_bench.py`` prints which applied). :func:`tune_memory`
therefore turns numpy's advice off under those two policies, and leaves it alone otherwise or
when the user decided (the environment variable ``NUMPY_MADVISE_HUGEPAGE``, which numpy
itself reads, always wins).

The command-line interface and the benchmarks call :func:`tune_memory` once at start; library
users may call it themselves. It never changes a computed value. :func:`usable_cores` is the
default width of the thread pools.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["THP_DEFRAG", "thp_defrag_policy", "tune_memory", "usable_cores"]

#: Where Linux shows the transparent-huge-page defragmentation policy.
THP_DEFRAG = Path("/sys/kernel/mm/transparent_hugepage/defrag")
#: Policies under which a fault in an madvised region compacts memory synchronously.
_STALLING = frozenset({"always", "madvise"})


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def thp_defrag_policy(path: Path = THP_DEFRAG) -> str | None:
    """The selected policy (the bracketed word), or None where there is no such file."""
    try:
        text = path.read_text()
    except OSError:
        return None
    for word in text.split():
        if word.startswith("[") and word.endswith("]"):
            return word[1:-1]
    return None


def tune_memory(path: Path = THP_DEFRAG) -> str:
    """Turn numpy's huge-page advice off where it stalls (see the module docstring).

    Returns what was done, for logs and benchmark headers: ``"numpy huge-page advice off
    (THP defrag: madvise)"``, ``"... left on ..."``, or ``"... as NUMPY_MADVISE_HUGEPAGE=..."``.
    """
    core = getattr(np, "_core", None) or np.core  # numpy 2 / numpy 1.26
    setter = getattr(core.multiarray, "_set_madvise_hugepage", None)
    if "NUMPY_MADVISE_HUGEPAGE" in os.environ:
        value = os.environ["NUMPY_MADVISE_HUGEPAGE"]
        return f"numpy huge-page advice as NUMPY_MADVISE_HUGEPAGE={value}"
    policy = thp_defrag_policy(path)
    if setter is None or policy not in _STALLING:
        return f"numpy huge-page advice left as numpy set it (THP defrag: {policy or 'n/a'})"
    setter(False)
    return f"numpy huge-page advice off (THP defrag: {policy})"
