"""Episode videos: a free camera aimed at the receptacle, rendered by the harness (never shown
to the controller), written as mp4 (imageio-ffmpeg) or, failing that, as a gif."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from percept.util.io import write_file_atomic


class EpisodeRecorder:
    """Render ``env`` every ``every`` control steps at ``size`` = (height, width)."""

    def __init__(self, env, size: tuple[int, int] = (240, 320), every: int = 2):
        import mujoco

        self.env, self.every, self.frames, self.n = env, max(1, every), [], 0
        self.renderer = mujoco.Renderer(env.model, height=size[0], width=size[1])
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.distance, self.cam.azimuth, self.cam.elevation = 0.55, 135.0, -22.0
        self.option = mujoco.MjvOption()
        self.option.geomgroup[3] = 0  # hide collision geoms

    def capture(self, force: bool = False) -> None:
        self.n += 1
        if not force and (self.n - 1) % self.every:
            return
        p_rec = self.env.receptacle_pose()[:3, 3]
        p_ee = self.env.ee.pose()[:3, 3]
        self.cam.lookat[:] = 0.5 * (p_rec + p_ee) - np.array([0.0, 0.0, 0.02])
        self.cam.distance = 0.55 + 1.2 * float(np.linalg.norm(p_ee - p_rec))
        self.renderer.update_scene(self.env.data, camera=self.cam, scene_option=self.option)
        self.frames.append(self.renderer.render().copy())

    def close(self) -> None:
        self.renderer.close()


def write_video(path: str | Path, frames: list[np.ndarray], fps: float) -> str:
    """Write ``frames`` to ``path`` (.mp4); falls back to .gif. Returns the written path."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        write_file_atomic(path, lambda tmp: imageio.mimwrite(tmp, frames, fps=fps, codec="libx264",
                                                              macro_block_size=8))
        return str(path)
    except Exception:  # noqa: BLE001 - no ffmpeg: gif fallback
        gif = path.with_suffix(".gif")
        write_file_atomic(gif, lambda tmp: imageio.mimwrite(tmp, frames, duration=1.0 / fps, loop=0))
        return str(gif)
