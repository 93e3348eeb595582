"""Appearance randomisation, one module for evaluation episodes and datasets.

Two parts:

* :func:`add_background_bank` adds ``n`` table materials (MuJoCo builtin textures with random
  colours and patterns, drawn once from a seed) to a scene's spec before it is compiled;
  :func:`percept.sim.scene.build_scene` calls it for ``SceneConfig.backgrounds``.
* :func:`randomize_appearance` redraws, in place on the compiled model (no recompilation, no
  texture upload), the table material and its tiling and tint, the key / fill lights
  (position, direction, intensity, ambient, specular) and the headlight, the receptacle and
  object tints and the distractor colours.

It makes the same number of random draws whatever the configuration's flags say and never
looks at earlier draws, so an episode or a sample depends only on its own generator.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

BG_PREFIX = "bg_mat"


@dataclass
class Appearance:
    """Which appearance factors to randomise.

    table_texture: put one of the scene's background materials (``SceneConfig.backgrounds``)
      on the table, with a random tiling and tint. colors: tint the receptacle and the
      object (one random offset per body within +-``color_jitter`` of their own colours).
    lighting: random key / fill light placement, intensities and headlight.
    distractor_colors: random distractor colours (with ``colors``).
    """

    table_texture: bool = True
    colors: bool = True
    lighting: bool = True
    color_jitter: float = 0.25
    distractor_colors: bool = True

    def __post_init__(self) -> None:
        if not 0 <= self.color_jitter <= 1:
            raise ValueError(f"color_jitter must be in [0, 1], got {self.color_jitter}")


def add_background_bank(spec: mujoco.MjSpec, n: int, rng: np.random.Generator) -> None:
    """Add ``n`` materials ``bg_mat0..`` with random builtin textures (checker, gradient,
    flat; random marks and noise) to ``spec``."""
    B, M = mujoco.mjtBuiltin, mujoco.mjtMark
    builtins = [B.mjBUILTIN_CHECKER, B.mjBUILTIN_GRADIENT, B.mjBUILTIN_FLAT]
    marks = [M.mjMARK_NONE, M.mjMARK_EDGE, M.mjMARK_CROSS, M.mjMARK_RANDOM]
    for i in range(n):
        tex = spec.add_texture(
            name=f"bg_tex{i}", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=builtins[i % 3],
            width=64, height=64, rgb1=rng.uniform(0.05, 0.95, 3).tolist(), rgb2=rng.uniform(0.05, 0.95, 3).tolist(),
            mark=marks[int(rng.integers(4))], markrgb=rng.uniform(0.0, 1.0, 3).tolist(),
            random=float(rng.uniform(0.01, 0.2)))
        mat = spec.add_material(name=f"{BG_PREFIX}{i}", texrepeat=[4.0, 4.0])
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name


def _bodies_geoms(model: mujoco.MjModel, body: str) -> np.ndarray:
    return np.flatnonzero(model.geom_bodyid == model.body(body).id)


def randomize_appearance(model: mujoco.MjModel, rng: np.random.Generator, cfg: Appearance,
                         base_rgba: np.ndarray) -> bool:
    """Randomise ``model`` in place (see the module docstring).

    base_rgba: (ngeom, 4) the geoms' original colours (tints are drawn around them, so
    repeated calls do not drift). Returns whether texture pixels changed (never: the bank's
    textures are uploaded once with the model), for callers that re-upload textures.
    """
    m = model
    bank = [i for i in range(m.nmat) if m.material(i).name.startswith(BG_PREFIX)]
    # Table: 1 integer, 2 + 3 uniforms.
    k = int(rng.integers(max(1, len(bank))))
    repeat, tint = rng.uniform(1.0, 12.0, 2), rng.uniform(0.6, 1.0, 3)
    if cfg.table_texture and bank:
        table = m.geom("table:table").id
        mat = bank[k]
        m.geom_matid[table] = mat
        m.mat_texrepeat[mat] = repeat
        m.mat_rgba[mat, :3] = tint
    # Lights: 2 x 15 uniforms + 2 for the headlight.
    for name, lo, hi, z in (("key_light", 0.3, 0.85, (0.6, 1.5)), ("fill_light", 0.0, 0.4, (0.5, 1.2))):
        pos = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(*z)])
        target = np.append(rng.uniform(-0.15, 0.15, 2), 0.0)
        diffuse = rng.uniform(lo, hi) * rng.uniform(0.85, 1.0, 3)
        ambient, specular = rng.uniform(0.0, 0.15), rng.uniform(0.0, 0.4)
        if cfg.lighting:
            lid = m.light(name).id
            m.light_pos[lid] = pos
            m.light_dir[lid] = (target - pos) / np.linalg.norm(target - pos)
            m.light_diffuse[lid] = diffuse
            m.light_ambient[lid] = ambient
            m.light_specular[lid] = specular
    head_ambient, head_diffuse = rng.uniform(0.0, 0.2), rng.uniform(0.0, 0.4)
    if cfg.lighting:
        m.vis.headlight.ambient[:] = head_ambient
        m.vis.headlight.diffuse[:] = head_diffuse
    # Part tints: 3 uniforms per body.
    j = cfg.color_jitter
    for body in ("receptacle", "object"):
        offset = rng.uniform(-1.0, 1.0, 3) * j
        if cfg.colors:
            idx = _bodies_geoms(m, body)
            m.geom_rgba[idx, :3] = np.clip(base_rgba[idx, :3] + offset, 0.02, 1.0)
    # Distractors: 3 uniforms each.
    for g in range(m.ngeom):
        if m.geom(g).name.endswith(":distractor"):
            rgb = rng.uniform(0.05, 0.95, 3)
            if cfg.colors and cfg.distractor_colors:
                m.geom_rgba[g, :3] = rgb
    return False
