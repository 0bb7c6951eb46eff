"""Videos of runs: one episode of a run's policy drawn with the renderers the feedback pages
use (``feedback.render``: MuJoCo offscreen for the MJX envs, social navigation top-down), the
run's name, the step and the true and learned reward written on each frame; two runs side by
side; written as MP4 or GIF by ``feedback.render.save_video``.

MuJoCo reads ``MUJOCO_GL`` when it is first imported: ``predilect evaluate --video`` sets it to
``egl`` unless it is set (a library caller sets it before importing ``envs``)."""

from __future__ import annotations

import jax
import numpy as np

from predilect_jax.config import ConfigError
from predilect_jax.runs.run import Run, compiled_rollout

RENDERABLE = ("halfcheetah", "reacher", "social_nav", "walker2d")
BAND = 34  # pixels of the text band above each frame


def check_renderable(env: str) -> None:
    """ConfigError unless env ``env`` can be drawn here: it has a renderer and, for the MuJoCo
    envs, an OpenGL platform opens (checked at once, before any rollout)."""
    if _own_renderer(env):
        return
    if env not in RENDERABLE:
        raise ConfigError(f"--video: env {env!r} has no renderer; allowed: "
                          f"{', '.join(RENDERABLE)}")
    if env != "social_nav":
        from predilect_jax.feedback.render import check_gl

        check_gl()


def _own_renderer(env: str) -> bool:
    """Whether env ``env`` is one of one's own with a ``render_frames(states, height, width)``
    method (uint8 ``[T, H, W, 3]`` of a ``[T, ...]`` stack of pipeline states)."""
    from predilect_jax.config import env_facts, is_external

    return is_external(env) and callable(getattr(env_facts(env).impl, "render_frames", None))


def episode(run: Run, seed: int = 0, deterministic: bool = False) -> dict[str, np.ndarray]:
    """One episode of ``run`` (the first of ``Run.rollout``'s with key ``PRNGKey(seed)``): its
    per-step ``true_reward``, ``learned_reward`` ``[T]`` and render states, cut at its end."""
    fn = compiled_rollout(run.program, 1, deterministic, record=True)
    got = jax.device_get(fn(jax.random.PRNGKey(seed), run.params))
    n = max(1, int(got["length"][0]))
    steps = got["steps"]
    return {"true_reward": np.asarray(steps["true_reward"][:n, 0]),
            "learned_reward": np.asarray(steps["learned_reward"][:n, 0]),
            "render": jax.tree.map(lambda x: np.asarray(x[:n, 0]), steps["render"])}


def frames(run: Run, seed: int = 0, deterministic: bool = False,
           scale: int = 24) -> np.ndarray:
    """uint8 ``[T, H, W, 3]``: one episode of ``run`` with its text band."""
    from predilect_jax.feedback import render

    env_name = run.config.env
    check_renderable(env_name)
    ep = episode(run, seed, deterministic)
    if _own_renderer(env_name):
        pics = np.asarray(run.env.render_frames(ep["render"], 10 * scale, 16 * scale), np.uint8)
    elif env_name == "social_nav":
        pics = render.social_nav_frames(ep["render"], run.env.config, scale=scale)
    else:
        pics = render.mujoco_frames(run.env, ep["render"], height=10 * scale, width=16 * scale)
    true_sum = np.cumsum(ep["true_reward"])
    learned_sum = np.cumsum(ep["learned_reward"])
    lines = []
    for t in range(len(pics)):
        learned = (f"learned {ep['learned_reward'][t]:+.3f} (sum {learned_sum[t]:+.2f})"
                   if run.learns_reward else "learned -")
        lines.append((f"{run.name}   step {t + 1}/{len(pics)}",
                      f"true {ep['true_reward'][t]:+.3f} (sum {true_sum[t]:+.2f})   {learned}"))
    return with_text(pics, lines)


def with_text(pics: np.ndarray, lines: list[tuple[str, ...]]) -> np.ndarray:
    """``pics`` ``[T, H, W, 3]`` with a dark band of ``BAND`` pixels on top holding
    ``lines[t]``; width and height rounded up to even numbers (H.264 needs them)."""
    from PIL import Image, ImageDraw, ImageFont

    t, h, w, _ = pics.shape
    font = ImageFont.load_default(size=11)
    out = np.zeros((t, _even(h + BAND), _even(max(w, 300)), 3), np.uint8)
    for i in range(t):
        img = Image.new("RGB", (out.shape[2], out.shape[1]), (25, 25, 30))
        img.paste(Image.fromarray(pics[i]), (0, BAND))
        d = ImageDraw.Draw(img)
        for k, text in enumerate(lines[i]):
            d.text((6, 3 + 15 * k), text, fill=(235, 235, 235), font=font)
        out[i] = np.asarray(img)
    return out


def _even(n: int) -> int:
    return n + (n % 2)


def side_by_side(a: np.ndarray, b: np.ndarray, gap: int = 6) -> np.ndarray:
    """Two videos ``[T, H, W, 3]`` in one, ``a`` left of ``b``; the shorter holds its last
    frame, the lower is padded below."""
    t = max(len(a), len(b))
    h = max(a.shape[1], b.shape[1])
    hold = lambda v: np.concatenate([v, np.repeat(v[-1:], t - len(v), 0)]) if len(v) < t else v  # noqa: E731
    pad = lambda v: np.pad(v, ((0, 0), (0, h - v.shape[1]), (0, 0), (0, 0)))  # noqa: E731
    sep = np.full((t, h, gap, 3), 255, np.uint8)
    out = np.concatenate([pad(hold(a)), sep, pad(hold(b))], axis=2)
    return out[:, :, : out.shape[2] - out.shape[2] % 2]


def one_after_another(videos: list[np.ndarray]) -> np.ndarray:
    """Videos ``[T_i, H_i, W_i, 3]`` joined in time, each padded to the largest frame."""
    h = max(v.shape[1] for v in videos)
    w = max(v.shape[2] for v in videos)
    return np.concatenate([np.pad(v, ((0, 0), (0, h - v.shape[1]), (0, w - v.shape[2]),
                                      (0, 0))) for v in videos])
