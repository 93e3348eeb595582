"""Repository rules that code review alone keeps forgetting: the conventions the code cites
live in the repo, the doctests are part of the default run, MUJOCO_GL is chosen in one place."""
from __future__ import annotations

import doctest
import importlib
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# Spelled in two pieces so this file does not cite the file it forbids citing.
OUTSIDE_SPEC = "DESIGN" + ".md"
CHECKED = ["percept", "tests", "configs", "docs", "benchmarks", "README.md"]
TEXT_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".toml", ".txt", ".json", ".cfg", ".ini"}


def _text_files(roots: list[str]):
    for name in roots:
        root = REPO / name
        paths = [root] if root.is_file() else sorted(root.rglob("*"))
        for p in paths:
            if p.is_file() and p.suffix in TEXT_SUFFIXES and "__pycache__" not in p.parts:
                yield p


def test_no_file_cites_the_design_notes_outside_the_repo():
    """The conventions are in docs/conventions.md; a file outside the repo is no reference.
    (Fails on a branch until every helper branch that removes its citations is merged.)"""
    hits = [f"{p.relative_to(REPO)}:{i}" for p in _text_files(CHECKED)
            for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1) if OUTSIDE_SPEC in line]
    assert not hits, f"cite docs/conventions.md instead of {OUTSIDE_SPEC}: {', '.join(hits)}"


def test_files_named_in_the_conventions_exist():
    text = (REPO / "docs" / "conventions.md").read_text()
    named = set(re.findall(r"`((?:percept|tests|benchmarks|configs)/[\w/.-]+\.(?:py|md|yaml))`", text))
    named |= set(re.findall(r"\((?:`)?((?:percept|tests)/[\w/.-]+\.py)", text))
    assert len(named) >= 8, named  # the page names its sources
    missing = sorted(n for n in named if not (REPO / n).exists())
    assert not missing, f"docs/conventions.md names files that do not exist: {missing}"


def test_default_run_collects_the_doctests_of_percept():
    opts = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "percept" in opts["testpaths"] and "tests" in opts["testpaths"]
    assert "--doctest-modules" in opts["addopts"]
    assert "-m 'not slow'" in opts["addopts"]


@pytest.mark.parametrize("name", ["so3", "se3", "camera", "fitting"])
def test_every_geometry_module_has_examples(name):
    """The geometry modules document themselves by example; losing them all goes unnoticed
    by --doctest-modules (a module without examples simply collects nothing)."""
    mod = importlib.import_module(f"percept.geometry.{name}")
    examples = sum(len(t.examples) for t in doctest.DocTestFinder().find(mod))
    assert examples > 0, f"no doctest examples in percept.geometry.{name}"


SETS_GL = re.compile(r"""environ(?:\.setdefault\(\s*["']MUJOCO_GL["']|\[\s*["']MUJOCO_GL["']\s*\]\s*=[^=])""")


def test_mujoco_gl_is_chosen_in_one_place():
    """percept/__init__.py sets MUJOCO_GL; everything else imports percept before mujoco.
    (Fails on a branch until every helper branch that removes its own setting is merged.)"""
    roots = ["percept", "tests", "benchmarks", "eval.py", "generate.py"]
    places = [f"{p.relative_to(REPO)}:{i}" for p in _text_files(roots) if p.suffix == ".py"
              for i, line in enumerate(p.read_text().splitlines(), 1) if SETS_GL.search(line)]
    home = [x for x in places if x.startswith("percept/__init__.py:")]
    others = [x for x in places if x not in home]
    assert len(home) == 1, "percept/__init__.py must set MUJOCO_GL (once)"
    assert not others, f"MUJOCO_GL set outside percept/__init__.py: {', '.join(others)}"


def test_importing_percept_first_gives_mujoco_egl(tmp_path):
    """In a fresh interpreter with MUJOCO_GL unset, ``import percept`` before mujoco is all it
    takes for mujoco to pick its EGL context (it reads the variable once, when imported)."""
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    code = "import percept, mujoco, os; print(os.environ['MUJOCO_GL'], mujoco.GLContext.__module__)"
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["egl", "mujoco.egl"]
