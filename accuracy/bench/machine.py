"""The machine, probed in one place: the CPU (``/proc/cpuinfo``, parsed here only), cores,
load, and the versions and flags every benchmark file carries.

Used by the benchmark (``environment``), by every results table's provenance
(``accuracy.provenance.collect`` and ``machine_key``: ``platform_name``,
``cpu_signature``) and by the native kernels' build key and CPU check
(``accuracy.native``: ``cpu_signature``). Nothing here imports jax at import time, so
the native kernels and the provenance can use it cheaply.
"""

from __future__ import annotations

import datetime as _dt
import functools
import os
import platform
from pathlib import Path

CPUINFO = Path("/proc/cpuinfo")
SIMD_PREFIXES = ("avx", "fma")


def parse_cpuinfo(text: str) -> dict:
    """The first processor's block of a ``/proc/cpuinfo`` text: {field: (raw line, value)}.

    The raw line is kept because the native kernels' build key hashes the ``flags`` line
    as it stands (a build made before this module existed keeps its key).
    """
    out = {}
    for line in text.splitlines():
        if not line.strip():
            if out:
                break
            continue
        key, sep, value = line.partition(":")
        if sep and key.strip() not in out:
            out[key.strip()] = (line, value.strip())
    return out


@functools.lru_cache(maxsize=1)
def cpuinfo() -> dict:
    """``parse_cpuinfo`` of this machine's ``/proc/cpuinfo`` ({} where there is none), read once."""
    try:
        return parse_cpuinfo(CPUINFO.read_text())
    except OSError:
        return {}


def cpu_model() -> str:
    """The CPU's model name, else what ``platform`` knows."""
    got = cpuinfo().get("model name")
    return got[1] if got else (platform.processor() or platform.machine())


def cpu_identity() -> str:
    """Vendor, family, model and stepping (/proc/cpuinfo), which tell the microarchitecture
    where the model name does not (a virtual machine's may read just "AMD EPYC"); else the
    model name."""
    info = cpuinfo()
    parts = [info[k][1] for k in ("vendor_id", "cpu family", "model", "stepping") if k in info]
    return " ".join(parts) if parts else cpu_model()


def cpu_flags() -> list:
    """Every CPU feature flag (``flags`` of /proc/cpuinfo), in its order; [] where unknown."""
    got = cpuinfo().get("flags")
    return got[1].split() if got else []


def simd_flags() -> list:
    """The vector-arithmetic flags (avx*, fma*), sorted: the benchmark's ``simd``."""
    return sorted(f for f in cpu_flags() if f.startswith(SIMD_PREFIXES))


def cpu_signature() -> str:
    """The raw ``flags`` line of /proc/cpuinfo, else the processor's name: what the native
    kernels' build key and the sweeps' ``machine_key`` hash, and where the kernels look
    for ``fma`` and ``avx512_fp16``."""
    got = cpuinfo().get("flags")
    return got[0] if got else (platform.processor() or platform.machine())


def platform_name() -> str:
    """'Linux x86_64': the ``machine`` of every results table's provenance."""
    return f"{platform.system()} {platform.machine()}"


def usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count()


def load_average():
    return list(os.getloadavg()) if hasattr(os, "getloadavg") else None


def probe() -> dict:
    """The benchmark's machine facts (no jax): cpu, cores, usable cores, simd, platform, load."""
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "usable_cores": usable_cores(),
            "simd": simd_flags(), "platform": platform.platform(), "load_average": load_average()}


def environment() -> dict:
    """Machine, versions and flags: every benchmark file carries them."""
    import jax
    import jaxlib
    import mpmath
    import numpy as np

    from .. import __version__, native, provenance

    machine = probe()
    machine["jax_devices"] = [str(d) for d in jax.devices()]
    commit = provenance.git_state()["git_commit"]
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": machine,
        "versions": {"python": platform.python_version(), "accuracy": __version__, "jax": jax.__version__,
                     "jaxlib": jaxlib.__version__, "numpy": np.__version__, "mpmath": mpmath.__version__,
                     "mpmath_backend": mpmath.libmp.BACKEND},
        "git_commit": None if commit == "unknown" else commit,
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "native": native.describe(),
    }


def machine_words(env: dict) -> str:
    """One line naming the machine of ``env`` (for every table's heading)."""
    m = env["machine"]
    load = ", ".join(f"{x:.2f}" for x in (m.get("load_average") or []))
    return f"{m['cpu']}, {m['cores']} cores, load average at start {load or 'unknown'}"
