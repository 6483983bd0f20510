"""Packing: a coupled system laid out once as the flat, padded arrays the compiled loop reads
(docs/kernel.md maps each to its symbol of docs/theory.md and to the NumPy loop).

* the track lines and their active modes (:func:`_track_arrays`), the rail-level cubics of
  the input classes and row kinds (:func:`_input_classes`, :func:`_kind_coef`), the points,
  rows and groups (:func:`_points`, :func:`_group_coef`): Psi, Psi', Psi'' of (3.4), Sec. 5;
* the units' step tables (:class:`~vbi3d.solve.compiled.unit_tables._Tables`), their rows'
  H_s (:func:`_row_tables`) and lane groups (:func:`_lanes`): (5.1)-(5.3);
* the one-sided contacts (:func:`_contact_rows`) and the nonlinear laws' corrections (Sec. 7).

:func:`pack` returns them in one dict, by the names of docs/kernel.md;
:func:`vbi3d.solve.compiled.driver.run_compiled` groups them into the kernel's structures.
"""

from __future__ import annotations

import numpy as np

from vbi3d.solve.compiled.unit_tables import _Tables
from vbi3d.solve.contact_law import N_CORR
from vbi3d.solve.wheels import separated, wheel_laws


def _track_arrays(system):
    lines = [t.line.line for t in system.tracks]
    m = system.bridge.n_modes
    S = max(len(line.x0) for line in lines)
    T = len(lines)
    x0 = np.full((T, S), np.inf)
    length = np.ones((T, S))
    nseg = np.zeros(T, dtype=np.int64)
    coef = np.zeros((T, 3, S, m, 4))
    active = []
    for k, line in enumerate(lines):
        ns = len(line.x0)
        x0[k, :ns] = line.x0
        length[k, :ns] = line.length
        nseg[k] = ns
        for qi, q in enumerate(("z", "y", "rx")):
            coef[k, qi, :ns] = np.transpose(line.coef[q], (1, 0, 2))
        a = np.abs(coef[k, :, :ns])
        # (elementwise maxima: numpy's reductions over axes of length 3 and 4 are slow)
        mag = np.maximum.reduce([a[i, ..., j] for i in range(3) for j in range(4)])  # (ns, m)
        scale = mag.max(axis=0, initial=0.0)  # per mode
        active.append(mag > 1e-12 * np.maximum(scale, 1e-300))
    amax = max(1, max(int(a.sum(axis=1).max(initial=0)) for a in active))
    act = np.zeros((T, S, amax), dtype=np.int64)
    nact = np.zeros((T, S), dtype=np.int64)
    for k, a in enumerate(active):
        # each segment's active modes in ascending order (a stable sort puts them first)
        first = np.argsort(~a, axis=1, kind="stable")[:, :amax]
        n_a = a.sum(axis=1)
        act[k, : a.shape[0]] = np.where(np.arange(amax) < n_a[:, None], first, 0)
        nact[k, : a.shape[0]] = n_a
    return x0, length, nseg, coef, act, nact


def _input_classes(system, t_coef, act, nact):
    """Rail-level cubic coefficients of the active modes, one table per input class.

    A class is (track, vertical or lateral, weight y_w or -h, sign s_i); the coefficients of
    s_i (phi_z|y + weight phi_rx) are combined here once, not in every step.  Returns the class
    of each input, the tables (class, segment, active mode, 4) and each class's track."""
    keys = list(zip(system.input_track.tolist(), system.input_vertical.tolist(),
                    system.input_weight.tolist(), system.input_sign.tolist(), strict=True))
    classes = sorted(set(keys))
    in_class = np.array([classes.index(k) for k in keys], dtype=np.int64)
    T, _, S, m, _ = t_coef.shape
    amax = act.shape[2]
    coef = np.zeros((max(len(classes), 1), S, amax, 4))
    seg = np.arange(S)[:, None]
    for c, (k, vertical, weight, sign) in enumerate(classes):
        base = t_coef[k, 0 if vertical else 1] + weight * t_coef[k, 2]  # (S, m, 4)
        used = (np.arange(amax) < nact[k][:, None])[:, :, None]  # (S, amax, 1)
        coef[c] = np.where(used, sign * base[seg, act[k]], 0.0)
    return in_class, coef, np.array([k for k, *_ in classes], dtype=np.int64)


