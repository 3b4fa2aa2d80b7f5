"""The demo end to end: both episodes in the store, the questions answered from the graph."""

from __future__ import annotations

import pytest

from kg.base.vocab import ACT, QS, episode_base
from kg.demo import run_demo
from kg.stores.embedded import OxigraphStore
from kg.stores.query_files import find_query, run_query


@pytest.fixture(scope="module")
def demo():
    store = OxigraphStore()
    return store, run_demo(store)


def _v(term):
    return None if term is None else term.value


_ROLES = ("agent", "patient", "recipient", "place")


def test_graph_interactions_equal_the_ground_truth(demo):
    _, result = demo
    for episode in (result.kitchen, result.navigation):
        base = episode_base(episode.trace.episode_id)
        rate = episode.trace.frame_rate
        truth = [
            (o.type, tuple(sorted((r.rsplit("#", 1)[-1], n) for r, n in o.roles
                                  if r.rsplit("#", 1)[-1] in _ROLES)), o.begin)
            for o in episode.trace.ground_truth["interactions"]
            if o.type != str(ACT.PassingInPlannedDirection)
        ]  # fmt: skip
        # entity IRIs → names (structures are individuals of the map graph, not the episode's)
        names = {
            episode.writer.entity_iri(i)[1:-1]: e.name for i, e in enumerate(episode.trace.entities)
        }
        got = {}
        for r in result.answers["interactions"]:
            if _v(r["interaction"]).startswith(base):
                roles = tuple(sorted((k, names[_v(r[k])]) for k in _ROLES if r[k] is not None))
                begin = round(float(_v(r["begin"])) * rate)
                got[_v(r["interaction"])] = (_v(r["type"]), roles, begin)
        assert len(got) == len(truth)
        for kind, roles, begin in truth:
            assert any(
                g[0] == kind and g[1] == roles and abs(g[2] - begin) <= 1 for g in got.values()
            ), (kind, roles, begin)


def test_why_reach_for_is_answered_from_the_grounding(demo):
    _, result = demo
    types = [_v(r["type"]) for r in result.answers["why"]]
    assert types[0] == str(QS.Approaching)
    assert types[1] in {str(QS.ExternallyConnectedTo), str(QS.Touches)}
    approach, touch = result.answers["why"]
    assert _v(approach["end"]) == _v(touch["begin"])  # meets, exactly


def test_poss_at_answers(demo):
    _, result = demo
    kinds = {t: _v(result.answers[f"may_enter@{t:g}"][0]["kind"]) for t in result.may_enter_times_s}
    assert kinds == {2.0: "empty", 6.0: "excused", 19.0: "blocked"}
    blocked = result.answers["may_enter@19"]
    assert {_v(r["permitted"]) for r in blocked} == {"false"}
    assert {_v(r["person"]).rsplit("/", 1)[-1] for r in blocked} == {"person_2"}


def test_poss_at_in_the_graph_matches_the_engine_frame_by_frame(demo):
    store, result = demo
    nav = result.navigation
    corridor = nav.writer.entity_iri(nav.trace.index("corridor2"))[1:-1]
    query = find_query("may_enter")
    permission = nav.permissions.get(str(ACT.Enter), "corridor2")
    for frame in range(0, nav.trace.n_frames, 7):
        rows = run_query(store, query, {"structure": corridor, "t": str(frame / 30.0)}, native=True)
        assert (_v(rows[0]["permitted"]) == "true") == permission.at(frame).permitted, frame


def test_every_shipped_question_runs_on_the_demo(demo):
    store, result = demo
    from kg.stores.query_files import list_queries

    k = result.kitchen
    examples = {
        "subject": k.writer.entity_iri(k.trace.index("person_1/right_hand"))[1:-1],
        "object": k.writer.entity_iri(k.trace.index("bread_1"))[1:-1],
        "entity": k.writer.entity_iri(k.trace.index("bread_1"))[1:-1],
        "person": k.writer.entity_iri(k.trace.index("person_1"))[1:-1],
        "structure": result.navigation.writer.entity_iri(
            result.navigation.trace.index("corridor2")
        )[1:-1],
        "occurrence": _v(result.answers["interactions"][0]["interaction"]),
        "t": "6.0",
    }
    queries = list_queries()
    assert len(queries) >= 10
    for q in queries:
        rows = run_query(store, q, {p.name: examples[p.name] for p in q.parameters})
        assert rows, q.name


def test_rerunning_the_demo_is_idempotent(demo):
    store, result = demo
    before = store.triple_count()
    again = run_demo(store)
    assert again.kitchen.triples == result.kitchen.triples
    assert store.triple_count() == before


def test_the_building_map_is_its_own_graph_and_the_episode_reuses_it(demo):
    from kg.base.vocab import episode_graph, map_base, map_graph

    store, result = demo
    corridor = map_base("building-1") + "corridor2"
    nav = result.navigation
    assert nav.writer.entity_iri(nav.trace.index("corridor2")) == f"<{corridor}>"
    ask = f"ASK {{ <{corridor}> a <{ACT.Corridor}> }}"
    assert store.ask(ask, graphs=[map_graph("building-1")])
    assert not store.ask(ask, graphs=[episode_graph(nav.trace.episode_id)])
    # the episode's fluents and permissions are about the map's individual
    about = f"ASK {{ ?f <{QS.object}> <{corridor}> }}"
    assert store.ask(about, graphs=[episode_graph(nav.trace.episode_id)])
    rows = run_query(store, find_query("floor_plan"), native=True)
    assert {r["structure"].value for r in rows} >= {corridor, map_base("building-1") + "room1"}
