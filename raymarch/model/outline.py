"""Silhouette and crease lines (``--outline PX``): a post pass over the depth and normal AOVs.

Two neighbouring pixels (right or below) are split by an edge where one ray meets the surface
and the other does not (a silhouette against the sky or the ground), where the nearer depth is
less than ``1 - DEPTH_JUMP`` of the farther (one part of the surface in front of another), or
where the normals turn by more than ``CREASE_DEGREES`` (a crease, or a cap's rim). The edge is
drawn on the nearer pixel of the two, then widened to ``width`` pixels; line pixels are black.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["CREASE_DEGREES", "DEPTH_JUMP", "apply_outline", "outline_mask"]

#: Relative depth step between neighbours that counts as a silhouette over the surface behind.
DEPTH_JUMP = 0.1
#: Angle between neighbouring normals that counts as a crease.
CREASE_DEGREES = 40.0


def outline_mask(depth: np.ndarray, normal: np.ndarray, width: int) -> np.ndarray:
    """(H, W) bool: the pixels of the lines, from depth (H, W; inf on a miss) and unit normals
    (H, W, 3; NaN on a miss), ``width`` pixels wide (0: none)."""
    depth = np.asarray(depth, dtype=np.float64)
    normal = np.nan_to_num(np.asarray(normal, dtype=np.float64))
    hit = np.isfinite(depth)
    near = np.zeros(depth.shape, dtype=bool)
    if width <= 0:
        return near
    cos_crease = math.cos(math.radians(CREASE_DEGREES))
    for axis in (0, 1):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis], b[axis] = slice(None, -1), slice(1, None)
        da, db = depth[tuple(a)], depth[tuple(b)]
        ha, hb = hit[tuple(a)], hit[tuple(b)]
        both = ha & hb
        with np.errstate(invalid="ignore"):
            jump = both & (np.minimum(da, db) < (1.0 - DEPTH_JUMP) * np.maximum(da, db))
            turn = both & (np.sum(normal[tuple(a)] * normal[tuple(b)], axis=-1) < cos_crease)
        edge = (ha != hb) | jump | turn
        a_near = np.where(both, da <= db, ha)  # the edge goes on the nearer pixel (a hit before a miss)
        near[tuple(a)] |= edge & a_near
        near[tuple(b)] |= edge & ~a_near
    mask = near.copy()
    reach = width - 1  # widened to a width x width square around each edge pixel
    for dy in range(-(reach // 2), reach - reach // 2 + 1):
        for dx in range(-(reach // 2), reach - reach // 2 + 1):
            mask |= _shifted(near, dy, dx)
    return mask


def _shifted(mask: np.ndarray, dy: int, dx: int) -> np.ndarray:
    out = np.zeros_like(mask)
    h, w = mask.shape
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    out[yd, xd] = mask[ys, xs]
    return out


def apply_outline(image: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The picture (H, W, 3 or 4, uint8) with the lines drawn black (alpha opaque there)."""
    out = np.array(image, copy=True)
    out[mask, :3] = 0
    if out.shape[-1] == 4:
        out[mask, 3] = 255
    return out
