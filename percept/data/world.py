"""The scene a dataset generator poses and renders: the evaluation scene, without physics.

:class:`PartWorld` builds one part's scene with :func:`percept.sim.scene.build_scene` (the same
table, lights, background bank, end-effector, distractor slots and camera presets as an
evaluation episode), renders it with :class:`percept.sim.render.SceneRenderer`, randomises
it with :func:`percept.sim.randomize.randomize_appearance` and places distractors with
:func:`percept.sim.distractors.place_distractors`. A sample is made by setting poses (mocap,
end-effector joints), running ``mj_kinematics`` + ``mj_camlight`` and rendering; physics
never runs.
"""
from __future__ import annotations

import mujoco
import numpy as np

from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import mat_to_quat, rot_z
from percept.sim.distractors import HIDDEN_GROUP, HIDDEN_Z, in_view, place_distractors
from percept.sim.parts import CLASS_IDS
from percept.sim.randomize import Appearance, randomize_appearance
from percept.sim.render import SceneRenderer
from percept.sim.robot import FloatingEndEffector, ImpedanceParams
from percept.sim.scene import MAX_DISTRACTORS, CameraSpec, SceneConfig, build_scene


class PartWorld:
    """One part's scene, posed without physics and rendered from one eye-in-hand camera."""

    def __init__(self, part: str, camera: CameraSpec, appearance: Appearance, bank_seed: int,
                 held_object: bool = True, distractors: int = MAX_DISTRACTORS,
                 table_half: tuple[float, float] = (0.8, 0.6), backgrounds: int = 24, shadowsize: int = 0):
        if camera.mount != "hand":
            raise ValueError(f"dataset camera {camera.name!r} must be mounted on the hand, got {camera.mount!r}")
        self.scene = build_scene(SceneConfig(part=part, cameras=[camera], distractors=distractors,
                                             table_half=tuple(table_half), backgrounds=backgrounds,
                                             background_seed=bank_seed, shadowsize=shadowsize))
        self.camera = camera
        self.part = self.scene.part
        m = self.model = self.scene.model
        self.data = mujoco.MjData(m)
        self.renderer = SceneRenderer(self.scene)
        self.ee = FloatingEndEffector(m, self.data, ImpedanceParams(), 0.0)
        self.appearance, self.held_object = appearance, held_object
        self.K: Intrinsics = self.renderer.intrinsics(camera.name)
        self.rec_mocap = int(m.body_mocapid[m.body("receptacle").id])
        self.obj_qadr = int(m.jnt_qposadr[m.joint("object_free").id])
        body = m.geom_bodyid
        self.rec_geom = body == m.body("receptacle").id  # (ngeom,) bool
        self.feature_geom = self.rec_geom & (self.scene.geom_class == CLASS_IDS["receptacle_feature"])
        self.obj_geoms = np.flatnonzero(body == m.body("object").id)
        self.base_rgba = m.geom_rgba.copy()
        if not held_object:  # the object is parked out of every view
            visual = self.obj_geoms[m.geom_group[self.obj_geoms] < 3]
            m.geom_group[visual] = HIDDEN_GROUP
        # Hand-eye transform T_EC, measured from the compiled model.
        self.ee.place(np.eye(4), self.part.grasp.width)
        self.forward()
        self.T_EC = inv_pose(self.ee.pose()) @ self.renderer.extrinsics(self.data, camera.name)
        self.T_CE = inv_pose(self.T_EC)

    # --- poses -------------------------------------------------------------------
    def set_receptacle(self, T_BH: np.ndarray) -> None:
        self.data.mocap_pos[self.rec_mocap] = T_BH[:3, 3]
        self.data.mocap_quat[self.rec_mocap] = mat_to_quat(T_BH[:3, :3])

    def set_ee(self, T_BE: np.ndarray) -> None:
        """Put the end-effector (and, if held, the object in its nominal grasp) at ``T_BE``."""
        grasp = self.part.grasp
        self.ee.place(T_BE, grasp.width)
        a = self.obj_qadr
        if self.held_object:
            T_BO = T_BE @ inv_pose(grasp.T_OG)
            self.data.qpos[a:a + 3] = T_BO[:3, 3]
            self.data.qpos[a + 3:a + 7] = mat_to_quat(T_BO[:3, :3])
        else:
            self.data.qpos[a:a + 3] = (0.0, 0.0, HIDDEN_Z)
            self.data.qpos[a + 3:a + 7] = (1.0, 0.0, 0.0, 0.0)

    def set_camera(self, T_BC: np.ndarray) -> np.ndarray:
        """Move the end-effector so the wrist camera's optical frame is at ``T_BC``; returns T_BE."""
        T_BE = T_BC @ self.T_CE
        self.set_ee(T_BE)
        return T_BE

    def place_distractors(self, rng: np.random.Generator, count: int, T_BC: np.ndarray, keep_out: np.ndarray,
                          keep_out_r: float) -> int:
        """Stand up to ``count`` distractors on the table where the camera at ``T_BC`` sees them,
        clear of the disc (``keep_out`` xy, ``keep_out_r`` m) around the receptacle; returns
        the number placed (:func:`percept.sim.distractors.place_distractors`)."""
        placed = place_distractors(self.model, self.data, rng, count, in_view(T_BC, self.K), keep_out,
                                   keep_out_r, self.scene.config.table_half)
        return int(placed.sum())

    def forward(self) -> None:
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)

    def randomize_appearance(self, rng: np.random.Generator) -> None:
        """Table material, lighting and colours for one sample (a fixed number of draws)."""
        randomize_appearance(self.model, rng, self.appearance, self.base_rgba)

    # --- sensing -------------------------------------------------------------------
    def T_BC(self) -> np.ndarray:
        return self.renderer.extrinsics(self.data, self.camera.name)

    def render(self, depth: bool, seg: bool):
        """Frame(rgb, depth m, seg classes, geom ids) from the wrist camera (after ``forward``)."""
        return self.renderer.render(self.data, self.camera.name, rgb=True, depth=depth, seg=seg)

    def close(self) -> None:
        self.renderer.close()


def pose_xy_yaw(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    return make_pose(rot_z(yaw), [x, y, z])
