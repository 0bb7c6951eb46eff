"""Segment videos: social navigation drawn top-down (``social_nav_frames``), MJX envs with
MuJoCo's offscreen renderer (``mujoco_frames``), written by ``save_video``.

MuJoCo picks its OpenGL platform when it is imported, from ``MUJOCO_GL``: ``egl`` (GPU or
Mesa's EGL, no display needed) or ``osmesa`` (software). ``predilect feedback queries`` sets
``MUJOCO_GL=egl`` unless it is already set; a library caller must set it before importing
mujoco. Without a working platform the render call fails with a message naming what is missing.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from predilect_jax.config import ConfigError


def frames(env_name: str, env: Any, states: Any, scale: int = 24) -> np.ndarray:
    """uint8 ``[T, H, W, 3]`` of one segment's pipeline states (leading time axis)."""
    if callable(getattr(env, "render_frames", None)):  # an env of one's own draws itself
        return np.asarray(env.render_frames(states, 10 * scale, 16 * scale), np.uint8)
    if env_name == "social_nav":
        return social_nav_frames(states, env.config, scale=scale)
    return mujoco_frames(env, np.asarray(states.qpos), height=10 * scale, width=16 * scale)


def check_gl() -> None:
    """Opens (and closes) MuJoCo's offscreen renderer on an empty model: the ConfigError of
    ``mujoco_frames`` now, before any work, where no OpenGL platform is found."""
    import mujoco

    model = mujoco.MjModel.from_xml_string("<mujoco/>")
    _renderer(model, 8, 8).close()


def _renderer(model: Any, height: int, width: int):
    import warnings

    import mujoco

    try:
        with warnings.catch_warnings():  # glfw warns of each step that failed: one line below
            warnings.simplefilter("ignore")
            return mujoco.Renderer(model, height=height, width=width)
    except Exception as e:  # noqa: BLE001  (platform errors come in several types)
        gl = os.environ.get("MUJOCO_GL", "(unset: glfw, which needs a display)")
        raise ConfigError(
            f"MuJoCo could not open an OpenGL context with MUJOCO_GL={gl} ({type(e).__name__}: "
            f"{e}); set MUJOCO_GL=egl (needs libEGL, e.g. Debian's libegl1) or MUJOCO_GL=osmesa "
            "(needs libOSMesa, e.g. Debian's libosmesa6) before starting") from None


# geoms drawn in their own colour and larger than they are, on a copy of the model that only
# the renderer sees: Reacher's target (a 9 mm sphere in the arm's colour, a few pixels in a
# frame) red and 2.5x, and its fingertip blue, so a viewer sees what the arm must reach
MARKED_GEOMS = {"target": ((0.9, 0.15, 0.15, 1.0), 2.5), "fingertip": ((0.15, 0.35, 0.9, 1.0), 1.0)}


def drawn_model(model: Any) -> Any:
    """``model``, or a copy of it with ``MARKED_GEOMS`` recoloured and resized, where it has
    them (the physics never sees the copy)."""
    import copy

    import mujoco

    ids = {name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name) for name in MARKED_GEOMS}
    ids = {k: i for k, i in ids.items() if i >= 0}
    if not ids:
        return model
    drawn = copy.deepcopy(model)
    for name, i in ids.items():
        rgba, scale = MARKED_GEOMS[name]
        drawn.geom_rgba[i] = rgba
        drawn.geom_size[i] = drawn.geom_size[i] * scale
    return drawn


def mujoco_frames(env: Any, qpos: np.ndarray, height: int = 240, width: int = 384) -> np.ndarray:
    """Frames of an MJX env's positions ``qpos`` ``[T, nq]``: the model's tracking camera when it
    has one (HalfCheetah, Walker2d), else a view from above (Reacher)."""
    import mujoco

    model = drawn_model(env.mj_model)
    data = mujoco.MjData(model)
    renderer = _renderer(model, height, width)
    camera: Any = -1
    if model.ncam > 0:
        camera = 0
    else:
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = (0.0, 0.0, 0.0)
        camera.distance, camera.elevation, camera.azimuth = 0.7, -90.0, 90.0
    out = np.empty((len(qpos), height, width, 3), np.uint8)
    try:
        for t, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            out[t] = renderer.render()
    finally:
        renderer.close()
    return out


