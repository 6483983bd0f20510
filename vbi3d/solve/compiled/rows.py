"""Points and rows: the bridge's sparse rail-level shapes at the axles' positions, and the
products of the loop that run over them (docs/kernel.md, "Points and rows").

A point is the rail inputs of one axle (same track, same x); a row is one rail-level shape
s_i psi_i of its inputs, or an x-derivative of it.  Symbols of docs/theory.md:

* :func:`_shapes` evaluates the rows of Psi, Psi', Psi'' of (3.4) and Sec. 5 at the step's
  x_i(t) (cubics per element, Sec. 2), on the modes active on each point's segment only;
* :func:`_row_dots` forms Psi q (and Psi bc, Psi bm: the history terms of (3.2), (3.3));
* :func:`_row_changes` and :func:`_row_forces` the change of the rows between iterates and
  the change of P it makes, H_s ds (G of (5.3) restricted to a unit's rows);
* :func:`_modal_forces` the modal load Psi^T P of the bridge's equation (4.1).
"""

from __future__ import annotations

from vbi3d.solve.compiled.jit import _njit


@_njit
def _locate(t_x0, t_len, k, nseg, x, s):
    """Segment of x on line k and its local coordinate; (-1, 0) if off the line.

    The segment is the last one with x0 <= x (as a binary search would give), found by walking
    from s, the segment of the previous step (the wheel moved by v dt, a fraction of a
    segment); s < 0 (first step, or off the line before) starts a binary search instead."""
    if x < t_x0[k, 0] - 1e-12 or x > t_x0[k, nseg - 1] + t_len[k, nseg - 1] + 1e-12:
        return -1, 0.0
    if s < 0:
        lo, hi = 0, nseg - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if t_x0[k, mid] <= x:
                lo = mid
            else:
                hi = mid - 1
        s = lo
    else:
        while s + 1 < nseg and t_x0[k, s + 1] <= x:
            s += 1
        while s > 0 and t_x0[k, s] > x:
            s -= 1
    xi = (x - t_x0[k, s]) / t_len[k, s]
    if xi > 1.0 + 1e-12:
        return -1, 0.0
    return s, min(max(xi, 0.0), 1.0)


@_njit
def _shapes(x_row, p_col, p_track, p_seg, t_x0, t_len, t_nseg, t_act, t_nact, p_group,
            g_coef, p_n, p_idx, psi):
    """Sparse rail-level shapes at the points' positions: point p sees the p_n[p] modes
    p_idx[p, :]; its row k has the values psi[p, :, k].

    Each row is of a kind: an input class (track, direction, lateral position and sign: the
    rail-level shape s_i psi_i) and an order of x-derivative (0, 1, 2).  Points with the same
    four kinds of row form a group, and ``g_coef[group, s, a, j, k]`` holds coefficient j of
    row k's cubic in the local coordinate of segment s for the a-th active mode (derivatives
    included, their coefficients already divided by the segment length to that order; rows a
    point does not have are zero): the four rows are evaluated together, from 16 coefficients
    side by side in memory."""
    for p in range(p_col.shape[0]):
        k = p_track[p]
        s, xi = _locate(t_x0, t_len, k, t_nseg[k], x_row[p_col[p]], p_seg[p])
        p_seg[p] = s
        if s < 0:
            p_n[p] = 0
            continue
        na = t_nact[k, s]
        p_n[p] = na
        coef = g_coef[p_group[p], s]
        out = psi[p]
        for a in range(na):
            p_idx[p, a] = t_act[k, s, a]
            cf = coef[a]
            for w in range(4):
                out[a, w] = cf[0, w] + xi * (cf[1, w] + xi * (cf[2, w] + xi * cf[3, w]))


@_njit
def _row_dots(p_n, p_idx, A, vec, out):
    """out[4 p + k] = A[p, :, k] . vec[active modes of point p] for every point p and row k < 4
    (zero for a point off the track, and for rows it does not have).

    The four rows of a point are accumulated together, one active mode at a time (the mode's
    value loaded once, four independent sums): no horizontal reduction per row, which for ~10
    active modes cost more than the products (in isolation, perf_ref's points: 2.0 -> 1.2 us)."""
    for p in range(p_n.shape[0]):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        for a in range(p_n[p]):
            v = vec[p_idx[p, a]]
            s0 += A[p, a, 0] * v
            s1 += A[p, a, 1] * v
            s2 += A[p, a, 2] * v
            s3 += A[p, a, 3] * v
        out[4 * p] = s0
        out[4 * p + 1] = s1
        out[4 * p + 2] = s2
        out[4 * p + 3] = s3



@_njit
def _row_forces(ds, Hs, u_hs, p_first, Pc, au, n_au, u_nr, r_off):
    """An evaluation after the step's first, in the points' rows: the forces' change H_s ds
    of every unit au[:n_au], for the rows' change ds (:func:`_row_changes`), added to Pc.
    H_s (:func:`_row_tables`) is the unit's H over its rail state times the map from its
    points' rows (a contiguous slice from row 4 p_first) to that state: one dense product on
    contiguous rows, where the first pass gathers the inputs' rail motion and then the state
    (perf_ref's 13 cars on the bridge: 2.1 against 3.9 us for the whole pass).  The rail
    motion itself is not formed until an iterate is accepted.

    Returned: the largest change of P and the largest |P|."""
    dP, Pmax = 0.0, 0.0
    sw = Hs.shape[2]
    for k in range(n_au):
        e = au[k]
        o, j0 = r_off[e], 4 * p_first[e]
        He = Hs[u_hs[e]]
        # over the padded width (zero columns meet the next unit's rows, or ds's zero tail)
        dse = ds[j0:j0 + sw]
        for a in range(u_nr[e]):
            acc = 0.0
            for b in range(sw):
                acc += He[a, b] * dse[b]
            v = Pc[o + a] + acc
            dP = max(dP, abs(acc))
            Pmax = max(Pmax, abs(v))
            Pc[o + a] = v
    return dP, Pmax


@_njit
def _row_changes(s_new, s0, ds, is_r):
    """ds = s_new - s0 and s0 = s_new, over all rows (s_new from :func:`_row_dots`); returns
    the largest change of a row of order 0 that an input reads (is_r: the rows whose change
    is a change of rail displacement)."""
    dr = 0.0
    for j in range(s_new.shape[0]):
        d = s_new[j] - s0[j]
        dr = max(dr, abs(d) * is_r[j])
        ds[j] = d
        s0[j] = s_new[j]
    return dr


@_njit
def _modal_forces(p_n, p_idx, psi, in_row, Pc, Prow, Qf, au, n_au, u_nr, r_off):
    """Qf = sum_i s_i psi_i P_i, summed per row first (inputs of one row share psi), then per
    point onto its active modes.  Only the units au[:n_au] have inputs on the bridge."""
    Prow[:] = 0.0
    for k in range(n_au):
        e = au[k]
        for i in range(r_off[e], r_off[e] + u_nr[e]):
            Prow[in_row[i]] += Pc[i]
    Qf[:] = 0.0
    for p in range(p_n.shape[0]):
        f0, f1, f2, f3 = Prow[4 * p], Prow[4 * p + 1], Prow[4 * p + 2], Prow[4 * p + 3]
        for a in range(p_n[p]):
            Qf[p_idx[p, a]] += (psi[p, a, 0] * f0 + psi[p, a, 1] * f1 + psi[p, a, 2] * f2
                                + psi[p, a, 3] * f3)