def _kind_coef(kinds, coef, class_track, t_len):
    """The cubics of the row kinds (class, order of x-derivative): the derivative of
    a0 + a1 xi + a2 xi^2 + a3 xi^3 (xi = (x - x0) / L) is (a1 + 2 a2 xi + 3 a3 xi^2) / L, the
    second (2 a2 + 6 a3 xi) / L^2, so that the kernel evaluates every row as one cubic."""
    out = np.zeros((max(len(kinds), 1),) + coef.shape[1:])
    for n, (c, order) in enumerate(kinds):
        a = coef[c]
        inv_l = 1.0 / t_len[class_track[c]][:, None]  # (S, 1)
        if order == 0:
            out[n] = a
        elif order == 1:
            for j in range(3):
                out[n, :, :, j] = (j + 1) * a[:, :, j + 1] * inv_l
        else:
            out[n, :, :, 0] = 2.0 * a[:, :, 2] * inv_l**2
            out[n, :, :, 1] = 6.0 * a[:, :, 3] * inv_l**2
    return out


def _group_coef(row_kind, p_nrow, k_coef):
    """The points' groups (same kinds in their four rows) and each group's cubics, laid out
    (group, segment, active mode, coefficient, row) for :func:`_shapes`."""
    keys = [tuple(int(k) if j < n else -1 for j, k in enumerate(kinds))
            for kinds, n in zip(row_kind.tolist(), p_nrow.tolist(), strict=True)]
    groups = list(dict.fromkeys(keys))
    g_coef = np.zeros((max(len(groups), 1),) + k_coef.shape[1:3] + (4, 4))
    for g, key in enumerate(groups):
        for row, kind in enumerate(key):
            if kind >= 0:
                g_coef[g, :, :, :, row] = k_coef[kind]
    return dict(p_group=np.array([groups.index(k) for k in keys], dtype=np.int64),
                g_coef=g_coef)


def _input_orders(system) -> np.ndarray:
    """How far each rail input's motion is differentiated: 2 where its vehicle has mass on the
    input (it feels r''), 1 where it has damping on it (creep dampers, contact damping: r'),
    else 0; 2 everywhere for the direct coupling, which forms R1 and R2 for every input.

    Read from the models' M and C, so it holds for every contact set: opening a contact only
    takes couplings out (S and H, eq. 1-2 of system.py, use the columns of C_fr, C_rr, M_fr,
    M_rr only)."""
    w = system.n_inputs
    if system.analysis.coupling == "direct":
        return np.full(w, 2, dtype=np.int64)
    orders = np.zeros(w, dtype=np.int64)
    if system.analysis.interaction != "vbi":
        return orders
    of_model = {}  # model -> order of each of its rail inputs (cars of one kind share one)
    for unit in system.units:
        model = unit.model
        if id(model) not in of_model:
            n = model.n_dofs
            o = np.zeros(model.n_rail, dtype=np.int64)
            for order, A in ((1, model.C), (2, model.M)):
                A = A.tocoo()
                o[A.col[(A.col >= n) & (A.data != 0.0)] - n] = order
            of_model[id(model)] = o
        orders[unit.inputs] = of_model[id(model)]
    return orders


