"""Import layers: percept's packages import downward only.

    util, strict  <-  geometry  <-  sim  <-  data  <-  models  <-  perception  <-  control  <-  eval  <-  entry points

A module may import modules of its own layer or of a lower one (an AST scan of every
``percept/**.py``, imports inside functions and under ``TYPE_CHECKING`` included), and
``import percept.control`` loads neither mujoco nor trimesh (checked in a fresh process).
"""
from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Rank of each top-level piece of percept; a module may import ranks <= its own.
LAYERS = {
    "percept": 0, "percept.util": 0, "percept.strict": 0,
    "percept.geometry": 1,
    "percept.sim": 2,
    "percept.data": 3,
    "percept.models": 4,
    "percept.perception": 5,
    "percept.control": 6,
    "percept.eval": 7,
}


def layer_of(module: str) -> tuple[str, int]:
    """(layer name, rank) of a dotted percept module name; KeyError if it is in no layer."""
    parts = module.split(".")
    name = ".".join(parts[:2]) if len(parts) > 1 else parts[0]
    if name not in LAYERS:
        raise KeyError(f"module {module!r} belongs to no import layer: add {name!r} to LAYERS in {__file__}")
    return name, LAYERS[name]


def imported_modules(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """(line, absolute module) of every percept import in ``source`` (the text of ``module``)."""
    out = []
    pkg = module.split(".") if is_package else module.split(".")[:-1]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for a in node.names:
                # ``from percept import eval`` imports the subpackage percept.eval.
                sub = f"{target}.{a.name}"
                out.append((node.lineno, sub if target == "percept" and sub in LAYERS else target))
    return sorted({(line, m) for line, m in out if m == "percept" or m.startswith("percept.")})


def layer_violations(source: str, module: str, is_package: bool = False) -> list[str]:
    """Each upward import of ``module`` as 'line: module (layer) imports target (layer)'."""
    own, rank = layer_of(module)
    bad = []
    for line, target in imported_modules(source, module, is_package):
        other, r = layer_of(target)
        if r > rank:
            bad.append(f"{module}:{line} ({own}) imports {target} ({other}, a higher layer)")
    return bad


def percept_modules():
    for path in sorted((ROOT / "percept").rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        is_pkg = rel.name == "__init__"
        parts = rel.parts[:-1] if is_pkg else rel.parts
        yield path, ".".join(parts), is_pkg


def test_imports_go_downward_only():
    bad, n = [], 0
    for path, module, is_pkg in percept_modules():
        n += 1
        bad += layer_violations(path.read_text(), module, is_pkg)
    assert n > 50, f"scanned only {n} modules"
    assert not bad, "upward imports:\n" + "\n".join(bad)


@pytest.mark.parametrize("source, module", [
    ("from percept.control.motion import step_toward\n", "percept.sim.demo"),
    ("def f():\n    import percept.eval.runner\n", "percept.control.base"),
    ("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from percept.data.labels import x\n", "percept.sim.env"),
    ("from ..control import base\n", "percept.sim.env"),
    ("from .. import eval\n", "percept.data.labels"),
    ("import percept.sim\n", "percept.geometry.se3"),
])
def test_an_upward_import_is_caught(source, module):
    assert len(layer_violations(source, module)) == 1


@pytest.mark.parametrize("source, module", [
    ("from percept.sim.observation import Command\nimport numpy\n", "percept.control.base"),
    ("from . import motion\nfrom .motion import step_toward\n", "percept.control.base"),
    ("from percept.util.registry import Registry\nimport percept\n", "percept.geometry.so3"),
])
def test_downward_and_sibling_imports_pass(source, module):
    assert layer_violations(source, module) == []


def test_relative_imports_resolve_from_a_package():
    assert imported_modules("from .base import X\n", "percept.control", is_package=True) == [(1, "percept.control.base")]
    assert imported_modules("from .base import X\n", "percept.control.direct") == [(1, "percept.control.base")]


def test_a_module_outside_every_layer_is_an_error():
    with pytest.raises(KeyError, match="percept.planning"):
        layer_violations("import numpy\n", "percept.planning.rrt")


def test_control_loads_neither_mujoco_nor_trimesh():
    code = ("import percept.control, sys; bad = [m for m in ('mujoco', 'trimesh') if m in sys.modules]; "
            "assert not bad, bad")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
