"""Shared test setup. Importing percept chooses offscreen EGL rendering (MUJOCO_GL, set in
percept/__init__.py only) before any test module imports mujoco.

One tiny dataset of each kind per test session (``percept.data.testing.tiny_dataset``: 8
samples at 64 x 64, about a second each), shared by the data, models and perception tests.
Tests read them and never write into them.
"""
import percept  # noqa: F401
import pytest

from percept.data.testing import tiny_dataset

KINDS = ("ring_seg", "obb_keypoints", "pose_pairs")


@pytest.fixture(scope="session")
def tiny_root(tmp_path_factory):
    return tmp_path_factory.mktemp("tiny_datasets")


@pytest.fixture(scope="session")
def tiny_roots(tiny_root):
    """{kind: path} of the session's tiny datasets."""
    return {k: tiny_dataset(k, tiny_root) for k in KINDS}


@pytest.fixture(scope="session")
def tiny_ring(tiny_roots):
    return tiny_roots["ring_seg"]


@pytest.fixture(scope="session")
def tiny_obb(tiny_roots):
    return tiny_roots["obb_keypoints"]


@pytest.fixture(scope="session")
def tiny_pairs(tiny_roots):
    return tiny_roots["pose_pairs"]
