"""Compile the time-step loops ahead of a run, into numba's cache.

The compiled loops are compiled on their first use (25-50 s) and cached. :func:`compile_loops`
does it beforehand, by running two short cases through the ordinary path (so that the
functions are compiled for exactly the argument types a run gives them): one car over a short
span on point contacts and on a track structure, in 3D with the nonlinear contact. A wheel
built by ``pip install .`` carries the cache so made (``_build/backend.py``), so that the
first run after the install starts at once (where the package folder is read-only, each
user's cache is seeded from it: :mod:`vbi3d.solve.jit_cache`); ``vbi3d compile`` does it for
an editable install, another CPU or a cleared cache.

Numba's cache holds code for the CPU and the numba version that compiled it: on another one
the loops are compiled again on their first use, as without this module.
"""

from __future__ import annotations

import time

__all__ = ["compile_loops"]

_SPAN_M = 6.0


def _case(track_structure: bool) -> dict:
    """One ICE 3 motor car (31 DOFs, yawing wheelsets on the nonlinear contact) over one 6 m
    span, 3D, with a random profile: every part of the loops a run uses is compiled (the
    loops do not specialise on sizes, only on the types of their arrays)."""
    track = {"name": "T1", "eccentricity_m": 0.0,
             "structure": "zhai-2004-ballasted" if track_structure else "none"}
    return {
        "bridge": {"source": "beam", "n_modes": 4, "damping_ratio": 0.02,
                   "beam": {"spans_m": [_SPAN_M], "elements_per_span": 6,
                            "section": {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0,
                                        "Iy_m4": 8.0, "Iz_m4": 30.0, "J_m4": 10.0,
                                        "mass_kg_per_m": 2.0e4,
                                        "polar_mass_kgm2_per_m": 3.0e5}}},
        "track": [track],
        "train": [{"model": "ice3-motor-car", "track": "T1", "speed_kmh": 250.0,
                   "parameters": {"wheelsets": "dofs"}}],
        "irregularity": {"kind": "german-low", "seed": 1},
        "analysis": {"dimension": "3d", "free_vibration_s": 0.0, "approach_m": 0.0},
    }


def compile_loops(*, track: bool = True, point: bool = True) -> dict[str, float]:
    """Compile the point-contact loop and the track-structure loop (each unless told not
    to) by running a short case on each; the seconds each took (a few tenths when it was
    cached already)."""
    import vbi3d
    from vbi3d.solve import kernel

    if not kernel.AVAILABLE:
        raise RuntimeError("numba is not installed: vbi3d runs its NumPy loop, nothing to "
                           "compile")
    done = {}
    for name, structure, wanted in (("point", False, point), ("track", True, track)):
        if not wanted:
            continue
        t0 = time.perf_counter()
        result = vbi3d.run(_case(structure))
        if not result.success:
            raise RuntimeError(f"the {name} loop's compile case failed: {result.message}")
        done[name] = time.perf_counter() - t0
    return done
