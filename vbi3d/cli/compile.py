"""``vbi3d compile``: compile the time-step loops into numba's cache before the first run."""

from __future__ import annotations

import sys

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``compile`` sub-command to the ``vbi3d`` parser."""
    p = subparsers.add_parser(
        "compile", help="compile the time-step loops ahead of the first run",
        description="Compile the point-contact and the track-structure time-step loops into "
                    "numba's cache (25-50 s, once after an install or upgrade), so that the "
                    "next runs start at once. A wheel built by `pip install .` already "
                    "carries them; this is for an editable install, another CPU, or a "
                    "cache cleared.")
    p.set_defaults(func=_compile)


def _compile(args) -> int:
    from vbi3d.precompile import compile_loops
    from vbi3d.solve import kernel

    try:
        done = compile_loops()
    except RuntimeError as e:  # no numba, or a compile case that failed
        print(f"vbi3d: {e}", file=sys.stderr)
        return 1
    for name, seconds in done.items():
        print(f"{name} loop: ready in {seconds:.1f} s (cached in "
              f"{kernel.cache_dir(name == 'track')})")
    return 0
