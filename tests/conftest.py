"""Shared test setup. Importing percept chooses offscreen EGL rendering (MUJOCO_GL, set in
percept/__init__.py only) before any test module imports mujoco."""
import percept  # noqa: F401
