"""A video of a run: the arm, and a translucent ghost of it at the reference, off screen.

MuJoCo's off-screen renderer needs an OpenGL context without a screen: EGL
(Debian's ``libegl1``, ``libegl-mesa0``, ``libgl1-mesa-dri``, ``libgbm1``; Mesa's
software rasteriser when there is no GPU) or OSMesa (``libosmesa6``). MuJoCo
picks it from ``MUJOCO_GL`` when it is first imported; on Linux with no
display, :mod:`fosmc.mujoco` sets ``MUJOCO_GL=egl`` unless it is set already.

A ``.gif`` is written with Pillow (a dependency of matplotlib); an ``.mp4``
(H.264) with the ``ffmpeg`` program: the one on the PATH, else the one that the
``imageio-ffmpeg`` package ships (in the ``mujoco`` extra).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import mujoco
import numpy as np

from .._validation import check_int, check_positive, check_type
from ..sim import SimulationResult
from .model import Plant, load

__all__ = ["FORMATS", "render"]

FORMATS = (".gif", ".mp4")
_GHOST = (0.2, 0.8, 0.3, 0.35)  # the reference arm's colour, translucent green


def _renderer(m: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """MuJoCo's off-screen renderer, or a RuntimeError saying why there is none."""
    m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), width)
    m.vis.global_.offheight = max(int(m.vis.global_.offheight), height)
    try:
        return mujoco.Renderer(m, height, width)
    except Exception as exc:  # the GL backends raise many kinds
        import os

        raise RuntimeError(
            f"MuJoCo cannot render off screen here (MUJOCO_GL = "
            f"{os.environ.get('MUJOCO_GL', 'unset')!r}; MuJoCo reads it when first imported): "
            f"{type(exc).__name__}: {exc}. It needs EGL (apt-get install libegl1 libegl-mesa0 "
            "libgl1-mesa-dri libgbm1; MUJOCO_GL=egl) or OSMesa (libosmesa6; "
            "MUJOCO_GL=osmesa), set before mujoco is first imported"
        ) from None


def _camera(m: mujoco.MjModel, d: mujoco.MjData) -> mujoco.MjvCamera:
    """A free camera on the arm's centre, from the front left and a little above."""
    cam = mujoco.MjvCamera()
    mujoco.mj_forward(m, d)
    cam.lookat[:] = m.stat.center
    cam.distance = 1.6 * float(m.stat.extent)
    cam.azimuth, cam.elevation = 135.0, -20.0
    return cam


def render(model: object, result: SimulationResult, path: str | Path, *, fps: float = 25.0,
           width: int = 480, height: int = 360, ghost: bool = True) -> Path:  # fmt: skip
    """Write a video of ``result``: the arm at q(t), and (``ghost``) at q_d(t).

    Parameters
    ----------
    model : fosmc robot, mujoco.MjModel, path or Plant
        The arm that ran (:func:`fosmc.mujoco.load`); its joints must be those of
        ``result``. A model with no geometry (a URDF read without its meshes) is
        drawn as the capsules of :func:`~fosmc.mujoco.to_mjcf`.
    result : SimulationResult
        A run of :func:`fosmc.simulate` (engine="mujoco") or of :func:`fosmc.simulate`.
    path : str or Path
        The video: ``.gif`` or ``.mp4`` (see the module docstring).
    fps : float, default 25
        Frames per second of simulated time (one frame every 1/fps s of the run), > 0.
    width, height : int, default 480, 360
        Pixels.
    ghost : bool, default True
        Draw the reference arm as a translucent ghost.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        If the format is not one of :data:`FORMATS`, the joints disagree, or
        ``result`` holds a non-finite q or q_d (nothing is written then).
    RuntimeError
        If MuJoCo cannot render off screen here, or ffmpeg is missing or fails.
    """
    check_type("result", result, SimulationResult, "a fosmc.SimulationResult")
    for name in ("q", "q_ref") if ghost else ("q",):
        a = np.asarray(getattr(result, name))
        if not np.all(np.isfinite(a)):
            k, j = (int(i) for i in np.argwhere(~np.isfinite(a))[0])
            raise ValueError(f"result.{name} must be finite to be drawn; sample {k} (t = "
                             f"{result.time[k]:g} s), joint {j} is {a[k, j]}")  # fmt: skip
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"{path}: a video must be one of {', '.join(FORMATS)}")
    fps = check_positive("fps", fps)
    width, height = check_int("width", width, 16, 8192), check_int("height", height, 16, 8192)
    ffmpeg = _ffmpeg(path) if path.suffix.lower() == ".mp4" else None
    plant = model if isinstance(model, Plant) else load(model)
    if plant.model.ngeom == 0:  # a URDF read without its meshes: draw fosmc's model of it
        plant = load(plant.robot)
    m = plant.model
    if result.q.shape[1] != m.nv:
        raise ValueError(f"the result has {result.q.shape[1]} joints, the model {m.nv}")
    d, dref = mujoco.MjData(m), mujoco.MjData(m)
    r = _renderer(m, width, height)
    t = result.time
    frames_t = np.arange(0.0, t[-1] + 1e-12, 1.0 / fps)
    idx = np.searchsorted(t, frames_t - 1e-12).clip(0, t.size - 1)
    cam = _camera(m, d)
    opt, pert = mujoco.MjvOption(), mujoco.MjvPerturb()
    frames = []
    try:
        for k in idx:
            d.qpos[:] = result.q[k]
            mujoco.mj_kinematics(m, d)
            r.update_scene(d, camera=cam)
            if ghost:
                dref.qpos[:] = result.q_ref[k]
                mujoco.mj_kinematics(m, dref)
                scn = r.scene
                first = scn.ngeom
                mujoco.mjv_addGeoms(m, dref, opt, pert, int(mujoco.mjtCatBit.mjCAT_DYNAMIC), scn)
                for g in range(first, scn.ngeom):
                    scn.geoms[g].rgba[:] = _GHOST
            frames.append(r.render().copy())
    finally:
        r.close()
    _write(path, frames, fps, ffmpeg)
    return path


def _ffmpeg(path: Path) -> str:
    """The ffmpeg program: on the PATH, else imageio-ffmpeg's; or a RuntimeError."""
    exe = shutil.which("ffmpeg")
    if exe is not None:
        return exe
    try:
        import imageio_ffmpeg
    except ImportError:
        raise RuntimeError(f"{path}: writing .mp4 needs the ffmpeg program (pip install "
                           "imageio-ffmpeg, or apt-get install ffmpeg); a .gif needs nothing "
                           "more") from None  # fmt: skip
    return imageio_ffmpeg.get_ffmpeg_exe()


def _write(path: Path, frames: list[np.ndarray], fps: float, ffmpeg: str | None) -> None:
    """Frames (H, W, 3) uint8 to a GIF (Pillow) or an MP4 (ffmpeg, H.264)."""
    if path.suffix.lower() == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(path, save_all=True, append_images=images[1:], loop=0,
                       duration=max(round(1000 / fps), 20))  # fmt: skip
        return
    h, w = frames[0].shape[:2]
    cmd = [str(ffmpeg), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-", "-pix_fmt", "yuv420p",
           "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-f", "mp4", str(path)]  # fmt: skip
    done = subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames), capture_output=True,
                          check=False)  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"{path}: ffmpeg failed: {done.stderr.decode(errors='replace')}")
