"""The terrain: a piecewise-linear height profile ``z(x)`` in the machine
frame (x forward from the swing axis, z up), as measured before a dig and
given in a log's meta file (``terrain_before_m: {points_x_z: [[x, z], ...]}``),
and cut by the bucket as it digs.

    depth(x, z) = max(z_surface(x) - z, 0)        [m]  tooth tip below the surface
    slope(x)    = atan(dz_surface/dx)             [rad] local slope alpha
    cut(path)   : z_surface <- min(z_surface, z_path) where the tip passed
                  (walls at the ends of the path are 1 um wide)

The profile is held level beyond its end points.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Terrain:
    """Surface profile: ``x`` [m] increasing, ``z`` [m]."""
    x: np.ndarray
    z: np.ndarray

    def __post_init__(self):
        self.x = np.asarray(self.x, float)
        self.z = np.asarray(self.z, float)
        if self.x.ndim != 1 or self.x.size != self.z.size or self.x.size < 2:
            raise ValueError("a terrain needs at least two (x, z) points, as many x as z")
        if np.any(np.diff(self.x) <= 0):
            raise ValueError("terrain x must increase strictly")

    @classmethod
    def from_meta(cls, meta: dict) -> "Terrain":
        """From a log's meta mapping (``terrain_before_m.points_x_z``)."""
        try:
            pts = np.asarray(meta["terrain_before_m"]["points_x_z"], float)
        except (KeyError, TypeError) as exc:
            raise ValueError("the log's meta file gives no terrain_before_m.points_x_z") from exc
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError("terrain_before_m.points_x_z must be a list of [x, z] pairs")
        return cls(pts[:, 0], pts[:, 1])

    def height(self, x):
        """Surface height z [m] at x."""
        return np.interp(x, self.x, self.z)

    def depth(self, x, z):
        """Depth of a point below the surface [m] (0 above it)."""
        return np.maximum(self.height(x) - np.asarray(z, float), 0.0)

    def slope(self, x):
        """Local surface slope alpha [rad] (positive rising with x)."""
        seg = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, self.x.size - 2)
        g = np.diff(self.z) / np.diff(self.x)
        inside = (np.asarray(x) >= self.x[0]) & (np.asarray(x) <= self.x[-1])
        return np.where(inside, np.arctan(g[seg]), 0.0)

    def cut(self, x_path, z_path) -> "Terrain":
        """The terrain after a tooth tip passed along (x_path, z_path): the
        surface drops to the path wherever the path ran below it."""
        x_path = np.asarray(x_path, float)
        z_path = np.asarray(z_path, float)
        # the bucket leaves a wall where its path starts and ends: keep the
        # old surface 1 um outside the swept range
        wall = 1e-6
        xs = np.union1d(np.union1d(self.x, x_path), [x_path.min() - wall, x_path.max() + wall])
        lo = np.full(xs.size, np.inf)            # lowest tip height over each x
        np.minimum.at(lo, np.searchsorted(xs, x_path), z_path)
        for k in range(len(x_path) - 1):         # the tip moves straight between samples
            xa, xb, za, zb = x_path[k], x_path[k + 1], z_path[k], z_path[k + 1]
            if xa == xb:
                continue
            on = (xs >= min(xa, xb)) & (xs <= max(xa, xb))
            lo[on] = np.minimum(lo[on], za + (zb - za) * (xs[on] - xa) / (xb - xa))
        return Terrain(xs, np.minimum(self.height(xs), lo))

    def removed_area(self, after: "Terrain") -> float:
        """Cross-section area [m^2] between this profile and a later one."""
        xs = np.union1d(self.x, after.x)
        return float(np.trapezoid(np.maximum(self.height(xs) - after.height(xs), 0.0), xs))