def _points(system, in_class, orders=None):
    """Group the rail inputs into points (same track, same x at every step: the inputs of one
    axle) and, within a point, into rows: one per class of its inputs (same class, same
    rail-level shape), and one per class and order of x-derivative its inputs' rates need
    (``orders``, see :func:`_input_orders`).

    A point has at most four rows (the kernel evaluates a point's rows together, four at a
    time); one with more is split into several points at the same x. Row k of point p is row
    4 p + k.  Returns the row kinds (class, order) in use, each row's kind, and each input's
    rows of order 0, 1, 2 (in_row, in_drow, in_ddrow); a derivative row the input does not
    have is 4 nP, an entry the kernel keeps at zero."""
    w = system.n_inputs
    orders = [0] * w if orders is None else orders.tolist()
    in_class = in_class.tolist()  # (Python scalars: the loops below are Python's)
    track = system.input_track.tolist()
    groups = {}  # path -> its inputs (system.input_path: same track, same x at every step)
    for i, path in enumerate(system.input_path.tolist()):
        groups.setdefault(path, []).append(i)
    members = sorted(groups.values(), key=lambda g: g[0])
    p_col, p_track, p_nrow, row_kind, kinds = [], [], [], [], []
    rows_of = np.full((w, 3), -1, dtype=np.int64)
    for g in members:
        classes = list(dict.fromkeys(in_class[i] for i in g))
        need = dict.fromkeys(classes, 0)
        for i in g:
            need[in_class[i]] = max(need[in_class[i]], orders[i])
        rows = [(c, d) for d in range(3) for c in classes if need[c] >= d]
        slot = {}
        for r0 in range(0, len(rows), 4):
            part = rows[r0:r0 + 4]
            p = len(p_col)
            p_col.append(g[0])
            p_track.append(track[g[0]])
            p_nrow.append(len(part))
            for kind in part:
                if kind not in kinds:
                    kinds.append(kind)
                slot[kind] = 4 * p + part.index(kind)
            row_kind.append([kinds.index(kind) for kind in part] + [0] * (4 - len(part)))
        for i in g:
            rows_of[i] = [slot.get((in_class[i], d), -1) for d in range(3)]
    rows_of[rows_of < 0] = 4 * len(p_col)
    as_int = lambda v: np.array(v, dtype=np.int64)  # noqa: E731
    return dict(p_col=as_int(p_col), p_track=as_int(p_track), p_nrow=as_int(p_nrow),
                row_kind=np.array(row_kind, dtype=np.int64).reshape(-1, 4), kinds=kinds,
                in_row=rows_of[:, 0].copy(), in_drow=rows_of[:, 1].copy(),
                in_ddrow=rows_of[:, 2].copy())



