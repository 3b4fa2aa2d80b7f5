"""Every shipped query gives the same answers on the embedded store and on a real Virtuoso.

Both stores get the same two demo episodes and the ontology through ``kg.demo.run_demo`` (on
Virtuoso that runs the whole remote path: GSP upload to a staging graph, the switch, then the
questions). Answers are compared after normalising what SPARQL leaves to the engine:

- numeric literals by value, rounded to ``SIGNIFICANT_DIGITS`` = 6: Virtuoso 7.2 stores doubles
  exactly but prints them in SELECT results with 6 significant digits (``4.66667``; see
  docs/remote-stores.md), and writes ``0.1`` where the embedded store may write ``1.0E-1``;
- booleans by value (``1``/``true``);
- blank nodes as "a blank node" (their labels are engine-local);
- row order: compared as multisets, and, for a query with ORDER BY, the sequence of its sort
  keys must also be the same (rows tied on every key may come in any order).
"""

from __future__ import annotations

import math
import re
from decimal import Decimal

import pyoxigraph as ox
import pytest
from virtuoso import DBA_PASSWORD, DBA_USER, require_virtuoso, start_virtuoso

from kg.demo import run_demo
from kg.neem.narrative import NeemExportError
from kg.stores.embedded import OxigraphStore, local_graph_ntriples
from kg.stores.query_files import QueryFile, list_queries, run_query
from kg.stores.remote import RemoteConfig, SparqlStore

#: Numeric values are compared after rounding to this many significant digits.
SIGNIFICANT_DIGITS = 6
XSD = "http://www.w3.org/2001/XMLSchema#"
NUMERIC = {
    XSD + t
    for t in [
        "integer",
        "decimal",
        "double",
        "float",
        "int",
        "long",
        "short",
        "byte",
        "nonNegativeInteger",
        "positiveInteger",
        "negativeInteger",
        "nonPositiveInteger",
        "unsignedInt",
        "unsignedLong",
    ]
}

#: The queries _parameters() gives arguments for.
_PARAMETERISED = {
    "contact_intervals",
    "fluents_of",
    "holds_at",
    "may_enter",
    "person_object_history",
    "why",
}


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """The demo in an on-disk embedded store, copied graph by graph to a fresh Virtuoso (the
    path ``scenekg export`` takes)."""
    require_virtuoso()
    server = start_virtuoso(tmp_path_factory.mktemp("virtuoso-diff"))
    directory = tmp_path_factory.mktemp("local-store")
    remote = SparqlStore(RemoteConfig(server.auth_url, user=DBA_USER, password=DBA_PASSWORD))
    try:
        with OxigraphStore(directory) as local:
            result = run_demo(local)
            graphs = local.graphs()
        for graph in graphs:
            data, _ = local_graph_ntriples(directory, graph)
            remote.replace_graph(graph, data)
        yield OxigraphStore(directory), remote, result
    finally:
        remote.close()
        server.stop()


#: Known Virtuoso 7.2.5 bugs that no portable rewrite avoided (docs/remote-stores.md).
VIRTUOSO_BUGS = {
    "interactions": "Virtuoso 7.2.5 returns 1 of 49 rows when a property path (subClassOf+) "
    "shares the query with the nested OPTIONAL of the grounding facts; sub-SELECTs and FILTER "
    "EXISTS did not avoid it",
}


def _iri(episode, name: str) -> str:
    return episode.writer.entity_iri(episode.trace.index(name))[1:-1]


def _parameters(result) -> dict[str, list[dict[str, str]]]:
    """Arguments for every parameterised query, taken from the demo's ground truth."""
    k, n = result.kitchen, result.navigation
    occurrences = sorted({r["interaction"].value for r in result.answers["interactions"]})
    return {
        "contact_intervals": [
            {"subject": _iri(k, "person_1/right_hand"), "object": _iri(k, "bread_1")},
            {"subject": _iri(k, "person_2/right_hand"), "object": _iri(k, "cup_1")},
        ],
        "fluents_of": [{"entity": _iri(k, "bread_1")}, {"entity": _iri(n, "robot_1")}],
        "holds_at": [{"t": t} for t in ("0", "3.0", "7.25", "19")],
        "may_enter": [{"structure": _iri(n, "corridor2"), "t": t} for t in ("2.0", "6.0", "19.0")],
        "person_object_history": [{"person": _iri(k, "person_1")}],
        "why": [{"occurrence": o} for o in occurrences[:4]],
    }


def _number(text: str) -> tuple:
    """A numeric literal's value at SIGNIFICANT_DIGITS significant digits."""
    value = float(Decimal(text))
    if value == 0 or not math.isfinite(value):
        return ("number", value)
    digits = SIGNIFICANT_DIGITS - 1 - math.floor(math.log10(abs(value)))
    return ("number", round(value, digits))


