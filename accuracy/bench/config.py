"""What one benchmark run measures, and its quick form."""

from __future__ import annotations

from dataclasses import asdict, dataclass

RECORD_FIELDS = ("method", "backend", "dtype", "scanlines", "k", "seconds", "pixels_per_second",
                 "floor_ratio")
COLD_BYTES = 512 * 2 ** 20

# span lengths of the short-span study (issue 12); 7 is the target's (about the torus's mean)
SPAN_K = (1, 2, 4, 7, 8, 16, 32, 64, 256, 1024)
# the angle setups timed alone and in the span sweep: the paper's, Kahan's, and the trig-free
# ones of the study (paper/trig_free.md), at the term counts its Pareto table has
SETUPS = ("acos", "atan2", "maclaurin:8", "maclaurin-half:8", "halving:2", "halving:3", "halving:4",
          "table:32", "table:64", "table:128")


@dataclass(frozen=True)
class BenchConfig:
    scanlines: int = 4096
    k: int = 1024
    repeats: int = 9
    input_sets: int = 3
    methods: tuple = ()
    backends: tuple = ("jax", "numpy")
    dtypes: tuple = ("float32", "float64", "float16", "bfloat16")
    numpy_repeats: int = 3
    # the largest outputs (4096 x 1537, 6144 x 1025 float32: 25 MB) stay below 32 MB, glibc's
    # largest mmap threshold: past it every fresh output is new pages that fault in (at
    # k = 2048 or 8192 scanlines the fitted line missed its last point by 60 %)
    scaling_k: tuple = (128, 256, 512, 1024, 1536)
    scaling_s: tuple = (512, 1024, 2048, 4096, 6144)
    scaling_methods: tuple = ("demoivre", "phong")
    truth_methods: tuple = ("demoivre", "slerp", "chebyshev")
    truth_scanlines: int = 256
    truth_plain_scanlines: int = 8
    truth_k: int = 1024
    truth_digits: int = 50
    truth_repeats: int = 5
    cold_bytes: int = COLD_BYTES
    seed: int = 0
    # -- short spans (issue 12: bench.spans, bench.frames) --
    span_k: tuple = SPAN_K
    span_pixels: int = 2 ** 20            # samples a run at every k (scanlines = pixels / (k + 1))
    span_repeats: int = 7
    span_setups: tuple = SETUPS
    setup_scanlines: int = 2 ** 16        # scanlines a run when a setup is timed alone
    # torus tessellations (n_major, n_minor): Figure 2's, a coarser and a finer one
    torus_meshes: tuple = ((24, 12), (48, 24), (96, 48))
    torus_size: int = 512                 # pixels a side
    frame_repeats: int = 5
    # -- the front door (issue 11: bench.door): shade against its pipeline, same rounds --
    door_sizes: tuple = ((4096, 1024), (16384, 7))
    door_repeats: int = 15
    # -- the analysis (issue 10: bench.analysis): analysis.bound against the kernel, same rounds --
    analysis_sizes: tuple = ((4096, 1024),)
    analysis_repeats: int = 3
    analysis_methods: tuple = ("demoivre", "slerp", "phong", "chebyshev")
    analysis_engines: tuple = ("jit", "numpy")     # analysis.ENGINES: the target is read off "jit"
    # -- point lights (issue 14: bench.point_light): every light method beside the directional pipeline --
    point_light_sizes: tuple = ((4096, 1024), (16384, 7))
    point_light_numpy_sizes: tuple = ((512, 1024), (2048, 7))
    point_light_normals: tuple = ("demoivre", "slerp", "phong")
    point_light_dtype: str = "float32"
    point_light_repeats: int = 9


QUICK = dict(scanlines=256, k=128, repeats=3, input_sets=2, numpy_repeats=1,
             scaling_k=(32, 64, 128), scaling_s=(64, 128, 256), truth_scanlines=8,
             truth_plain_scanlines=1, truth_k=64, truth_repeats=1, cold_bytes=32 * 2 ** 20,
             span_pixels=2 ** 14, span_repeats=3, setup_scanlines=2 ** 12,
             span_setups=("acos", "atan2", "halving:3", "table:64"),
             torus_meshes=((48, 24),), torus_size=256, frame_repeats=2,
             door_sizes=((256, 128), (1024, 7)), door_repeats=3,
             analysis_sizes=((64, 32),), analysis_repeats=1, analysis_methods=("demoivre", "slerp"),
             point_light_sizes=((64, 32), (256, 7)), point_light_numpy_sizes=((16, 32), (64, 7)),
             point_light_repeats=2)


def config_dict(cfg: BenchConfig) -> dict:
    return {k: [list(x) if isinstance(x, tuple) else x for x in v] if isinstance(v, tuple) else v
            for k, v in asdict(cfg).items()}
