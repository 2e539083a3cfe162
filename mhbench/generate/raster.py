"""Exact pixel-centre rasterisation of convex polygons (the unoccluded silhouettes).

OpenCV's polygon fill includes every pixel the outline touches, which makes
small silhouettes several percent too fat; here a pixel belongs to a polygon
exactly when its centre lies inside, the rule a renderer's coverage converges
to. Vectorised over the polygon's bounding box; a few lines of numpy, since
neither OpenCV nor numpy has a centre-sampled polygon fill.
"""

from __future__ import annotations

import numpy as np

__all__ = ["convex_hull", "fill_convex"]


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (k, 2) of (n, 2) points, float64 vertices kept exact (OpenCV picks them)."""
    import cv2

    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 3:
        return pts
    idx = cv2.convexHull(pts.astype(np.float32), returnPoints=False).ravel()
    return pts[idx]


def fill_convex(mask: np.ndarray, polygon: np.ndarray, origin: tuple[int, int] = (0, 0)) -> None:
    """Set ``mask`` True where a pixel centre lies inside the convex ``polygon``.

    ``polygon``: (k, 2) vertices (x, y) in pixels, in either order around
    it. ``origin`` is the pixel coordinate of ``mask[0, 0]``, so a mask may
    cover more than the image.
    """
    if len(polygon) < 3:
        return
    x, y = polygon[:, 0], polygon[:, 1]
    if np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) < 0:
        polygon = polygon[::-1]
    h, w = mask.shape
    ox, oy = origin
    x0 = max(int(np.ceil(polygon[:, 0].min())) - ox, 0)
    x1 = min(int(np.floor(polygon[:, 0].max())) - ox, w - 1)
    y0 = max(int(np.ceil(polygon[:, 1].min())) - oy, 0)
    y1 = min(int(np.floor(polygon[:, 1].max())) - oy, h - 1)
    if x1 < x0 or y1 < y0:
        return
    xs = np.arange(x0, x1 + 1, dtype=np.float64) + ox
    ys = np.arange(y0, y1 + 1, dtype=np.float64)[:, None] + oy
    inside = np.ones((y1 - y0 + 1, x1 - x0 + 1), dtype=bool)
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    for (ax, ay), (bx, by) in zip(a, b, strict=True):
        # centre on the inner side of (or on) every edge (positive orientation)
        inside &= (bx - ax) * (ys - ay) - (by - ay) * (xs - ax) >= 0
    mask[y0 : y1 + 1, x0 : x1 + 1] |= inside
