"""The compiled time-step loop (numba): the same algorithm as :mod:`vbi3d.solve.engine`.

The reference loop in ``engine.py`` is the readable statement of the algorithm; this module is
its fast twin, and the tests hold the two to the same answers.  Everything the loop needs is
packed once into flat, padded arrays (:func:`pack`), its working arrays are made in Python for
each call (:func:`~vbi3d.solve.compiled.structs.scratch`), and the loop allocates nothing.

What keeps a step cheap:

* each rail input only sees the modes that are non-zero on its element (on a viaduct of simply
  supported spans a mode lives on one span), found once per track segment;
* the rail inputs of one axle (left/right, vertical/lateral) share their position, so the
  segment is found once per *axle* ("point"), by walking from the previous step's segment, and
  inputs with the same rail-level shape (the two lateral inputs of an axle) share one shape
  *row*: rail motion and modal forces are evaluated per row, not per input; the x-derivatives
  of a shape are rows of their own, made only for the inputs whose rail rates are used (on
  perf_ref's axles: two vertical rows, one lateral and its derivative fill the four rows a
  point evaluates at once);
* vehicles enter only through their condensed step matrices (eqs. 1-2 of ``system.py``), so an
  iteration of the wheel-rail loop is a few small matrix-vector products per unit: in a
  step's first pass H_x over its *rail state* (the entries of r, r', r'' its H or S multiply),
  in the later ones H_s over the change of its points' rows (H_x times the map from the rows
  to the rail state: contiguous, nothing gathered, and the rail motion is not formed until
  the iterate is accepted);
* units with no input on the bridge are left out of the iteration: their rail motion does not
  depend on q, so their forces are computed once per step;
* identical units (same model, same contact state) share one set of step matrices (a *table*
  entry), so 20 cars of one kind touch the memory of one; the matrices that are sparse by
  construction (M_rf, C_rf, B = c0 M_rf + c1 C_rf + K_rf) are stored as padded CSR rows; the
  unit history is one dense product, [K_hat^-1 M_ff  K_hat^-1 C_ff] [vm, vc];
* a table entry with many units (LANES_MIN: a long train of identical cars) has its units'
  history and update products done side by side, as one matrix product (BLAS) each.

The loop runs in chunks and returns to Python when a one-sided contact opens or closes (the unit
is condensed again with its new contact set and the step redone), when a step fails to
converge, or at the end of a chunk (progress bar, Ctrl-C).

This module is the loop's public face; the code is in :mod:`vbi3d.solve.compiled`, one job a
module (docs/kernel.md maps their arrays and structures to docs/theory.md):

* ``compiled.jit``: numba's decorator, ``compiled_ready``, ``cache_dir``;
* ``compiled.rows``: points, rows and shapes (``_locate``, ``_shapes``, ``_row_dots``,
  ``_row_changes``, ``_row_forces``, ``_modal_forces``);
* ``compiled.rails``: rail motion, rail forces, rail state;
* ``compiled.vehicles``: the units' history terms and updates, alone and in lanes;
* ``compiled.corrections``: the nonlinear contacts' corrections and observations;
* ``compiled.loop``: the step loop ``_kernel`` and ``error_estimate``;
* ``compiled.structs``: the loop's arguments as named tuples;
* ``compiled.pack``, ``compiled.unit_tables``: the packed arrays; ``compiled.driver``:
  ``run_compiled``, the chunks and the changes of contact state between them.
"""

from __future__ import annotations

import os

from vbi3d.solve.compiled.driver import run_compiled
from vbi3d.solve.compiled.jit import (
    _COMPILED,
    AVAILABLE,
    _njit,
    cache_dir,
    compiled_ready,
    numba,
)
from vbi3d.solve.compiled.loop import (
    CONTACT_CHANGED,
    FINISHED,
    LAW_FAILED,
    NOT_CONVERGED,
    _kernel,
    error_estimate,
)
from vbi3d.solve.compiled.pack import _points, pack

__all__ = ["pack", "run_compiled", "error_estimate", "AVAILABLE", "compiled_ready",
           "cache_dir", "numba", "FINISHED", "CONTACT_CHANGED", "NOT_CONVERGED", "LAW_FAILED",
           "_njit", "_kernel", "_points"]


def _drop_stale_cache() -> None:
    # numba checks a cached function against its own file only; the step loop compiles in
    # the helpers of its sibling modules and the contact law of contact_law.py (and
    # track_kernel.py imports this module's decorator): see jit_cache.  Here, after the
    # compiled modules are imported and before any of their functions is called or loaded.
    from vbi3d.solve.contact_law import hertz
    from vbi3d.solve.jit_cache import drop_stale_entries

    folders = {}  # numba's cache folder -> the __pycache__ beside the sources it caches
    for f in (*_COMPILED, hertz):  # (hertz: contact_law's and track_kernel's folder)
        try:
            path = str(f._cache._cache_path)
        except AttributeError:  # no numba, or its private cache layout changed
            continue
        folders.setdefault(path, os.path.join(os.path.dirname(f.py_func.__code__.co_filename),
                                              "__pycache__"))
    for path, installed in folders.items():
        drop_stale_entries(path, installed)


_drop_stale_cache()
