"""A pinhole camera: world points to pixel coordinates and depth.

Look-at frame (right-handed): forward f = unit(target - eye), right r = unit(f x up),
down d = f x r. A point P at camera coordinates (x, y, z) = ((P-eye).r, (P-eye).d,
(P-eye).f) lands at pixel

    px = W/2 + F x / z,   py = H/2 + F y / z,   F = (H/2) / tan(fov/2)

(x to the right, y down, pixel (i, j) covers [i, i+1) x [j, j+1), its centre at
(i + 1/2, j + 1/2)). Depth is kept as 1/z, which is linear in screen space, so the
z-buffer interpolates it along edges and spans exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@dataclass(frozen=True)
class Camera:
    eye: tuple = (0.0, -3.6, 2.9)
    target: tuple = (0.0, 0.0, 0.0)
    up: tuple = (0.0, 0.0, 1.0)
    fov_deg: float = 40.0
    width: int = 512
    height: int = 512

    def frame(self):
        f = unit(np.subtract(self.target, self.eye))
        r = unit(np.cross(f, self.up))
        d = np.cross(f, r)
        return r, d, f

    @property
    def focal(self) -> float:
        return 0.5 * self.height / np.tan(np.radians(self.fov_deg) / 2)

    def project(self, points):
        """(px, py, inv_z) of world points (..., 3); inv_z = 1/z, z the distance along f."""
        r, d, f = self.frame()
        rel = np.asarray(points, np.float64) - np.asarray(self.eye, np.float64)
        x, y, z = rel @ r, rel @ d, rel @ f
        if (z <= 0).any():
            raise ValueError("points: some lie behind the camera")
        return self.width / 2 + self.focal * x / z, self.height / 2 + self.focal * y / z, 1.0 / z

    @property
    def view_direction(self) -> np.ndarray:
        """Unit vector from the target toward the eye: the distant viewer of Blinn's H."""
        return unit(np.subtract(self.eye, self.target))