def social_nav_frames(states, config=None, scale: int = 40,
                  rays: bool = True):
    """Top-down frames of a sequence of ``SocialNavPipeline`` states (leading time axis, or a
    list): corridor, humans (blue), robot (orange, its social gain as the ring width), star
    (yellow) and optionally the lidar rays. Returns uint8 ``[T, H, W, 3]``."""
    import jax
    from PIL import Image, ImageDraw

    from envs.social_nav import SocialNav, SocialNavConfig

    if isinstance(states, (list, tuple)):
        states = jax.tree.map(lambda *x: np.stack(x), *states)
    s = jax.tree.map(np.asarray, states)
    c = config if config is not None else SocialNavConfig()
    env = SocialNav(c)
    w, h = int(round(c.length * scale)), int(round(c.width * scale))
    pad = 8
    frames = []
    n = s.robot.shape[0]
    lidar = jax.jit(jax.vmap(env.lidar))(states) if rays else None
    to_px = lambda p: (pad + p[0] * scale, pad + (c.width - p[1]) * scale)  # noqa: E731
    for t in range(n):
        img = Image.new("RGB", (w + 2 * pad, h + 2 * pad), (245, 245, 240))
        d = ImageDraw.Draw(img)
        d.rectangle([pad, pad, pad + w, pad + h], outline=(60, 60, 60), width=3)
        robot = s.robot[t]
        if rays:
            dist = np.asarray(lidar[0][t])
            for k in range(c.num_rays):
                end = robot + dist[k] * np.asarray(env._rays[k])
                d.line([to_px(robot), to_px(end)], fill=(200, 200, 200), width=1)
        gx, gy = to_px(s.goal[t])
        r = c.goal_radius * scale
        star = [(gx + (r if i % 2 == 0 else r / 2.2) * np.sin(i * np.pi / 5),
                 gy - (r if i % 2 == 0 else r / 2.2) * np.cos(i * np.pi / 5)) for i in range(10)]
        d.polygon(star, fill=(245, 200, 20), outline=(150, 110, 0))
        for p in s.humans[t]:
            x, y = to_px(p)
            rr = c.human_radius * scale
            d.ellipse([x - rr, y - rr, x + rr, y + rr], fill=(50, 100, 210))
        x, y = to_px(robot)
        rr = c.robot_radius * scale
        ring = 1 + int(3 * float(s.gain[t]) / c.gain_max)
        d.ellipse([x - rr, y - rr, x + rr, y + rr], fill=(240, 130, 30), outline=(120, 50, 0),
                  width=ring)
        frames.append(np.asarray(img))
    return np.stack(frames)


def save_video(frames, path, fps: int = 10) -> None:
    """Writes frames ``[T, H, W, 3]`` to ``path``: .gif or .webp with Pillow; .mp4 (H.264) or
    .webm (VP9) with PyAV, whose wheels carry FFmpeg (even width and height for H.264)."""
    from pathlib import Path

    from PIL import Image

    path = Path(path)
    ext = path.suffix.lower()
    frames = np.asarray(frames, np.uint8)
    if ext in (".gif", ".webp"):
        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps),
                     loop=0)
        return
    if ext in (".mp4", ".webm"):
        import av

        h, w = frames.shape[1] // 2 * 2, frames.shape[2] // 2 * 2
        with av.open(str(path), "w") as out:
            stream = out.add_stream("libx264" if ext == ".mp4" else "libvpx-vp9", rate=fps)
            stream.codec_context.width, stream.codec_context.height = w, h
            stream.codec_context.pix_fmt = "yuv420p"
            for f in frames:
                frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(f[:h, :w]),
                                                   format="rgb24")
                out.mux(stream.encode(frame))
            out.mux(stream.encode())
        return
    raise ConfigError(f"video file {str(path)!r}: unknown extension {ext!r}; allowed: .gif, "
                      ".webp, .mp4, .webm")
