"""Path shape: moving curved (the direction of motion keeps turning one way) and moving cyclic
(the path keeps returning close to earlier positions). Definitions:
:mod:`kg.grounding.space.motion`."""

from __future__ import annotations

import numpy as np

from kg.grounding.space.kinematics import (
    Solid,
    centred_window,
    per_frame,
    window_has_masked_block,
    window_sum_blocks,
)
from kg.grounding.space.motion.context import (
    DEFAULT_PARAMS,
    FRAME_BLOCK,
    MotionContext,
    Params,
    check_entities,
    context_for,
    dot_components,
    tri_codes,
)

__all__ = ["moving_curved", "moving_cyclic"]


def moving_curved(
    e: Solid, *, params: Params = DEFAULT_PARAMS, context: MotionContext | None = None
) -> np.ndarray:
    """``qs:MovingCurved``: the entity moves (speed > ``params.moving_speed_m_s`` half a window
    before, now and half a window after) and its direction of motion turns by more than
    ``params.turn_rate_rad_s`` (rad/s) in each half, about the same sense of rotation.
    (n_frames, n_entities) int8.

    >>> import numpy as np
    >>> from kg.grounding.geometry import Points
    >>> a = 2 * np.pi * np.arange(60) / 30.0  # once round a circle per second ...
    >>> circle = np.stack([0.1 * np.cos(a), 0.1 * np.sin(a), 0 * a], axis=1)
    >>> line = np.outer(np.arange(60) / 30.0, [0.3, 0, 0])  # ... and a straight line
    >>> points = Points(np.stack([circle, line], axis=1), np.ones((60, 2), bool))
    >>> moving_curved(points)[30].tolist(), moving_cyclic(points)[30].tolist()
    ([1, 0], [1, 0])
    """
    turn, mthr = params.turn_rate_rad_s, params.moving_speed_m_s
    w, fps = params.smoothing_frames, params.frame_rate_hz
    check_entities(e)
    ctx = context_for(context, e, params)
    v, speed_all = ctx.velocity, ctx.speed
    n_frames, h = v.shape[0], w // 2
    min_turn = turn * h / fps
    dim = v.shape[-1]

    def cross(p: list, q: list) -> list:
        """Components of p × q (as np.cross); in 2D the one z component."""
        if dim == 2:
            return [p[0] * q[1] - p[1] * q[0]]
        return [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]

    dot = dot_components  # as einsum over the components: 3D (x x + z z) + y y

    def angle(p: list, q: list, c: list) -> np.ndarray:
        return np.arctan2(np.sqrt(dot(c, c)), dot(p, q))

    out = np.empty(v.shape[:2], dtype=np.int8)
    for t0 in range(0, n_frames, FRAME_BLOCK):  # blocks of frames: temporaries stay in cache
        t = np.arange(t0, min(n_frames, t0 + FRAME_BLOCK))
        i0, i2 = np.clip(t - h, 0, n_frames - 1), np.clip(t + h, 0, n_frames - 1)
        v0 = [v[i0, :, k] for k in range(dim)]
        v1 = [v[t0 : t0 + t.size, :, k] for k in range(dim)]
        v2 = [v[i2, :, k] for k in range(dim)]
        c1, c2 = cross(v0, v1), cross(v1, v2)
        with np.errstate(invalid="ignore"):
            sp = [speed_all[i0], speed_all[t0 : t0 + t.size], speed_all[i2]]
            holds = (sp[0] > mthr) & (sp[1] > mthr) & (sp[2] > mthr)
            holds &= (angle(v0, v1, c1) > min_turn) & (angle(v1, v2, c2) > min_turn)
            holds &= dot(c1, c2) > 0
        unknown = np.isnan(sp[0]) | np.isnan(sp[1]) | np.isnan(sp[2])
        out[t0 : t0 + t.size] = tri_codes(holds, unknown)
    return out


def _masked_time_sum(x: np.ndarray, vmask: np.ndarray) -> np.ndarray:
    """``np.where(vmask, x, 0.0).sum(axis=0)`` in blocks of frames (no whole-recording
    temporary): each block's reduction starts from the running total, so the samples are added
    in frame order, as the one reduction over axis 0 adds them."""
    acc = None
    for t0 in range(0, x.shape[0], FRAME_BLOCK):
        blk = np.where(vmask[t0 : t0 + FRAME_BLOCK], x[t0 : t0 + FRAME_BLOCK], 0.0)
        acc = blk.sum(axis=0) if acc is None else np.concatenate([acc[None], blk]).sum(axis=0)
    if acc is None:
        return np.where(vmask, x, 0.0).sum(axis=0)
    return acc


def moving_cyclic(
    e: Solid, *, params: Params = DEFAULT_PARAMS, context: MotionContext | None = None
) -> np.ndarray:
    """``qs:MovingCyclic``: the entity moves, and over the centred window of
    ``params.cycle_frames`` its path length (of the smoothed speed) is at least
    2π·``params.min_cycles`` times the radius of gyration of its positions in that window: the
    path keeps returning close to earlier positions. (n_frames, n_entities) int8; example at
    :func:`moving_curved`."""
    wc, k = params.cycle_frames, params.min_cycles
    mthr, fps = params.moving_speed_m_s, params.frame_rate_hz
    check_entities(e)
    ctx = context_for(context, e, params)
    sp_all = ctx.speed
    sp_ok = ~np.isnan(sp_all)
    n_frames = sp_all.shape[0]
    c_all = ctx.centres
    vmask = e.valid[..., None]
    ref = _masked_time_sum(c_all, vmask) / np.maximum(vmask.sum(axis=0), 1)
    dim = c_all.shape[-1]
    n_win = centred_window(n_frames, wc)[2]
    valid = e.valid

    def path_rows(f0: int, f1: int) -> np.ndarray:
        return np.where(sp_ok[f0:f1], sp_all[f0:f1], 0.0)

    def position_rows(f0: int, f1: int) -> np.ndarray:
        # as smooth_channels of the axes and the squared norm of the positions about a
        # per-entity origin (for precision), masked samples zeroed
        vm = valid[f0:f1, :, None]
        c = np.where(vm, c_all[f0:f1] - ref, 0.0)
        stack = np.empty((f1 - f0, dim + 1) + valid.shape[1:])
        for q in range(dim):
            np.copyto(stack[:, q], c[..., q])
        np.copyto(stack[:, dim], np.einsum("tnd,tnd->tn", c, c))
        np.copyto(stack, 0.0, where=~valid[f0:f1, None])
        return stack

    out = np.empty(sp_all.shape, dtype=np.int8)
    blocks = zip(
        window_sum_blocks(n_frames, wc, path_rows),
        window_sum_blocks(n_frames, wc, position_rows),
        strict=True,
    )
    for (t0, t1, path), (_, _, sm) in blocks:
        path /= fps
        path[window_has_masked_block(sp_ok, t0, t1, wc)] = np.nan
        sm /= per_frame(n_win[t0:t1], sm.ndim)
        np.copyto(sm, np.nan, where=window_has_masked_block(valid, t0, t1, wc)[:, None])
        msq = sm[:, dim]
        msq -= dot_components([sm[:, q] for q in range(dim)], [sm[:, q] for q in range(dim)])
        rg = np.sqrt(np.maximum(msq, 0.0))
        sp = sp_all[t0:t1]
        with np.errstate(invalid="ignore"):
            holds = (sp > mthr) & (path >= 2 * np.pi * k * rg)
        out[t0:t1] = tri_codes(holds, np.isnan(path) | np.isnan(rg) | np.isnan(sp))
    return out
