"""Segment videos: social navigation with its top-down renderer, MJX envs with MuJoCo's
offscreen renderer.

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
    if env_name == "social_nav":
        from envs.social_nav import render_frames

        return render_frames(states, env.config, scale=scale)
    return mujoco_frames(env, np.asarray(states.qpos), height=10 * scale, width=16 * scale)


def mujoco_frames(env: Any, qpos: np.ndarray, height: int = 240, width: int = 384) -> np.ndarray:
    """Frames of an MJX env's positions ``qpos`` ``[T, nq]``: the model's tracking camera when it
    has one (HalfCheetah, Walker2d), else a view from above (Reacher)."""
    import mujoco

    model = env.mj_model
    data = mujoco.MjData(model)
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as e:  # noqa: BLE001  (platform errors come in several types)
        gl = os.environ.get("MUJOCO_GL", "(unset: glfw, which needs a display)")
        raise ConfigError(
            f"MuJoCo could not open an OpenGL context with MUJOCO_GL={gl} ({type(e).__name__}: "
            f"{e}); set MUJOCO_GL=egl (needs libEGL, e.g. Debian's libegl1) or MUJOCO_GL=osmesa "
            "(needs libOSMesa) before starting") from None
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
