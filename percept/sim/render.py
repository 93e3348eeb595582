"""Camera sensors: RGB, metric depth, per-class segmentation, intrinsics, extrinsics.

Depth is metric distance along the optical axis (MuJoCo's convention), in m.
Extrinsics are returned as ``T_BC`` for the OpenCV optical frame C (x right,
y down, z forward); see :mod:`percept.geometry.camera`. All returned buffers
are copies, safe to keep after the next render.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from percept.geometry.camera import Intrinsics, mjcam_to_optical
from percept.sim.cameras import DepthNoise  # noqa: F401  (re-exported: the sensor model lives with the cameras)
from percept.sim.scene import COLLISION_GROUP, Scene


@dataclass
class Frame:
    """One camera frame. rgb: (H, W, 3) uint8; depth: (H, W) float32 m (0 = no return);
    seg: (H, W) int32 class ids (see ``CLASS_IDS``); geom: (H, W) int32 geom ids (-1 none)."""

    rgb: np.ndarray | None = None
    depth: np.ndarray | None = None
    seg: np.ndarray | None = None
    geom: np.ndarray | None = None


class _Pass:
    """One offscreen GL context + MjrContext at a fixed resolution.

    Unlike ``mujoco.Renderer`` it reads RGB and depth from a *single* render
    pass (one mjr_render + one mjr_readPixels), which halves RGB-D cost.
    """

    def __init__(self, model: mujoco.MjModel, width: int, height: int):
        from mujoco import gl_context

        self.model, self.width, self.height = model, width, height
        self.gl = gl_context.GLContext(width, height)
        self.gl.make_current()
        self.ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.ctx)
        self.ctx.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self.scene = mujoco.MjvScene(model, maxgeom=1000)
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        extent = model.stat.extent
        zn, zf = np.float32(model.vis.map.znear * extent), np.float32(model.vis.map.zfar * extent)
        c = -(zf + zn) / (zf - zn)
        d = -(np.float32(2) * zf * zn) / (zf - zn)
        self._c, self._d = np.float32(-0.5) * c - np.float32(0.5), np.float32(-0.5) * d  # reversed-Z

    def render(self, data, cam_id: int, option, rgb: bool, depth: bool, seg: bool):
        self.gl.make_current()
        self.cam.fixedcamid = cam_id
        mujoco.mjv_updateScene(self.model, data, option, None, self.cam, mujoco.mjtCatBit.mjCAT_ALL.value, self.scene)
        out_rgb = out_depth = out_seg = None
        if rgb or depth:
            buf_rgb = np.empty((self.height, self.width, 3), np.uint8) if rgb else None
            buf_d = np.empty((self.height, self.width), np.float32) if depth else None
            mujoco.mjr_render(self.rect, self.scene, self.ctx)
            mujoco.mjr_readPixels(buf_rgb, buf_d, self.rect, self.ctx)
            if rgb:
                out_rgb = np.flipud(buf_rgb).copy()
            if depth:
                metric = self._d / (buf_d.astype(np.float64) + self._c)  # undo the projection
                out_depth = np.flipud(metric).astype(np.float32)
        if seg:
            flags = self.scene.flags
            old = flags.copy()
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
            flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
            flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False  # ids need no shadow map (it is the costly pass)
            try:
                buf = np.empty((self.height, self.width, 3), np.uint8)
                mujoco.mjr_render(self.rect, self.scene, self.ctx)
                mujoco.mjr_readPixels(buf, None, self.rect, self.ctx)
            finally:
                np.copyto(flags, old)
            segid = buf[..., 0].astype(np.int32) + (buf[..., 1].astype(np.int32) << 8) + (buf[..., 2].astype(np.int32) << 16)
            n = self.scene.ngeom
            lut = np.full(n + 2, -1, np.int32)  # segid 0 is background
            for g in self.scene.geoms[:n]:
                if g.segid != -1 and g.objtype == int(mujoco.mjtObj.mjOBJ_GEOM):
                    lut[g.segid + 1] = g.objid
            out_seg = np.flipud(lut[np.clip(segid, 0, n + 1)]).copy()
        return out_rgb, out_depth, out_seg

    def close(self) -> None:
        self.ctx.free()
        self.gl.free()


class SceneRenderer:
    """Offscreen renderer for every camera of a scene (one GL context per resolution)."""

    def __init__(self, scene: Scene):
        self.scene = scene
        self.model = scene.model
        self.cameras = {c.name: c for c in scene.config.cameras}
        self._passes: dict[tuple[int, int], _Pass] = {}
        self.option = mujoco.MjvOption()
        self.option.geomgroup[COLLISION_GROUP] = 0

    def _pass(self, width: int, height: int) -> _Pass:
        key = (width, height)
        if key not in self._passes:
            self._passes[key] = _Pass(self.model, width, height)
        return self._passes[key]

    def _spec(self, camera: str):
        if camera not in self.cameras:
            raise KeyError(f"unknown camera {camera!r}; cameras in this scene: {', '.join(self.cameras)}")
        return self.cameras[camera]

    def intrinsics(self, camera: str) -> Intrinsics:
        return self._spec(camera).intrinsics()

    def extrinsics(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """True T_BC (4, 4) of the optical frame in the world frame."""
        self._spec(camera)
        cid = self.model.camera(camera).id
        T = np.eye(4)
        T[:3, :3] = data.cam_xmat[cid].reshape(3, 3)
        T[:3, 3] = data.cam_xpos[cid]
        return mjcam_to_optical(T)

    def render(self, data: mujoco.MjData, camera: str, rgb: bool = True, depth: bool = False,
               seg: bool = False) -> Frame:
        """Render the requested modalities from ``camera`` for the current ``data``."""
        c = self._spec(camera)
        p = self._pass(c.width, c.height)
        out_rgb, out_depth, geom = p.render(data, self.model.camera(camera).id, self.option, rgb, depth, seg)
        out = Frame(rgb=out_rgb, depth=out_depth)
        if seg:
            out.geom = geom
            out.seg = np.where(geom >= 0, self.scene.geom_class[np.clip(geom, 0, None)], 0).astype(np.int32)
        return out

    def upload_textures(self) -> None:
        """Re-upload texture pixels to every GL context (after randomizing ``model.tex_data``)."""
        for p in self._passes.values():
            p.gl.make_current()
            for tid in range(self.model.ntex):
                mujoco.mjr_uploadTexture(self.model, p.ctx, tid)

    def close(self) -> None:
        for p in self._passes.values():
            p.close()
        self._passes.clear()
