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
    pixels = provenance.read_table(Path(results) / "torus_pixels.parquet", columns=(
        "method", "dtype", "arithmetic", "x", "y", "intensity", "diffuse", "specular", "grey"))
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
    if (Path(results) / "torus_point_pixels.parquet").exists():
        written += draw_point(results, figures)
    return written


def draw_point(results: Path, figures: Path) -> list:
    """The torus under the point light: ``torus_point_methods`` (every light method's 8-bit
    image) and ``torus_point_diff`` (each one's diffuse term minus per-pixel shading's, on a
    symmetric scale of its own, printed)."""
    pixels = provenance.read_table(Path(results) / "torus_point_pixels.parquet",
                                   columns=("light_method", "x", "y", "grey", "diffuse"))
    prov = pixels.attrs["provenance"]
    W, H = int(prov["width"]), int(prov["height"])
    lms = list(dict.fromkeys(pixels.light_method))
    planes = {}
    for lm in lms:
        g = pixels[pixels.light_method == lm]
        grey, diff, cov = np.zeros((H, W)), np.zeros((H, W)), np.zeros((H, W), bool)
        grey[g.y, g.x], diff[g.y, g.x], cov[g.y, g.x] = g.grey, g.diffuse, True
        planes[lm] = (grey, diff, cov)
    scene = (f"{prov['mesh']}, {W}x{H}, point light at {tuple(round(v, 3) for v in prov['light_position'])}, "
             f"{prov['point_render']}")
    written = []
    cols = 4
    rows = -(-len(lms) // cols)
    fig = new(3.2 * cols, 3.3 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax in axes:
        ax.set_axis_off()
    for ax, lm in zip(axes, lms):
        ax.imshow(planes[lm][0], cmap="gray", vmin=0, vmax=255, interpolation="nearest")
        ax.set_title(lm, fontsize=9)
    fig.suptitle("The torus under a point light, diffuse and specular (8-bit), by light method", fontsize=10)
    stamp(fig, prov, scene)
    written += save(fig, Path(figures) / "torus_point_methods", pdf=False)
    ref = lms[0]
    others = lms[1:]
    rows = -(-len(others) // 3)
    fig = new(3.6 * 3, 3.3 * rows)
    axes = np.atleast_1d(fig.subplots(rows, 3)).ravel()
    for ax in axes:
        ax.set_axis_off()
    for ax, lm in zip(axes, others):
        both = planes[lm][2] & planes[ref][2]
        d = np.where(both, planes[lm][1] - planes[ref][1], np.nan)
        scale = float(np.nanmax(np.abs(d))) or 1.0
        im = ax.imshow(d, cmap="RdBu_r", vmin=-scale, vmax=scale, interpolation="nearest")
        fig.colorbar(im, ax=ax, shrink=0.75).ax.tick_params(labelsize=6)
        ax.set_title(f"{lm} - {ref}\nfull colour = {scale:.3g} = {255 * scale:.3g} grey levels", fontsize=8)
    fig.suptitle(f"Diffuse term of each light method minus {ref} shading", fontsize=10)
    stamp(fig, prov, scene)
    written += save(fig, Path(figures) / "torus_point_diff", pdf=False)
    return written