def pack(system) -> dict:
    """Flat arrays of a :class:`~vbi3d.solve.system.CoupledSystem` for the kernel."""
    units = system.units
    nmax = max([u.model.n_dofs for u in units] + [1])
    nmax = (nmax + 15) // 16 * 16  # K_hat^-1 rows padded for the vectorised loop
    rmax = max([u.model.n_rail for u in units] + [1])
    vbi = system.analysis.interaction == "vbi"
    laws = [wheel_laws(u.model) if vbi else None for u in units]
    n_wheels = [lw.n_wheels if lw is not None else 0 for lw in laws]
    tables = _Tables(nmax, rmax, system.n_inputs, wmax=max(n_wheels + [1]),
                     c1=system.newmark.c[1],
                     owidth=max([lw.obs_width for lw in laws if lw is not None] + [1]))
    tables.laws = vbi
    arrays = dict(
        u_n=np.array([u.model.n_dofs for u in units], dtype=np.int64),
        u_nr=np.array([u.model.n_rail for u in units], dtype=np.int64),
        u_off=np.array([u.dofs[0] if len(u.dofs) else 0 for u in units], dtype=np.int64),
        r_off=np.array([u.inputs[0] if len(u.inputs) else 0 for u in units], dtype=np.int64),
        tables=tables,
    )
    for unit in units:
        # the kernel addresses a unit's DOFs and rail inputs as contiguous slices
        for idx in (unit.dofs, unit.inputs):
            if len(idx) and not np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
                raise ValueError("unit DOFs and rail inputs must be contiguous")
    arrays["u_tab"] = np.array([tables.add(u) for u in units], dtype=np.int64)
    arrays.update(tables.arrays())
    arrays.update(_lanes(arrays["u_tab"]))
    # the corrections of the nonlinear contacts: one vector, each unit's from l_off
    sizes = [N_CORR * nw for nw in n_wheels]
    arrays["l_off"] = np.cumsum([0] + sizes)[:-1].astype(np.int64)
    arrays["l_scale"] = np.array([lw.scale if lw is not None else 1.0 for lw in laws])
    arrays["LC"] = np.concatenate(
        [np.array(getattr(u, "_law_c0", np.zeros(0)), dtype=float).reshape(-1)[:k]
         if len(getattr(u, "_law_c0", ())) == k else np.zeros(k)
         for u, k in zip(units, sizes, strict=True)] + [np.zeros(0)])
    arrays["has_law"] = bool(any(n_wheels))
    contacts = [(e, j, c) for e, u in enumerate(units) for j, c in enumerate(u.model.contacts)
                if system.analysis.interaction == "vbi"]
    nC = len(contacts)
    arrays.update(
        c_unit=np.array([e for e, _, _ in contacts], dtype=np.int64),
        c_k=np.array([c.k for _, _, c in contacts], dtype=float),
        c_c=np.array([c.c for _, _, c in contacts], dtype=float),
        c_G=np.array([c.hertz_G for _, _, c in contacts], dtype=float),
        c_one=np.array([c.one_sided for _, _, c in contacts], dtype=np.bool_),
        c_law=np.array([j in separated(units[e].model) for e, j, _ in contacts],
                       dtype=np.bool_),
        c_open=np.zeros(nC, dtype=np.int64),
        c_index=[(e, j) for e, j, _ in contacts],
    )
    # a contact's relative displacement w . [free, rail] as two sparse rows with absolute
    # indices, into the vehicles' DOFs and into the rail inputs (padded with weight 0); the
    # rows relative to the unit are made once per model (the cars of a train share one)
    of_model = {}
    parts = []
    for e, u in enumerate(units):
        if system.analysis.interaction != "vbi" or not u.model.contacts:
            continue
        if id(u.model) not in of_model:
            of_model[id(u.model)] = _contact_rows(u.model)
        fi, fv, ri, rv, ci = of_model[id(u.model)]
        parts.append((fi + arrays["u_off"][e], fv, ri + arrays["r_off"][e], rv,
                      ci + arrays["r_off"][e]))
    starts = np.cumsum([0] + [len(pt[4]) for pt in parts])
    for k, name in ((0, "c_fi"), (1, "c_fv"), (2, "c_ri"), (3, "c_rv")):
        width = max([pt[k].shape[1] for pt in parts] + [1])
        out = np.zeros((nC, width), dtype=np.int64 if k in (0, 2) else float)
        for pt, c0 in zip(parts, starts, strict=False):
            out[c0:c0 + len(pt[k]), :pt[k].shape[1]] = pt[k]
        arrays[name] = out
    arrays["c_input"] = np.zeros(nC, dtype=np.int64)
    for pt, c0 in zip(parts, starts, strict=False):
        arrays["c_input"][c0:c0 + len(pt[4])] = pt[4]
    (arrays["t_x0"], arrays["t_len"], arrays["t_nseg"], t_coef, arrays["t_act"],
     arrays["t_nact"]) = _track_arrays(system)
    in_class, coef, class_track = _input_classes(system, t_coef, arrays["t_act"],
                                                 arrays["t_nact"])
    orders = _input_orders(system)
    arrays.update(_points(system, in_class, orders))
    arrays.update(_group_coef(arrays["row_kind"], arrays["p_nrow"],
                              _kind_coef(arrays["kinds"], coef, class_track, arrays["t_len"])))
    _check_orders(arrays, orders)
    arrays.update(_row_tables(arrays, system))
    feedback = any(np.any(np.asarray(H) != 0.0) for u in units for H in u.H)
    arrays["feedback"] = bool(feedback)
    # rail velocities/accelerations (and the shape derivatives they need) only where used
    arrays["derivatives"] = int(orders.max(initial=0))
    return arrays


def _contact_rows(model):
    """A model's contacts as sparse rows of w over its free DOFs and over its rail inputs
    (unit-relative indices, padded with weight 0), and each contact's rail input."""
    n = model.n_dofs
    W = np.array([c.w for c in model.contacts])  # (contacts, n + n_rail)
    out = []
    for block in (W[:, :n], W[:, n:]):
        nz = block != 0.0
        width = max(int(nz.sum(axis=1).max(initial=0)), 1)
        idx = np.argsort(~nz, axis=1, kind="stable")[:, :width]  # the non-zeros first
        val = np.where(np.take_along_axis(nz, idx, axis=1),
                       np.take_along_axis(block, idx, axis=1), 0.0)
        out += [np.where(val != 0.0, idx, 0), val]
    return (*out, np.asarray(model.contact_inputs, dtype=np.int64))


LANES_MIN = 16  # units of one table entry computed side by side from this many on (below,
# the matrix product's call and cache costs outweigh the per-unit products: chunk-min 1.03 for
# 8 identical cars, 1.01 for 12, 0.95 for 20)


