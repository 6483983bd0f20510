"""Numba's compiler as the compiled loop uses it: the decorator of every compiled function of
:mod:`vbi3d.solve.kernel`'s modules (and of :mod:`vbi3d.solve.track_kernel`), and whether
they are compiled or cached.  No symbol of docs/theory.md: the options here change how fast
the loop runs, not what it computes (beyond the order of floating-point sums).

``numba`` is None where it is not installed; ``_njit`` then returns the Python function.
"""

from __future__ import annotations

try:
    import numba
except ImportError:  # pragma: no cover - numba is a dependency; the NumPy loop still works
    numba = None

__all__ = ["AVAILABLE", "numba", "_njit", "compiled_ready", "cache_dir"]

AVAILABLE = numba is not None


def _njit(fn=None, **options):
    # error_model="numpy": a division by zero gives inf/nan instead of raising, so numba does
    # not test every division (none is expected: the kernel's divisors are lengths, stiffnesses
    # and guarded changes); measured 0.98-0.995 of the time on perf_ref
    if fn is None:
        return lambda f: _njit(f, **options)
    if numba is None:
        return fn
    f = numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", **options)(fn)
    if options.get("inline", "never") == "never":
        _COMPILED.append(f)  # (an inlined function is compiled into its callers, not cached)
    return f


_COMPILED = []  # the compiled functions, for compiled_ready()


def compiled_ready(track: bool = False) -> bool:
    """Whether the compiled functions of a loop (the point loop's; with ``track``, the track
    loop's) are loaded in this process or current in numba's cache on disk (next to their
    sources, or in the user's cache directory where that is read-only): False when the next
    run will compile them, once after an install or an upgrade."""
    try:
        return all(f.signatures or f._cache._cache_file._load_index() for f in _loop(track))
    except Exception:  # numba's cache layout is private: if it changed, say "compiling"
        return False


def cache_dir(track: bool = False) -> str:
    """Where numba caches the compiled functions of a loop (as :func:`compiled_ready`)."""
    try:
        return str(_loop(track)[0]._cache._cache_path)
    except Exception:
        return "numba's cache"


def _loop(track: bool) -> list:
    """The compiled functions of a loop: the track loop's (:mod:`vbi3d.solve.track_kernel`,
    listed once it is imported), or all the others (the point loop's)."""
    return [f for f in _COMPILED if (f.py_func.__module__ == "vbi3d.solve.track_kernel") == track]
