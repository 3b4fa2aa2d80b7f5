"""Safe binding of parameters into SPARQL text.

A parameter is written ``$name`` in a query. ``bind_parameters`` scans the text with a SPARQL
tokenizer (so ``$name`` inside strings, IRIs or comments is left alone) and replaces each
parameter token by the N-Triples serialisation of an RDF term. The term is built and escaped by
pyoxigraph, so a user value can only ever become one IRI or one literal, never query syntax.
This works the same for every backend, inside sub-SELECTs too (where engine-side
substitutions do not reach, because a sub-SELECT has its own variable scope).

Convention: a parameter is written only as ``$name`` and never also as ``?name`` (they are the
same variable in SPARQL, and a ``?name`` left over would silently stay unbound).
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from kg.rdf.terms import to_oxigraph

__all__ = ["bind_parameters", "parameter_names", "variable_names"]

# Order matters: long strings before short ones, IRIs before the '<' operator.
_TOKEN = re.compile(
    r"""
    (?P<comment>\#[^\n]*)
  | (?P<string>'''(?:[^'\\]|\\.|'(?!''))*'''|\"\"\"(?:[^"\\]|\\.|"(?!""))*\"\"\"
              |'(?:[^'\\\n]|\\.)*'|"(?:[^"\\\n]|\\.)*")
  | (?P<iri><[^<>"{}|^`\\\x00-\x20]*>)
  | (?P<param>\$[A-Za-z_][A-Za-z_0-9]*)
  | (?P<var>\?[A-Za-z_][A-Za-z_0-9]*)
    """,
    re.VERBOSE | re.DOTALL,
)


def parameter_names(text: str) -> set[str]:
    """Names of the ``$name`` parameters used in a query text."""
    return {m.group("param")[1:] for m in _TOKEN.finditer(text) if m.group("param")}


def variable_names(text: str) -> set[str]:
    """Names of the ``?name`` variables used in a query text."""
    return {m.group("var")[1:] for m in _TOKEN.finditer(text) if m.group("var")}


def bind_parameters(text: str, bindings: Mapping[str, object]) -> str:
    """Return ``text`` with every ``$name`` replaced by the RDF term for ``bindings[name]``.

    Raises ``KeyError`` naming a parameter that has no value, and ``ValueError`` for a value
    that is not a valid RDF term (e.g. an IRI with spaces).
    """
    terms = {name: str(to_oxigraph(value)) for name, value in bindings.items()}

    def replace(match: re.Match[str]) -> str:
        if not match.group("param"):
            return match.group(0)
        name = match.group("param")[1:]
        if name not in terms:
            raise KeyError(f"no value given for query parameter ${name}")
        return terms[name]

    return _TOKEN.sub(replace, text)
