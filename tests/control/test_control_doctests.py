"""Docstring examples of percept.control run as tests."""
import doctest

import pytest

import percept.control.base
import percept.control.direct
import percept.control.motion
import percept.control.oracle

MODULES = [percept.control.base, percept.control.direct, percept.control.motion, percept.control.oracle]


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.__name__)
def test_doctests(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_motion_has_examples():
    assert doctest.testmod(percept.control.motion).attempted >= 2
