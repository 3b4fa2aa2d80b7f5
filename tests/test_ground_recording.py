"""`scenekg ground` end to end: a generated RGB-D recording (skeletons, robot poses, head-camera
clouds) through perception, grounding and the graph, checked against its ground truth."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from kg.base.vocab import ACT, QS, episode_graph
from kg.cli import main
from kg.pipeline.recording import ground_recording, open_recording
from kg.stores.embedded import OxigraphStore
from kg.synthetic.rgbd import write_synthetic_recording


@pytest.fixture(scope="module")
def grounded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rgbd") / "rec"
    truth = write_synthetic_recording(folder, seed=11, cloud_rate_hz=5.0)
    store = OxigraphStore()
    result = ground_recording(store, open_recording(folder))
    return folder, truth, store, result


def _found(result, cls):
    d = result.episode.evaluation.derived
    names = [e.name for e in result.episode.trace.entities]
    i = d.types.index(str(cls))
    return [
        ([names[x] for x in d.args[k] if x >= 0], int(d.begin[k]), int(d.end[k]))
        for k in np.flatnonzero(d.type == i)
    ]


def test_persons_objects_and_classes_are_found(grounded):
    _, truth, _, result = grounded
    report = result.report
    assert report.persons == ("person_1", "person_2")
    assert sorted(report.objects) == sorted(o["name"] for o in truth.objects)
    classes = {e.name: e.class_iri for e in result.episode.trace.entities}
    assert classes["bread_1"] == str(ACT.BreadSlice) and classes["cup_1"] == str(ACT.Cup)
    assert classes["table_1"] == str(ACT.Table)
    assert report.clouds == report.clouds_used == len(truth.cloud_times)
    # the table box: its top at the table's height
    table = result.episode.trace.index("table_1")
    top = result.episode.trace.centres[0, table, 2] + result.episode.trace.half_sizes[0, table, 2]
    assert abs(top - truth.table["top_z"]) < 0.02


def test_the_reach_for_the_bread_and_its_pick_up_are_found(grounded):
    _, truth, _, result = grounded
    (reach,) = [i for i in truth.interactions if i["type"] == "reach" and i["object"] == "bread_1"]
    found = [f for f in _found(result, ACT.ReachFor) if f[0][-1] == "bread_1"]
    # within half a second of the scripted start
    assert any(f[0][0] == "person_1" and abs(f[1] - reach["begin_frame"]) <= 15 for f in found)
    assert any(f[0][-1] == "bread_1" and f[0][0] == "person_1" for f in _found(result, ACT.PickUp))


def test_a_put_down_through_hand_occlusion_is_found(grounded):
    """Person 2 puts the cup down; the cup is hidden under the hand until it is released, so
    its descent is inferred from the carrying hand (tracking.track_sequence)."""
    _, truth, _, result = grounded
    (put,) = [i for i in truth.interactions if i["type"] == "put_down" and i["object"] == "cup_1"]
    found = [f for f in _found(result, ACT.PutDown) if f[0][0] == "person_2" and "cup_1" in f[0]]
    assert found and any(f[1] < put["end_frame"] and f[2] > put["begin_frame"] for f in found)


def test_the_graph_holds_sensed_observations_only(grounded):
    _, _, store, result = grounded
    trace = result.episode.trace
    graph = episode_graph(trace.episode_id)
    rows = store.select(
        f"""SELECT ?label (COUNT(?o) AS ?n) WHERE {{
          ?o <{QS.madeBySensor}> ?s . ?s <http://www.w3.org/2000/01/rdf-schema#label> ?label }}
        GROUP BY ?label""",
        graphs=[graph],
    )
    counts = {str(r["label"]): int(r["n"].toPython()) for r in rows}
    assert set(counts) == {"kinect", "head_camera"}
    b = trace.index("bread_1")
    assert trace.inferred[:, b].any()  # hidden under the hand while carried
    stride = round(trace.frame_rate / 10.0)
    frames = np.arange(0, trace.n_frames, stride)
    hidden = frames[trace.inferred[frames, b]]
    written = store.select(
        f"SELECT ?f WHERE {{ ?o <{QS.observedEntity}> $e ; <{QS.frame}> ?f }}",
        bindings={"e": trace_iri(result, "bread_1")},
        graphs=[graph],
    )
    assert not set(hidden.tolist()) & {int(r["f"].toPython()) for r in written}


def trace_iri(result, name):
    from rdflib import URIRef

    writer = result.episode.writer
    return URIRef(writer.entity_iri(result.episode.trace.index(name))[1:-1])


def test_cli_reports_and_rejects_bad_recordings(grounded, tmp_path):
    folder, _, _, _ = grounded
    store = tmp_path / "kg"
    out = CliRunner().invoke(main, ["--quiet", "ground", str(folder), "--store", str(store)])
    assert out.exit_code == 0, out.output
    assert "2 person(s), 3 object(s)" in out.output and "triples in" in out.output
    # a cloud list naming a missing file: the error names the list, the line and the file
    bad = tmp_path / "bad"
    bad.mkdir()
    for f in ("recording.toml", "skeletons.skeleton", "poses.txt", "colours.toml"):
        (bad / f).write_bytes((folder / f).read_bytes())
    lines = [x for x in (folder / "clouds.txt").read_text().splitlines() if x[:1].isdigit()]
    (bad / "clouds.txt").write_text("\n".join(lines[:1] + ["9.5 clouds/missing.pcd"]) + "\n")
    (bad / "clouds").mkdir()
    first = lines[0].split()[1]
    (bad / first).write_bytes((folder / first).read_bytes())
    with OxigraphStore(store) as s:
        before = {g: s.triple_count(g) for g in s.graphs()}
    out = CliRunner().invoke(main, ["--quiet", "ground", str(bad), "--store", str(store)])
    assert out.exit_code != 0
    assert "clouds.txt, line 2: cloud file 'clouds/missing.pcd' does not exist" in out.output
    with OxigraphStore(store) as s:  # the failed run left the store as it was
        assert {g: s.triple_count(g) for g in s.graphs()} == before
    assert episode_graph(json.loads((folder / "truth.json").read_text())["episode"]) in before


def test_a_truncated_cloud_is_skipped_and_named_and_the_rest_kept(grounded, tmp_path):
    import shutil

    folder, truth, _, result = grounded
    copy = tmp_path / "rec"
    shutil.copytree(folder, copy)
    victim = copy / "clouds" / truth.cloud_files[10].name
    victim.write_bytes(victim.read_bytes()[:700])
    again = ground_recording(OxigraphStore(), open_recording(copy))
    report = again.report
    assert report.clouds == len(truth.cloud_files)
    assert report.clouds_used == report.clouds - 1
    (skipped,) = report.clouds_skipped
    assert victim.name in skipped and "truncated" in skipped
    assert sorted(report.objects) == sorted(result.report.objects)


def test_six_persons_at_one_cloud_per_second(tmp_path):
    """At 1 Hz each object is carried 15 cm between two clouds every 6 s and put down while
    its hand hides it: every object is still one track, named after its class, and the
    pick-ups and put-downs are found from the hands that made the moves
    (perception/hand_carry.py; with straight lines between the clouds 1 of 54 pick-ups and no
    put-down was found)."""
    truth = write_synthetic_recording(
        tmp_path / "long", scene="long", duration_s=60.0, n_persons=6, cloud_rate_hz=1.0
    )
    result = ground_recording(OxigraphStore(), open_recording(tmp_path / "long"))
    kinds = sorted(name.rsplit("_", 1)[0] for name in result.report.objects)
    assert kinds == sorted(o["kind"] for o in truth.objects)  # 2 breads, 2 cups, 2 knives
    for scripted, cls in (("pick_up", ACT.PickUp), ("put_down", ACT.PutDown)):
        wanted = [i for i in truth.interactions if i["type"] == scripted]
        found = _found(result, cls)

        def near(p, b, e, q, b2, e2):  # same person, within half a second
            return p == q and b < e2 + 15 and b2 < e + 15

        recall = np.mean(
            [any(near(i["person_name"], i["begin_frame"], i["end_frame"], f[0][0], *f[1:])
                 for f in found) for i in wanted]
        )  # fmt: skip
        false = [f for f in found if not any(
            near(f[0][0], *f[1:], i["person_name"], i["begin_frame"], i["end_frame"])
            for i in wanted)]  # fmt: skip
        # the knives (1.6 cm thin, a third of the moves) are seen in few clouds
        assert recall >= 0.5 and not false, (scripted, recall, false)
