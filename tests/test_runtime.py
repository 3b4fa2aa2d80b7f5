"""kg.base.runtime.tune_memory: numpy's huge-page advice off only under a stalling THP policy, and
never against the user's NUMPY_MADVISE_HUGEPAGE."""

from __future__ import annotations

import numpy as np
import pytest

from kg.base.runtime import thp_defrag_policy, tune_memory, usable_cores

_CORE = getattr(np, "_core", None) or np.core


@pytest.fixture
def restore_advice():
    before = _CORE.multiarray._get_madvise_hugepage()
    yield
    _CORE.multiarray._set_madvise_hugepage(before)


def _policy_file(tmp_path, text: str):
    p = tmp_path / "defrag"
    p.write_text(text)
    return p


def test_reads_the_bracketed_policy(tmp_path):
    p = _policy_file(tmp_path, "always defer defer+madvise [madvise] never\n")
    assert thp_defrag_policy(p) == "madvise"
    assert thp_defrag_policy(tmp_path / "absent") is None


@pytest.mark.parametrize("policy", ["madvise", "always"])
def test_advice_off_where_faults_compact(tmp_path, monkeypatch, restore_advice, policy):
    monkeypatch.delenv("NUMPY_MADVISE_HUGEPAGE", raising=False)
    _CORE.multiarray._set_madvise_hugepage(True)
    note = tune_memory(_policy_file(tmp_path, f"always defer [{policy}] never"))
    assert note == f"numpy huge-page advice off (THP defrag: {policy})"
    assert _CORE.multiarray._get_madvise_hugepage() is False


@pytest.mark.parametrize("text", ["always [defer] madvise never", "always madvise [never]", None])
def test_advice_left_alone_otherwise(tmp_path, monkeypatch, restore_advice, text):
    monkeypatch.delenv("NUMPY_MADVISE_HUGEPAGE", raising=False)
    _CORE.multiarray._set_madvise_hugepage(True)
    path = _policy_file(tmp_path, text) if text else tmp_path / "absent"
    assert "left as numpy set it" in tune_memory(path)
    assert _CORE.multiarray._get_madvise_hugepage() is True


def test_the_users_environment_variable_wins(tmp_path, monkeypatch, restore_advice):
    monkeypatch.setenv("NUMPY_MADVISE_HUGEPAGE", "1")
    _CORE.multiarray._set_madvise_hugepage(True)
    note = tune_memory(_policy_file(tmp_path, "[madvise]"))
    assert note == "numpy huge-page advice as NUMPY_MADVISE_HUGEPAGE=1"
    assert _CORE.multiarray._get_madvise_hugepage() is True


def test_usable_cores_is_the_affinity_where_there_is_one():
    import os

    expected = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert usable_cores() == expected >= 1
