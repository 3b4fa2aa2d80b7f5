"""Export of episodes as openEASE / KnowRob NEEMs (Narrative-Enabled Episodic Memories).

- :mod:`kg.neem.narrative` — the episode graph as SOMA/DUL narrative triples;
- :mod:`kg.neem.tf` — trajectories as tf-like JSON documents;
- :mod:`kg.neem.layout` — the dump folder (``triples/``, ``tf/``, ``meta.json``);
- :mod:`kg.neem.validate` — KnowRob's NEEM requirements as SPARQL ASK checks, and HermiT
  consistency with SOMA/DUL.

See ``docs/neem-export.md``.
"""

from kg.neem.layout import FORMATS, NeemDump, write_neem
from kg.neem.narrative import Narrative, NeemExportError, build_narrative
from kg.neem.tf import Poses, TfError, poses_from_store, poses_from_trace
from kg.neem.validate import (
    CheckResult,
    NeemValidationError,
    check_dump,
    check_narrative,
    hermit_consistency,
)

__all__ = [
    "FORMATS",
    "CheckResult",
    "Narrative",
    "NeemDump",
    "NeemExportError",
    "NeemValidationError",
    "Poses",
    "TfError",
    "build_narrative",
    "check_dump",
    "check_narrative",
    "hermit_consistency",
    "poses_from_store",
    "poses_from_trace",
    "write_neem",
]
