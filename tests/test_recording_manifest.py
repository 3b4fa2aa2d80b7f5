"""Recording manifests: sources, mounts, cloud lists, and clear errors for bad ones."""

from __future__ import annotations

import numpy as np
import pytest

from kg.synthetic.skeletons import make_skeleton_scene
from perception.recording_manifest import ManifestError, read_cloud_list, read_manifest


@pytest.fixture(scope="module")
def skeleton_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "skeletons.skeleton"
    make_skeleton_scene(seed=3).write_ntu(path)
    return path


def _write(folder, text):
    (folder / "recording.toml").write_text(text)
    return folder / "recording.toml"


def test_manifest_mounts_the_kinect_in_the_map(tmp_path, skeleton_file):
    (tmp_path / "s.skeleton").write_bytes(skeleton_file.read_bytes())
    (tmp_path / "poses.txt").write_text("0 1 2 0 0 0 0 1\n100 1 2 0 0 0 0 1\n")
    rec = read_manifest(
        _write(
            tmp_path,
            'episode = "e1"\n[skeletons]\nfile = "s.skeleton"\n'
            'mount = { parent = "base_link", translation = [0.0, 0.0, 1.0], axes = "kinect" }\n'
            '[poses]\nfile = "poses.txt"\n',
        )
    )
    assert rec.episode_id == "e1" and rec.skeletons.format == "ntu"
    out, ok = rec.transforms().transform_points(
        np.array([[[0.0, 0.0, 2.0]]]), np.array([5.0]), source="kinect"
    )
    assert ok.all()
    np.testing.assert_allclose(out[0, 0], [3.0, 2.0, 1.0], atol=1e-12)  # 2 m ahead of the robot


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('[skeletons]\nfile = "missing.skeleton"\n', "does not exist"),
        ('[skeletons]\nfile = "s.skeleton"\nfrmae = "k"\n', r"unknown key\(s\) \['frmae'\]"),
        ('episode = "x"\n', "neither \\[skeletons\\] nor \\[clouds\\]"),
        ('[skeletons]\nfile = "s.skeleton"\nmount = { axes = "zed" }\n', "mount axes 'zed'"),
        (
            '[skeletons]\nfile = "s.skeleton"\nmount = { parent = "base_link" }\n',
            "add a \\[poses\\]",
        ),
        ("[skeletons\n", "not valid TOML"),
        ('[skeletons]\nfile = "s.dat"\n', "cannot tell the skeleton format"),
    ],
)
def test_bad_manifests_name_the_key(tmp_path, skeleton_file, text, message):
    (tmp_path / "s.skeleton").write_bytes(skeleton_file.read_bytes())
    (tmp_path / "s.dat").write_text("x")
    with pytest.raises(ManifestError, match=message):
        read_manifest(_write(tmp_path, text))


def test_cloud_lists_are_checked_line_by_line(tmp_path):
    (tmp_path / "a.pcd").write_text("")
    (tmp_path / "b.pcd").write_text("")
    lst = tmp_path / "clouds.txt"
    lst.write_text("# timestamp path\n0.0 a.pcd\n0.2 b.pcd\n")
    times, files = read_cloud_list(lst)
    assert times.tolist() == [0.0, 0.2] and [f.name for f in files] == ["a.pcd", "b.pcd"]
    lst.write_text("0.2 a.pcd\n0.1 b.pcd\n")
    with pytest.raises(ManifestError, match=r"clouds.txt, line 2: timestamp 0.1 is not after"):
        read_cloud_list(lst)
    lst.write_text("0.0 a.pcd\n0.1 c.pcd\n")
    with pytest.raises(ManifestError, match=r"line 2: cloud file 'c.pcd' does not exist"):
        read_cloud_list(lst)
