"""The Python side of the compiled loop: :func:`run_compiled` packs the system
(:mod:`vbi3d.solve.compiled.pack`), calls the step loop (:func:`~vbi3d.solve.compiled.loop._kernel`)
chunk by chunk with the packed arrays grouped into its named structures
(:mod:`vbi3d.solve.compiled.structs`), and between chunks condenses again the units whose
one-sided contacts opened or closed, reports progress, and turns a failure into a message.
"""

from __future__ import annotations

import numpy as np

from vbi3d.solve.compiled import structs
from vbi3d.solve.compiled.loop import CONTACT_CHANGED, LAW_FAILED, NOT_CONVERGED, _kernel
from vbi3d.solve.compiled.pack import _lanes, _row_tables, pack
from vbi3d.solve.compiled.unit_tables import _Tables
from vbi3d.solve.wheels import law_tolerance


def run_compiled(system, history, progress=None, chunk: int = 500):
    """Fill ``history`` (a :class:`~vbi3d.solve.engine.RawHistory` with step 0 set) with the
    compiled loop. Returns (status, message)."""
    from vbi3d.solve.divergence import mode_scales, stop_if_bad
    from vbi3d.solve.system import condense

    scales = mode_scales(system.bridge)
    arr = pack(system)
    nm = system.newmark
    a = system.analysis
    bridge = system.bridge
    omega = bridge.omega
    two_zw = 2.0 * np.asarray(bridge.damping) * omega
    c0, c1, *_ = nm.c
    kb = omega**2 + c1 * two_zw + c0
    r_irr, rd_irr, ra_irr = system.irr
    want_open = np.zeros(len(arr["c_k"]), dtype=np.int64)
    # the vehicles' velocities are not kept: the loop needs the previous step's only, in a
    # two-row ring (row step % 2)
    ud_ring = np.zeros((2, history.u.shape[1]))
    in_vx = np.ascontiguousarray(system.input_vx, dtype=float)
    scheme = structs.Scheme(np.array(nm.c), a.coupling == "direct", a.tolerance,
                            a.max_iterations, arr["feedback"], arr["derivatives"])
    modal = structs.Bridge(kb, two_zw)
    inputs = structs.Inputs(system.x, r_irr, rd_irr, ra_irr, in_vx)
    hist = structs.History(history.q, history.qd, history.qa, history.u, ud_ring, history.ua,
                           history.P, history.iterations, history.lifted, history.gap,
                           want_open)
    law_tol = law_tolerance(a)
    step = 1
    n = system.n_steps
    redo = {}
    while step < n:
        stop = min(n, step + chunk)
        packed = _packed(arr, law_tol)
        tracks, points, units, row_tables, lanes, _, laws = packed
        work = structs.scratch(modal, inputs, tracks, points, units, row_tables, lanes, laws,
                               hist)
        code, at, resid = _kernel(step, stop, scheme, modal, inputs, *packed, hist, work)
        history.steps_done = at
        if stop_if_bad(system, history, step, at, scales):  # NaN or exploded: stop there
            return "failed", history.message
        if code == NOT_CONVERGED:
            t = system.time[at]
            return "failed", (
                f"wheel-rail iteration did not converge at step {at} (t = {t:.5f} s): relative "
                f"error {resid:.2e} > tolerance {a.tolerance:.1e} after {a.max_iterations} "
                "iterations; reduce the time step or use coupling = \"direct\""
            )
        if code == LAW_FAILED:
            from vbi3d.solve.contact_set import law_failure

            return "failed", law_failure(system, at)
        if code == CONTACT_CHANGED:
            touched = {arr["c_unit"][cc] for cc in np.flatnonzero(want_open != arr["c_open"])}
            arr["c_open"][:] = want_open
            for e in touched:
                unit = system.units[e]
                mask = tuple(j for cc, (ee, j) in enumerate(arr["c_index"])
                             if ee == e and arr["c_open"][cc])
                condense(unit, nm, a.interaction, mask)  # cached per contact set
            tables = arr["tables"]
            states = {(id(u.model), tuple(u.open_mask)) for u in system.units}
            if not states <= set(tables.by_state) or len(tables.entries) > 2 * len(states):
                # a contact state not in the tables (or too many stale ones): rebuild them
                # from the states in use only, so their size stays bounded on a rough track
                tables = _Tables(tables.nmax, tables.rmax, tables.w, tables.built,
                                 tables.wmax, tables.c1, tables.owidth)
                tables.laws = arr["tables"].laws
                arr["tables"] = tables
                arr["u_tab"] = np.array([tables.add(u) for u in system.units], dtype=np.int64)
                arr.update(tables.arrays())
            else:
                arr["u_tab"] = np.array([tables.add(u) for u in system.units], dtype=np.int64)
            arr.update(_lanes(arr["u_tab"]))
            arr.update(_row_tables(arr, system))
            redo[at] = redo.get(at, 0) + 1
            if redo[at] > 10:
                return "failed", (f"contact set did not settle at step {at} "
                                  f"(t = {system.time[at]:.4f} s)")
            if progress is not None and at > step:  # (wheels that lift change the contact
                progress(at - 1)                    # set every few steps: say how far it is)
            step = at
            continue
        step = stop
        if progress is not None:
            progress(step - 1)
    return "finished", ""


def _packed(arr, law_tol):
    """The packed arrays ``arr`` (:func:`pack`) as the kernel's structures, from the track
    lines to the laws (grouped again at every call: a change of contact state replaces the
    units' tables, their rows' tables and the lanes)."""
    def group(cls, *first):
        return cls(*first, *(arr[f] for f in cls._fields[len(first):]))

    return (group(structs.Tracks), group(structs.Points), group(structs.Units),
            group(structs.RowTables), group(structs.Lanes), group(structs.Contacts),
            group(structs.Laws, arr["has_law"], law_tol))