def _lanes(u_tab) -> dict:
    """The lane groups (see :func:`_lane_histories`): the table entries with at least
    LANES_MIN units, their units, and each unit's group (-1: computed on its own)."""
    members = {}
    for e, t in enumerate(u_tab.tolist()):
        members.setdefault(t, []).append(e)
    groups = [(t, es) for t, es in members.items() if len(es) >= LANES_MIN]
    u_lane = np.full(len(u_tab), -1, dtype=np.int64)
    for g, (_, es) in enumerate(groups):
        u_lane[es] = g
    return dict(u_lane=u_lane, g_tab=np.array([t for t, _ in groups], dtype=np.int64),
                g_start=np.cumsum([0] + [len(es) for _, es in groups]).astype(np.int64),
                g_units=np.array([e for _, es in groups for e in es], dtype=np.int64))


def _row_tables(arrays, system) -> dict:
    """Each unit's rail forces over its points' rows, for :func:`_row_forces`: H_s = H_x X,
    where X maps the rows of the unit's points (row 4 p_first on, contiguous) to its rail
    state x (the rows' part of it: x = x_q0 + X s, eq. 3 and its rates as in
    :func:`_rail_motion`).  Units with the same table entry, the same rows relative to their
    first and the same speeds share one H_s.  (The points of a unit are contiguous, as
    _points makes them; a range that held another unit's rows would still give the right
    forces: their columns in H_s are zero.)  Also is_r: 1 for the rows of order 0 that an
    input reads (the rows whose change is a change of rail displacement), and u_np, the
    number of points from p_first, by which the loop finds the units on the bridge."""
    c0, c1 = system.newmark.c[0], system.newmark.c[1]
    w = arrays["tables"].w
    nW = 4 * len(arrays["p_col"])
    vx = np.asarray(system.input_vx, dtype=float)
    rows = np.stack([arrays["in_row"], arrays["in_drow"], arrays["in_ddrow"]])  # (3, w)
    n_units = len(arrays["u_tab"])
    p_first = np.zeros(n_units, dtype=np.int64)
    spans = []
    for e in range(n_units):
        o, nr = arrays["r_off"][e], arrays["u_nr"][e]
        used = rows[:, o:o + nr][rows[:, o:o + nr] < nW]
        lo = int(used.min()) // 4 if used.size else 0
        hi = int(used.max()) // 4 + 1 if used.size else lo
        p_first[e] = lo
        spans.append(4 * (hi - lo))
    sw = max(8, (max(spans + [1]) + 7) // 8 * 8)
    rmax = arrays["Hx"].shape[1]
    entries, index = [], {}
    u_hs = np.zeros(n_units, dtype=np.int64)
    for e in range(n_units):
        t, o, nr = arrays["u_tab"][e], arrays["r_off"][e], arrays["u_nr"][e]
        rel = np.where(rows[:, o:o + nr] < nW, rows[:, o:o + nr] - 4 * p_first[e], -1)
        key = (int(t), rel.tobytes(), vx[o:o + nr].tobytes())
        if key not in index:
            H = np.zeros((rmax, sw))
            for b in range(arrays["x_n"][t]):
                order, i = divmod(int(arrays["x_idx"][t, b]), w)
                col = arrays["Hx"][t, :, b]
                # x_b's rows and weights: r = s, r' = c1 s + v s', r'' = c0 s + 2 c1 v s' + v^2 s''
                v = vx[o + i]
                weights = ((1.0,), (c1, v), (c0, 2.0 * c1 * v, v * v))[order]
                for k, wgt in enumerate(weights):
                    if rel[k, i] >= 0:
                        H[:, rel[k, i]] += wgt * col
            index[key] = len(entries)
            entries.append(H)
        u_hs[e] = index[key]
    is_r = np.zeros(nW + sw)
    is_r[arrays["in_row"][arrays["in_row"] < nW]] = 1.0
    Hs = np.stack(entries) if entries else np.zeros((1, rmax, sw))
    return dict(Hs=Hs, u_hs=u_hs, p_first=p_first, u_np=np.array(spans, dtype=np.int64) // 4,
                is_r=is_r)


def _check_orders(arrays, orders):
    """Every rail rate a unit's H or S multiplies has its derivative rows (_input_orders)."""
    for e, t in enumerate(arrays["u_tab"]):
        cols = arrays["x_idx"][t, :arrays["x_n"][t]]
        w = arrays["tables"].w
        if np.any(orders[arrays["r_off"][e] + cols % w] < cols // w):
            raise RuntimeError("kernel.pack: a unit feels a rail rate its model has no damping "
                               "or mass on")

