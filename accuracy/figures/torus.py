"""Figure 2 (the torus) and the difference images, from ``torus_pixels`` and ``torus_stats``.

- ``torus_<method>_<dtype>_<arithmetic>.png``: each rendering's 8-bit image, as is;
- ``torus_methods``: the paper's four methods side by side, labelled;
- ``torus_diff_<method>_<dtype>_<arithmetic>``: the method's image minus Phong's,
  on a symmetric colour scale whose range is printed on the figure;
- ``torus_highlight``: a crop of the upper highlight, Gouraud beside slerp and Phong.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import provenance
from .common import new, save, stamp

PAPER = (("demoivre", "float32", "jax-jit"), ("phong", "float32", "jax-jit"),
         ("gouraud", "float32", "jax-jit"), ("slerp", "float32", "jax-jit"))
REFERENCE = ("phong", "float32", "jax-jit")


def name(method, dtype, arithmetic) -> str:
    return f"{method}_{dtype}_{arithmetic}"


def images(pixels, width, height) -> dict:
    """{(method, dtype, arithmetic): dict of (height, width) arrays} from the pixel table."""
    out = {}
    for key, g in pixels.groupby(["method", "dtype", "arithmetic"], sort=False):
        planes = {}
        for col in ("intensity", "diffuse", "specular", "grey"):
            a = np.zeros((height, width), np.float64)
            a[g.y.to_numpy(), g.x.to_numpy()] = g[col].to_numpy()
            planes[col] = a
        cov = np.zeros((height, width), bool)
        cov[g.y.to_numpy(), g.x.to_numpy()] = True
        planes["covered"] = cov
        out[key] = planes
    return out


def _png_grey(path, grey):
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(grey.astype(np.uint8), mode="L").save(path, optimize=True)
    return path


def draw(results: Path, figures: Path) -> list:
    pixels = provenance.read_table(Path(results) / "torus_pixels.parquet")
    prov = pixels.attrs["provenance"]
    W, H = int(prov["width"]), int(prov["height"])
    imgs = images(pixels, W, H)
    figures = Path(figures)
    written = []
    scene = f"{prov['mesh']}, {W}x{H}, span setup {prov['config']['setup']}"
    for key, p in imgs.items():
        written.append(_png_grey(figures / f"torus_{name(*key)}.png", p["grey"]))

    fig = new(12, 3.6)
    axes = fig.subplots(1, len(PAPER))
    for ax, key in zip(axes, PAPER):
        if key in imgs:
            ax.imshow(imgs[key]["grey"], cmap="gray", vmin=0, vmax=255, interpolation="nearest")
        ax.set_title(f"{key[0]} ({key[1]}, {key[2]})", fontsize=9)
        ax.set_axis_off()
    fig.suptitle("Figure 2: the torus, diffuse + Blinn specular (8-bit)", fontsize=10)
    stamp(fig, prov, scene)
    written += save(fig, figures / "torus_methods", pdf=False)

    ref = imgs[REFERENCE]
    for key, p in imgs.items():
        if key == REFERENCE:
            continue
        both = p["covered"] & ref["covered"]
        fig = new(10.5, 4.8)
        axes = fig.subplots(1, 2)
        for ax, plane, what in zip(axes, ("intensity", "diffuse"),
                                   ("final image I (clamped to [0, 1])", "raw diffuse term D (unclamped)")):
            diff = np.where(both, p[plane] - ref[plane], np.nan)
            scale = float(np.nanmax(np.abs(diff))) or 1.0
            im = ax.imshow(diff, cmap="RdBu_r", vmin=-scale, vmax=scale, interpolation="nearest")
            ax.set_axis_off()
            cb = fig.colorbar(im, ax=ax, shrink=0.8)
            cb.set_label(f"difference (+-{scale:.3g} = +-{255 * scale:.3g} grey levels)", fontsize=8)
            ax.set_title(f"{what}\nscale: full colour = {scale:.3g}", fontsize=9)
        fig.suptitle(f"{key[0]} ({key[1]}, {key[2]}) minus phong ({REFERENCE[1]}, {REFERENCE[2]})", fontsize=10)
        stamp(fig, prov, scene)
        written += save(fig, figures / f"torus_diff_{name(*key)}", pdf=False)

    gkey = ("gouraud", "float32", "jax-jit")
    if gkey in imgs:
        # where Gouraud's specular term departs most from Phong's: the lost highlight
        both = imgs[gkey]["covered"] & ref["covered"]
        gap = np.where(both, np.abs(imgs[gkey]["specular"] - ref["specular"]), 0.0)
        y, x = np.unravel_index(np.argmax(gap), gap.shape)
        h = max(12, W // 10)
        crop = (slice(max(0, y - h), y + h), slice(max(0, x - 2 * h), x + 2 * h))
        keys = [k for k in (gkey, ("slerp", "float32", "jax-jit"), ("demoivre", "float32", "jax-jit"),
                            REFERENCE) if k in imgs]
        fig = new(12, 2.8)
        axes = fig.subplots(1, len(keys))
        for ax, key in zip(np.atleast_1d(axes), keys):
            im = ax.imshow(imgs[key]["specular"][crop], cmap="gray", vmin=0, vmax=1, interpolation="nearest")
            ax.set_title(f"{key[0]} ({key[1]}, {key[2]})", fontsize=9)
            ax.set_axis_off()
        fig.colorbar(im, ax=np.atleast_1d(axes).tolist(), shrink=0.8, label="Blinn specular S")
        fig.suptitle(f"Blinn specular term S (shininess {prov['config']['shininess']:g}) where Gouraud "
                     f"departs most from Phong: the highlight is lost and the mesh shows", fontsize=9)
        stamp(fig, prov, scene)
        written += save(fig, figures / "torus_highlight", pdf=False)
    return written
