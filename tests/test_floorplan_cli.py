"""``scenekg floorplan MAP...``: pipeline, store, picture and summary from the command line."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from kg.base.vocab import map_graph
from kg.cli import main
from kg.cli.floorplan import map_id_for
from kg.stores.factory import open_store
from kg.stores.query_files import find_query, run_query
from kg.synthetic.scan import layout_rooms, make_building_scan, write_scan


@pytest.fixture(scope="module")
def small_scan(tmp_path_factory):
    """Four offices along a corridor, written as PLY."""
    points, truth = make_building_scan(3, layout=layout_rooms(4, name="four"), n_points=600_000)
    path = tmp_path_factory.mktemp("scan") / "four offices.ply"
    write_scan(path, points)
    return path, truth


def test_floorplan_loads_the_map_graph_and_writes_the_picture(small_scan, tmp_path):
    path, truth = small_scan
    store_dir = tmp_path / "store"
    result = CliRunner().invoke(
        main,
        [
            "-q",
            "floorplan",
            str(path),
            "--store",
            str(store_dir),
            "--png-dir",
            str(tmp_path),
            "--ontology",
        ],
    )
    assert result.exit_code == 0, result.output
    assert "Map four-offices:" in result.output
    assert "4 rooms, 1 corridors, 4 openings" in result.output
    assert (tmp_path / "floorplan_four-offices.png").stat().st_size > 10_000
    with open_store(store_dir) as store:
        assert map_graph("four-offices") in store.graphs()
        rows = run_query(store, find_query("floor_plan"))
    pairs = {
        frozenset((str(r["structure"]).rsplit("/", 1)[1], str(r["connectedTo"]).rsplit("/", 1)[1]))
        for r in rows
        if r["connectedTo"] is not None
    }
    assert pairs == {frozenset(("corridor_1", f"room_{k}")) for k in range(1, 5)}
    assert len(truth.connections()) == len(pairs)


def test_millimetre_clouds_fail_with_advice_and_scale_fixes_them(tmp_path):
    points, _ = make_building_scan(3, layout=layout_rooms(2), n_points=200_000)
    path = write_scan(tmp_path / "mm.xyz", points * 1000.0)
    runner = CliRunner()
    bad = runner.invoke(main, ["-q", "floorplan", str(path), "--no-png"])
    assert bad.exit_code != 0 and "--scale 0.001" in bad.output
    good = runner.invoke(main, ["-q", "floorplan", str(path), "--no-png", "--scale", "0.001"])
    assert good.exit_code == 0, good.output
    assert "rooms" in good.output


def test_an_empty_cloud_is_an_empty_plan_not_a_crash(tmp_path):
    path = tmp_path / "empty.xyz"
    np.savetxt(path, np.full((5, 3), np.nan))
    result = CliRunner().invoke(main, ["-q", "floorplan", str(path), "--no-png"])
    assert result.exit_code == 0, result.output
    assert "5 with NaN/inf coordinates dropped" in result.output
    assert "empty floor plan: empty cloud" in result.output


def test_bad_options_are_explained(small_scan, tmp_path):
    path, _ = small_scan
    runner = CliRunner()
    res = runner.invoke(main, ["-q", "floorplan", str(path), "-p", "voxel=1", "--no-png"])
    assert res.exit_code != 0 and "FloorPlanParams" in res.output
    res = runner.invoke(
        main, ["-q", "floorplan", str(path), str(path), "--map-id", "x", "--no-png"]
    )
    assert res.exit_code != 0 and "--map-id names one map" in res.output
    assert map_id_for(tmp_path / "a b?.pcd") == "a-b"
