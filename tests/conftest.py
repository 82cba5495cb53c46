"""Test configuration: the tests (not the library) set global state here.

- JAX's strict dtype promotion, so that an implicit widening inside a kernel (which
  would silently study the wrong format) fails the tests;
- a Hypothesis profile sized for CI, derandomized so that CI on a given commit runs the
  same examples every time; ``HYPOTHESIS_PROFILE=thorough`` draws 300 fresh random
  examples a test, the search for new counterexamples (run it before a change lands);
- on request (``ACCURACY_JAX_CACHE=1``), JAX's persistent compilation cache in
  ``.jax_cache/`` at the checkout's root (ignored by git), shared by the xdist workers and
  the subprocesses the CLI tests start: a second run reuses every compiled program. Off by
  default: on a clean checkout it saved about 10 s of 5 min, jax writes its entries
  without an atomic rename (two processes meeting on one entry warn, and some tests make
  warnings errors), and on some CPUs jax rejects its own cached executables (jax issue
  38445). ``JAX_COMPILATION_CACHE_DIR`` set already is respected.
"""

import os
from pathlib import Path

if os.environ.get("ACCURACY_JAX_CACHE") == "1":
    os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", str(Path(__file__).resolve().parent.parent / ".jax_cache"))
if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
    os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES", "0")

import jax  # noqa: E402  (after the cache's variables)
import pytest
from hypothesis import HealthCheck, settings

jax.config.update("jax_numpy_dtype_promotion", "strict")

settings.register_profile("ci", max_examples=25, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("thorough", max_examples=300, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def truth_cache():
    """Exact curves shared across tests: key -> float64 array."""
    return {}
