"""Dataset fixtures: one tiny dataset of each kind per test session (a few seconds in all).

Other test folders can make their own with ``percept.data.testing.tiny_dataset(kind, root)``.
"""
import os

import pytest  # noqa: E402

from percept.data.testing import tiny_dataset  # noqa: E402


@pytest.fixture(scope="session")
def tiny_root(tmp_path_factory):
    return tmp_path_factory.mktemp("tiny_datasets")


@pytest.fixture(scope="session")
def tiny_ring(tiny_root):
    return tiny_dataset("ring_seg", tiny_root)


@pytest.fixture(scope="session")
def tiny_obb(tiny_root):
    return tiny_dataset("obb_keypoints", tiny_root)


@pytest.fixture(scope="session")
def tiny_pairs(tiny_root):
    return tiny_dataset("pose_pairs", tiny_root)
