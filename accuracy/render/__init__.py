"""A small scanline renderer: the paper's Figure 2 (a torus shaded by slerp).

- ``mesh``:   triangle meshes with exact vertex normals (``torus``)
- ``camera``: a pinhole camera (pixel coordinates and 1/z depth)
- ``raster``: triangles walked scanline by scanline, a z-buffer (vectorized)
- ``interp``: span-end normals by slerp (or lerp, or lit intensities) along the edges
- ``batch``:  many spans of different lengths through ``accuracy.shade_terms``
- ``frame``:  ``render(mesh, camera, method=..., dtype=..., backend=...)`` -> ``Frame``
- ``image``:  PNG output
"""

from .camera import Camera
from .frame import Call, Frame, Lighting, render
from .mesh import Mesh, torus

__all__ = ["Camera", "Call", "Frame", "Lighting", "Mesh", "render", "torus"]
