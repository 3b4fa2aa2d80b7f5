"""Which ontology terms a piece of text (Python source or SPARQL) refers to.

Used to check that every term the code and the queries use is declared in the ontology.
"""

from __future__ import annotations

import re

from kg.base.vocab import ACT, QS

__all__ = ["terms_in_text"]

_NAMESPACES = {"QS": str(QS), "ACT": str(ACT), "qs": str(QS), "act": str(ACT)}
# QS.<name> / ACT.<name> in Python; qs:<name> / act:<name> in SPARQL and Turtle; full IRIs.
_PY = re.compile(r"\b(QS|ACT)\.([A-Za-z_][A-Za-z0-9_]*)")
_CURIE = re.compile(r"(?<![\w/#.:])(qs|act):([A-Za-z_][A-Za-z0-9_]*)")
_FULL = re.compile(
    r"(https://w3id\.org/scenekg/ontology/(?:qs|activities)#)([A-Za-z_][A-Za-z0-9_]*)"
)


def terms_in_text(text: str) -> set[str]:
    """Full IRIs of the ``qs:``/``act:`` terms mentioned in ``text``."""
    found = {_NAMESPACES[m.group(1)] + m.group(2) for m in _PY.finditer(text)}
    found |= {_NAMESPACES[m.group(1)] + m.group(2) for m in _CURIE.finditer(text)}
    found |= {m.group(1) + m.group(2) for m in _FULL.finditer(text)}
    return found
