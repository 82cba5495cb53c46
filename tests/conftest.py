"""Test configuration: the tests (not the library) set global state here.

- JAX's strict dtype promotion, so that an implicit widening inside a kernel (which
  would silently study the wrong format) fails the tests;
- a Hypothesis profile sized for CI, derandomized so that CI on a given commit runs the
  same examples every time; ``HYPOTHESIS_PROFILE=thorough`` draws 300 fresh random
  examples a test, the search for new counterexamples (run it before a change lands);
- JAX's persistent compilation cache in ``.jax_cache/`` at the checkout's root (ignored by
  git), shared by the xdist workers and the subprocesses the CLI tests start (the variables
  are inherited): most of the suite's time is XLA compiling small programs, and many are
  the same program in several processes. The cache key is the program, the compile
  options and jax's versions, so a cached executable is the one a compile would give
  (bitwise the same values). ``JAX_COMPILATION_CACHE_DIR`` set already is respected;
  set to an empty string it turns the cache off.
"""

import os
from pathlib import Path

os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", str(Path(__file__).resolve().parent.parent / ".jax_cache"))
if os.environ["JAX_COMPILATION_CACHE_DIR"]:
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