def _value(term: object) -> object:
    if term is None:
        return None
    if isinstance(term, ox.NamedNode):
        return ("iri", term.value)
    if isinstance(term, ox.BlankNode):
        return ("bnode",)
    if isinstance(term, ox.Literal):
        datatype = term.datatype.value if term.datatype else None
        if datatype in NUMERIC:
            return _number(term.value)
        if datatype == XSD + "boolean":
            return ("boolean", term.value in ("true", "1"))
        return ("literal", term.value, term.language, datatype)
    raise TypeError(f"unexpected term {term!r}")


def _key(value: object) -> tuple:
    """A total order over normalised values (None first), for sorting rows."""
    return (0,) if value is None else (1, repr(value))


def _order_variables(query: QueryFile) -> list[str]:
    match = re.search(r"ORDER\s+BY\s+(.*?)\s*(?:LIMIT|OFFSET|$)", query.text, re.S | re.I)
    return re.findall(r"\?(\w+)", match.group(1)) if match else []


def _normalised(rows: list[dict] | bool) -> list[tuple] | bool:
    if isinstance(rows, bool):
        return rows
    return [tuple(sorted((k, _value(v)) for k, v in row.items())) for row in rows]


@pytest.mark.parametrize("name", [q.name for q in list_queries()])
def test_same_answers_on_both_stores(stores, name, request):
    embedded, remote, result = stores
    if name in VIRTUOSO_BUGS:
        request.applymarker(pytest.mark.xfail(reason=VIRTUOSO_BUGS[name], strict=True))
    query = next(q for q in list_queries() if q.name == name)
    arguments = _parameters(result).get(name, [{}]) if query.parameters else [{}]
    for args in arguments:
        local = run_query(embedded, query, args, native=True)
        theirs = run_query(remote, query, args, native=True)
        if isinstance(local, bool):
            assert theirs == local, (name, args)
            continue
        assert local, f"{name} {args}: no answers on the embedded store; pick better arguments"
        a, b = _normalised(local), _normalised(theirs)
        assert sorted(b, key=repr) == sorted(a, key=repr), (name, args)
        order = _order_variables(query)
        if order:
            keys_a = [tuple(_key(_value(r.get(v))) for v in order) for r in local]
            keys_b = [tuple(_key(_value(r.get(v))) for v in order) for r in theirs]
            assert keys_b == keys_a, f"{name} {args}: ORDER BY {order} differs"


def test_every_parameterised_query_has_arguments():
    """A new query with parameters needs arguments in _parameters, or it would not be compared."""
    names = {q.name for q in list_queries() if q.parameters}
    missing = names - _PARAMETERISED
    assert not missing, f"add arguments for {sorted(missing)} to _parameters()"


def test_same_graphs_and_counts(stores):
    embedded, remote, _ = stores
    assert remote.graphs() == embedded.graphs()
    for graph in embedded.graphs():
        assert remote.triple_count(graph) == embedded.triple_count(graph), graph


def _rounded(graph) -> set[tuple]:
    """The triples of an rdflib graph with numeric literals at SIGNIFICANT_DIGITS digits."""
    from rdflib import Literal

    out = set()
    for s, p, o in graph:
        if isinstance(o, Literal) and o.datatype is not None and str(o.datatype) in NUMERIC:
            o = _number(str(o))
        out.add((s, p, o))
    return out


@pytest.mark.xfail(
    strict=False,  # which rows Virtuoso loses varies between runs and machines
    raises=(NeemExportError, AssertionError),
    reason="Virtuoso 7.2.5 loses rows of the NEEM CONSTRUCTs (the rdfs:subPropertyOf+ path in a "
    "UNION branch of narrative_actions.rq; a sub-SELECT for the path did not avoid it): actions "
    "without participants, or a different narrative; export NEEMs from the embedded store "
    "(docs/remote-stores.md)",
)
@pytest.mark.parametrize("episode", ["kitchen-demo", "navigation-demo"])
def test_the_neem_queries_give_the_same_narrative_on_both_stores(stores, episode):
    """The NEEM export's CONSTRUCT queries (queries/neem/) run against either store give the
    same narrative, and KnowRob's requirements (the ASK checks) hold on both."""
    from kg.neem.narrative import build_narrative
    from kg.neem.validate import check_narrative

    local, remote, _ = stores
    here = build_narrative(local, episode)
    there = build_narrative(remote, episode)
    assert len(here.graph) > 100
    assert _rounded(here.graph) == _rounded(there.graph)
    assert all(c.passed for c in check_narrative(there.graph)), [
        c.name for c in check_narrative(there.graph) if not c.passed
    ]
