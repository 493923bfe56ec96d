"""Offscreen video of an episode on the CPU (MUJOCO_GL=egl or osmesa), written as GIF or MP4."""
from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np


class VideoError(Exception):
    """No offscreen GL, or the frames could not be written."""


def ensure_gl() -> None:
    """Pick a CPU backend before mujoco is imported; call first thing when a video is wanted."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


class Recorder:
    def __init__(self, m, fps: int = 25, size=(480, 360)):
        import mujoco
        self.mujoco = mujoco
        w, h = size
        try:
            self.r = mujoco.Renderer(m, height=h, width=w)
        except Exception as e:  # noqa: BLE001  (GL errors come in many types)
            raise VideoError(f"cannot render offscreen with MUJOCO_GL={os.environ.get('MUJOCO_GL')}: {e}; "
                             "install libegl1 libegl-mesa0 (egl) or libosmesa6 (osmesa)") from None
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.cam.trackbodyid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        self.cam.distance, self.cam.azimuth, self.cam.elevation = 0.9, 135.0, -25.0
        self.period, self.next_t, self.fps = 1.0 / fps, 0.0, fps
        self.frames = []
        # the heightfield was filled before the renderer's context existed, so it is uploaded

    def maybe_capture(self, m, d) -> None:
        if d.time + 1e-9 < self.next_t:
            return
        self.next_t += self.period
        self.r.update_scene(d, self.cam)
        self.frames.append(self.r.render().copy())

    def close(self) -> None:
        self.r.close()

    def write(self, path: str) -> str:
        """MP4 through ffmpeg when it exists and path ends .mp4, else an animated GIF."""
        if not self.frames:
            raise VideoError("no frames were captured")
        if path.endswith(".mp4") and shutil.which("ffmpeg"):
            h, w = self.frames[0].shape[:2]
            p = subprocess.Popen(["ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                                  "-s", f"{w}x{h}", "-r", str(self.fps), "-i", "-", "-pix_fmt", "yuv420p", path],
                                 stdin=subprocess.PIPE)
            p.communicate(np.stack(self.frames).tobytes())
            return path
        from PIL import Image
        path = os.path.splitext(path)[0] + ".gif"
        imgs = [Image.fromarray(f) for f in self.frames]
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / self.fps), loop=0)
        return path
