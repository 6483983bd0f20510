"""The compiled time-step loop (numba): the same algorithm as :mod:`vbi3d.solve.engine`.

The reference loop in ``engine.py`` is the readable statement of the algorithm; this module is
its fast twin, and the tests hold the two to the same answers.  Everything the loop needs is
packed once into flat, padded arrays (:func:`pack`); the loop itself allocates nothing per step.

Two things keep a step cheap:

* each rail input only sees the modes that are non-zero on its element (on a viaduct of simply
  supported spans a mode lives on one span), found once per track segment;
* vehicles enter only through their condensed step matrices (eqs. 1-2 of ``system.py``), so an
  iteration of the wheel-rail loop is a few small matrix-vector products per unit.

The loop runs in chunks and returns to Python when a one-sided contact opens or closes (the unit
is condensed again with its new contact set and the step redone), when a step fails to
converge, or at the end of a chunk (progress bar, Ctrl-C).
"""

from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - numba is a dependency; the NumPy loop still works
    numba = None

__all__ = ["pack", "run_compiled", "AVAILABLE"]

AVAILABLE = numba is not None

FINISHED, CONTACT_CHANGED, NOT_CONVERGED = 0, 1, 2


def _njit(fn):
    if numba is None:
        return fn
    return numba.njit(cache=True, nogil=True, fastmath=True)(fn)


@_njit
def _locate(x0, length, nseg, x):
    """Segment of x on a line (binary search), and its local coordinate; -1 if off the line."""
    if x < x0[0] - 1e-12 or x > x0[nseg - 1] + length[nseg - 1] + 1e-12:
        return -1, 0.0
    lo, hi = 0, nseg - 1  # the last segment with x0 <= x
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if x0[mid] <= x:
            lo = mid
        else:
            hi = mid - 1
    xi = (x - x0[lo]) / length[lo]
    if xi > 1.0 + 1e-12:
        return -1, 0.0
    return lo, min(max(xi, 0.0), 1.0)


@_njit
def _shapes(x_row, t_x0, t_len, t_nseg, t_act, t_nact, in_track, in_class, k_coef,
            psi_idx, psi, dpsi, ddpsi, psi_n, derivatives):
    """Sparse rail-input shapes at positions x_row: for input i, psi_n[i] modes psi_idx[i, :].

    ``k_coef[c, s, a]`` holds the cubic of the a-th active mode of segment s for input class c
    (track, direction, lateral position and sign: the rail-level shape s_i psi_i)."""
    w = x_row.shape[0]
    for i in range(w):
        k = in_track[i]
        s, xi = _locate(t_x0[k], t_len[k], t_nseg[k], x_row[i])
        if s < 0:
            psi_n[i] = 0
            continue
        L = t_len[k, s]
        na = t_nact[k, s]
        psi_n[i] = na
        cf = k_coef[in_class[i], s]
        for a in range(na):
            c0, c1, c2, c3 = cf[a, 0], cf[a, 1], cf[a, 2], cf[a, 3]
            psi_idx[i, a] = t_act[k, s, a]
            psi[i, a] = c0 + xi * (c1 + xi * (c2 + xi * c3))
            if derivatives:
                dpsi[i, a] = (c1 + xi * (2.0 * c2 + 3.0 * xi * c3)) / L
                ddpsi[i, a] = (2.0 * c2 + 6.0 * xi * c3) / (L * L)


@_njit
def _dot_sparse(idx, val, n, vec):
    s = 0.0
    for a in range(n):
        s += val[a] * vec[idx[a]]
    return s


@_njit
def _rail_motion(w, psi_idx, psi, dpsi, ddpsi, psi_n, q1, in_vx, c0, c1, r0, rd0, ra0,
                 r, rd, ra, derivatives):
    """Rail displacement, velocity and acceleration under every input for modal coordinates
    q1 (eq. 3 of system.py and its time derivatives, convective terms included)."""
    for i in range(w):
        n_i = psi_n[i]
        s0 = _dot_sparse(psi_idx[i], psi[i], n_i, q1)
        r[i] = s0 + r0[i]
        if derivatives:
            s1 = _dot_sparse(psi_idx[i], dpsi[i], n_i, q1)
            s2 = _dot_sparse(psi_idx[i], ddpsi[i], n_i, q1)
            vx = in_vx[i]
            rd[i] = c1 * s0 + vx * s1 + rd0[i]
            ra[i] = c0 * s0 + 2.0 * c1 * vx * s1 + vx * vx * s2 + ra0[i]


@_njit
def _affine3(base, A, x0, x1, x2, use1, use2, out):
    """out = base + A[0] x0 (+ A[1] x1) (+ A[2] x2): eqs. 1 and 2 of system.py for one unit,
    skipping the rail-rate terms the unit does not feel."""
    for a in range(out.shape[0]):
        acc = base[a]
        row = A[0, a]
        for b in range(x0.shape[0]):
            acc += row[b] * x0[b]
        if use1:
            row = A[1, a]
            for b in range(x1.shape[0]):
                acc += row[b] * x1[b]
        if use2:
            row = A[2, a]
            for b in range(x2.shape[0]):
                acc += row[b] * x2[b]
        out[a] = acc


@_njit
def _rail_forces(nU, u_nr, r_off, u_flag, Hm, Ph, r, rd, ra, Pc):
    """P = P_h + H_r r + H_v r' + H_a r'' for every unit (eq. 2 of system.py)."""
    for e in range(nU):
        o, nr = r_off[e], u_nr[e]
        sl = slice(o, o + nr)
        _affine3(Ph[sl], Hm[e, :, :nr, :nr], r[sl], rd[sl], ra[sl], u_flag[e, 0], u_flag[e, 1],
                 Pc[sl])


@_njit
def _modal_forces(w, psi_idx, psi, psi_n, Pc, Qf):
    Qf[:] = 0.0
    for i in range(w):
        p = Pc[i]
        for a in range(psi_n[i]):
            Qf[psi_idx[i, a]] += psi[i, a] * p


@_njit
def _kernel(start, stop, c, direct, tol, max_iter, feedback, derivatives,
            kb, two_zw,
            t_x0, t_len, t_nseg, t_act, t_nact, in_class, k_coef,
            in_track, in_vx, X, R_irr, RD_irr, RA_irr,
            u_n, u_nr, u_off, r_off, u_flag, Kg, KM, KC, Gr, Mrf, Crf, Bm, Sm, Hm,
            c_unit, c_nnz, c_col, c_val, c_k, c_c, c_one, c_open, c_input,
            Q, QD, QA, U, UD, UA, P, Rr, ITER, LIFT, GAP,
            want_open):
    c0, c1, c2, c3, c4, c5 = c[0], c[1], c[2], c[3], c[4], c[5]
    dt = c2 / c0
    m = kb.shape[0]
    w = X.shape[1]
    nU = u_n.shape[0]
    amax = t_act.shape[2]
    d = U.shape[1]
    psi_idx = np.zeros((w, amax), dtype=np.int64)
    psi = np.zeros((w, amax))
    dpsi = np.zeros((w, amax))
    ddpsi = np.zeros((w, amax))
    psi_n = np.zeros(w, dtype=np.int64)
    bm = np.empty(m)
    bc = np.empty(m)
    hist_b = np.empty(m)
    q1 = np.empty(m)
    res = np.empty(m)
    res_prev = np.empty(m)
    Qf = np.empty(m)
    r0 = np.empty(w)
    rd0 = np.zeros(w)
    ra0 = np.zeros(w)
    r = np.empty(w)
    rd = np.zeros(w)
    ra = np.zeros(w)
    Pc = np.empty(w)
    Pp = np.empty(w)
    rp = np.empty(w)
    Ph = np.empty(w)
    hu = np.empty(d)
    vm = np.empty(d)
    vc = np.empty(d)
    u1 = np.empty(d)
    ud1 = np.empty(d)
    ua1 = np.empty(d)
    A = np.empty((m, m))
    G = np.empty((w, m))
    Psi = np.empty((w, m))
    R1 = np.empty((w, m))
    R2 = np.empty((w, m))
    rhs = np.empty(m)

    for step in range(start, stop):
        _shapes(X[step], t_x0, t_len, t_nseg, t_act, t_nact, in_track, in_class, k_coef,
                psi_idx, psi, dpsi, ddpsi, psi_n, derivatives)
        for j in range(m):
            q, qd, qa = Q[step - 1, j], QD[step - 1, j], QA[step - 1, j]
            bm[j] = c0 * q + c2 * qd + c3 * qa
            bc[j] = c1 * q + c4 * qd + c5 * qa
            hist_b[j] = bm[j] + two_zw[j] * bc[j]
            q1[j] = q + dt * qd + 0.5 * dt * dt * qa  # predictor
        for i in range(w):
            r0[i] = R_irr[step, i]
            if derivatives:
                n_i = psi_n[i]
                pb = _dot_sparse(psi_idx[i], psi[i], n_i, bm)
                pc = _dot_sparse(psi_idx[i], psi[i], n_i, bc)
                dc = _dot_sparse(psi_idx[i], dpsi[i], n_i, bc)
                rd0[i] = -pc + RD_irr[step, i]
                ra0[i] = -pb - 2.0 * in_vx[i] * dc + RA_irr[step, i]
        for k in range(d):
            uu, vv, aa = U[step - 1, k], UD[step - 1, k], UA[step - 1, k]
            vm[k] = c0 * uu + c2 * vv + c3 * aa
            vc[k] = c1 * uu + c4 * vv + c5 * aa
        # unit histories: hu = Kinv (g + M vm + C vc); Ph = g_r + Mrf vm + Crf vc - B hu
        for e in range(nU):
            n, nr, o, orr = u_n[e], u_nr[e], u_off[e], r_off[e]
            KMe, KCe, Be = KM[e], KC[e], Bm[e]
            vme, vce, hue = vm[o:o + n], vc[o:o + n], hu[o:o + n]
            for a in range(n):
                acc = Kg[e, a]
                row1, row2 = KMe[a], KCe[a]
                for b in range(n):
                    acc += row1[b] * vme[b] + row2[b] * vce[b]
                hue[a] = acc
            mc = u_flag[e, 2]
            for a in range(nr):
                acc = Gr[e, a]
                row = Be[a]
                for b in range(n):
                    acc -= row[b] * hue[b]
                if mc:
                    row1, row2 = Mrf[e, a], Crf[e, a]
                    for b in range(n):
                        acc += row1[b] * vme[b] + row2[b] * vce[b]
                Ph[orr + a] = acc

        # -- the wheel-rail compatibility loop --------------------------------------------
        iters = 0
        converged = False
        resid = np.inf
        if direct:
            Psi[:, :] = 0.0
            R1[:, :] = 0.0
            R2[:, :] = 0.0
            for i in range(w):
                vx = in_vx[i]
                for a in range(psi_n[i]):
                    j = psi_idx[i, a]
                    Psi[i, j] = psi[i, a]
                    R1[i, j] = c1 * psi[i, a] + vx * dpsi[i, a]
                    R2[i, j] = c0 * psi[i, a] + 2.0 * c1 * vx * dpsi[i, a] + vx * vx * ddpsi[i, a]
            G[:, :] = 0.0
            for i in range(w):
                Pc[i] = Ph[i]
            for e in range(nU):
                nr, o = u_nr[e], r_off[e]
                for a in range(nr):
                    for b in range(nr):
                        hr, hv, ha = Hm[e, 0, a, b], Hm[e, 1, a, b], Hm[e, 2, a, b]
                        Pc[o + a] += hr * r0[o + b] + hv * rd0[o + b] + ha * ra0[o + b]
                        for j in range(m):
                            G[o + a, j] += hr * Psi[o + b, j] + hv * R1[o + b, j] + ha * R2[o + b, j]
            for j in range(m):
                acc = hist_b[j]
                for i in range(w):
                    acc += Psi[i, j] * Pc[i]
                rhs[j] = acc
            A[:, :] = -(Psi.T @ G)
            for j in range(m):
                A[j, j] += kb[j]
            q1[:] = np.linalg.solve(A, rhs)
            iters = 1
            converged = True
        omega_r = 1.0
        have_prev = False
        while not converged:
            iters += 1
            _rail_motion(w, psi_idx, psi, dpsi, ddpsi, psi_n, q1, in_vx, c0, c1, r0, rd0, ra0,
                         r, rd, ra, derivatives)
            _rail_forces(nU, u_nr, r_off, u_flag, Hm, Ph, r, rd, ra, Pc)
            _modal_forces(w, psi_idx, psi, psi_n, Pc, Qf)
            if not feedback:  # moving loads: the forces do not depend on the bridge
                for j in range(m):
                    q1[j] = (Qf[j] + hist_b[j]) / kb[j]
                converged = True
                break
            if have_prev:
                dP, Pmax, dr, rmax = 0.0, 1.0, 0.0, 1e-9
                for i in range(w):
                    dP = max(dP, abs(Pc[i] - Pp[i]))
                    Pmax = max(Pmax, abs(Pc[i]))
                    dr = max(dr, abs(r[i] - rp[i]))
                    rmax = max(rmax, abs(r[i]))
                resid = max(dP / Pmax, dr / rmax)
                if resid <= tol:
                    converged = True
                    break
            if iters >= max_iter:
                break
            for j in range(m):
                res[j] = (Qf[j] + hist_b[j]) / kb[j] - q1[j]
            if have_prev:  # Aitken's dynamic relaxation factor
                num = 0.0
                den = 0.0
                for j in range(m):
                    dres = res[j] - res_prev[j]
                    num += res_prev[j] * dres
                    den += dres * dres
                if den > 0.0:
                    omega_r = -omega_r * num / den
            for j in range(m):
                res_prev[j] = res[j]
                q1[j] += omega_r * res[j]
            for i in range(w):
                Pp[i] = Pc[i]
                rp[i] = r[i]
            have_prev = True
        if not converged:
            return NOT_CONVERGED, step, resid
        # rail motion and forces of the accepted q1; the vehicles' new state (eq. 1)
        _rail_motion(w, psi_idx, psi, dpsi, ddpsi, psi_n, q1, in_vx, c0, c1, r0, rd0, ra0,
                     r, rd, ra, True)
        _rail_forces(nU, u_nr, r_off, u_flag, Hm, Ph, r, rd, ra, Pc)
        for e in range(nU):  # the vehicles' new free DOFs, eq. 1
            n, nr, o, orr = u_n[e], u_nr[e], u_off[e], r_off[e]
            rs = slice(orr, orr + nr)
            _affine3(hu[o:o + n], Sm[e, :, :n, :nr], r[rs], rd[rs], ra[rs], u_flag[e, 0],
                     u_flag[e, 1], u1[o:o + n])
        for k in range(d):
            du = u1[k] - U[step - 1, k]
            ud1[k] = c1 * du - c4 * UD[step - 1, k] - c5 * UA[step - 1, k]
            ua1[k] = c0 * du - c2 * UD[step - 1, k] - c3 * UA[step - 1, k]
        # one-sided contacts: open in tension, close on penetration
        changed = False
        for cc in range(c_unit.shape[0]):
            # relative displacement wheel - rail: a sparse row over the unit's [free, rail]
            e = c_unit[cc]
            n, o, orr = u_n[e], u_off[e], r_off[e]
            gap = 0.0
            gv = 0.0
            for a in range(c_nnz[cc]):
                col = c_col[cc, a]
                val = c_val[cc, a]
                if col < n:
                    gap += val * u1[o + col]
                    gv += val * ud1[o + col]
                else:
                    gap += val * r[orr + col - n]
                    gv += val * rd[orr + col - n]
            GAP[step, c_input[cc]] = gap
            want_open[cc] = c_open[cc]
            if c_one[cc]:
                # the force it carries (or would carry): an open contact closes only when the
                # wheel is below the rail and the force would push (with contact damping a
                # wheel leaving the rail fast would pull), a closed one opens when it pulls
                force = -c_k[cc] * gap - c_c[cc] * gv
                if c_open[cc]:
                    if gap < 0.0 and force > 0.0:
                        want_open[cc] = 0
                        changed = True
                elif force < 0.0:
                    want_open[cc] = 1
                    changed = True
            LIFT[step, c_input[cc]] = c_open[cc] == 1
        if changed:
            return CONTACT_CHANGED, step, 0.0
        for j in range(m):
            du = q1[j] - Q[step - 1, j]
            Q[step, j] = q1[j]
            QD[step, j] = c1 * du - c4 * QD[step - 1, j] - c5 * QA[step - 1, j]
            QA[step, j] = c0 * du - c2 * QD[step - 1, j] - c3 * QA[step - 1, j]
        for k in range(d):
            U[step, k] = u1[k]
            UD[step, k] = ud1[k]
            UA[step, k] = ua1[k]
        for i in range(w):
            P[step, i] = Pc[i]
            Rr[step, i] = r[i]
        ITER[step] = iters
    return FINISHED, stop, 0.0


# ------------------------------------------------------------------------------------------
# packing
# ------------------------------------------------------------------------------------------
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
        mag = np.abs(coef[k, :, :ns]).max(axis=(0, 3))  # (ns, m)
        scale = mag.max(axis=0, initial=0.0)  # per mode
        active.append(mag > 1e-12 * np.maximum(scale, 1e-300))
    amax = max(1, max(int(a.sum(axis=1).max(initial=0)) for a in active))
    act = np.zeros((T, S, amax), dtype=np.int64)
    nact = np.zeros((T, S), dtype=np.int64)
    for k, a in enumerate(active):
        for s in range(a.shape[0]):
            idx = np.flatnonzero(a[s])
            act[k, s, : len(idx)] = idx
            nact[k, s] = len(idx)
    return x0, length, nseg, coef, act, nact


def _input_classes(system, t_coef, act, nact):
    """Rail-level cubic coefficients of the active modes, one table per input class.

    A class is (track, vertical or lateral, weight y_w or -h, sign s_i); the coefficients of
    s_i (phi_z|y + weight phi_rx) are combined here once, not in every step."""
    keys = list(zip(system.input_track.tolist(), system.input_vertical.tolist(),
                    system.input_weight.tolist(), system.input_sign.tolist(), strict=True))
    classes = sorted(set(keys))
    in_class = np.array([classes.index(k) for k in keys], dtype=np.int64)
    T, _, S, m, _ = t_coef.shape
    amax = act.shape[2]
    k_coef = np.zeros((max(len(classes), 1), S, amax, 4))
    for c, (k, vertical, weight, sign) in enumerate(classes):
        base = t_coef[k, 0 if vertical else 1] + weight * t_coef[k, 2]  # (S, m, 4)
        for s in range(S):
            na = nact[k, s]
            k_coef[c, s, :na] = sign * base[s, act[k, s, :na]]
    return in_class, k_coef


def pack(system) -> dict:
    """Flat arrays of a :class:`~vbi3d.solve.system.CoupledSystem` for the kernel."""
    units = system.units
    nU = len(units)
    nmax = max([u.model.n_dofs for u in units] + [1])
    rmax = max([u.model.n_rail for u in units] + [1])
    arrays = dict(
        u_n=np.array([u.model.n_dofs for u in units], dtype=np.int64),
        u_nr=np.array([u.model.n_rail for u in units], dtype=np.int64),
        u_off=np.array([u.dofs[0] if len(u.dofs) else 0 for u in units], dtype=np.int64),
        r_off=np.array([u.inputs[0] if len(u.inputs) else 0 for u in units], dtype=np.int64),
        u_flag=np.zeros((nU, 3), dtype=np.bool_),
        Kg=np.zeros((nU, nmax)), KM=np.zeros((nU, nmax, nmax)), KC=np.zeros((nU, nmax, nmax)),
        Gr=np.zeros((nU, rmax)), Mrf=np.zeros((nU, rmax, nmax)), Crf=np.zeros((nU, rmax, nmax)),
        Bm=np.zeros((nU, rmax, nmax)), Sm=np.zeros((nU, 3, nmax, rmax)),
        Hm=np.zeros((nU, 3, rmax, rmax)),
    )
    for e, unit in enumerate(units):
        # the kernel addresses a unit's DOFs and rail inputs as contiguous slices
        for idx in (unit.dofs, unit.inputs):
            if len(idx) and not np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
                raise ValueError("unit DOFs and rail inputs must be contiguous")
        _fill_unit(arrays, e, unit)
    contacts = [(e, j, c) for e, u in enumerate(units) for j, c in enumerate(u.model.contacts)
                if system.analysis.interaction == "vbi"]
    nC = len(contacts)
    arrays.update(
        c_unit=np.array([e for e, _, _ in contacts], dtype=np.int64),
        c_k=np.array([c.k for _, _, c in contacts], dtype=float),
        c_c=np.array([c.c for _, _, c in contacts], dtype=float),
        c_one=np.array([c.one_sided for _, _, c in contacts], dtype=np.bool_),
        c_open=np.zeros(nC, dtype=np.int64),
        c_input=np.zeros(nC, dtype=np.int64),
        c_index=[(e, j) for e, j, _ in contacts],
    )
    nnz = max([int(np.count_nonzero(c.w)) for _, _, c in contacts] + [1])
    arrays.update(c_nnz=np.zeros(nC, dtype=np.int64), c_col=np.zeros((nC, nnz), dtype=np.int64),
                  c_val=np.zeros((nC, nnz)))
    for cc, (e, _, c) in enumerate(contacts):
        unit = units[e]
        cols = np.flatnonzero(c.w)
        arrays["c_nnz"][cc] = len(cols)
        arrays["c_col"][cc, : len(cols)] = cols
        arrays["c_val"][cc, : len(cols)] = c.w[cols]
        name = _contact_rail(unit.model, c)
        arrays["c_input"][cc] = unit.inputs[unit.model.rail_names.index(name)]
    (arrays["t_x0"], arrays["t_len"], arrays["t_nseg"], t_coef, arrays["t_act"],
     arrays["t_nact"]) = _track_arrays(system)
    arrays["in_class"], arrays["k_coef"] = _input_classes(system, t_coef, arrays["t_act"],
                                                          arrays["t_nact"])
    feedback = any(np.any(np.asarray(H) != 0.0) for u in units for H in u.H)
    arrays["feedback"] = bool(feedback)
    # rail velocities/accelerations (and the shape derivatives they need) only when used
    arrays["derivatives"] = bool(arrays["u_flag"][:, :2].any()) or system.analysis.coupling == "direct"
    return arrays


def _contact_rail(model, c) -> str:
    rail = getattr(c, "rail", None)
    if rail:
        return rail
    if model.dimension == "2d":
        return f"axle{c.axle + 1}.{c.direction}"
    return f"axle{c.axle + 1}.{c.side}.{c.direction}"


def _fill_unit(arrays, e, unit):
    n, nr = unit.model.n_dofs, unit.model.n_rail
    Kinv = unit.Kinv
    arrays["Kg"][e, :n] = Kinv @ unit.g_f + unit.u_const
    arrays["KM"][e, :n, :n] = Kinv @ unit.Mff
    arrays["KC"][e, :n, :n] = Kinv @ unit.Cff
    arrays["Gr"][e, :nr] = unit.g_r
    arrays["Mrf"][e, :nr, :n] = unit.Mrf
    arrays["Crf"][e, :nr, :n] = unit.Crf
    arrays["Bm"][e, :nr, :n] = unit.B
    for k in range(3):
        arrays["Sm"][e, k, :n, :nr] = unit.S[k]
        arrays["Hm"][e, k, :nr, :nr] = unit.H[k]
    for k in range(2):  # does the unit feel rail velocity (k = 0) / acceleration (k = 1)?
        arrays["u_flag"][e, k] = bool(np.any(unit.H[k + 1] != 0) or np.any(unit.S[k + 1] != 0))
    arrays["u_flag"][e, 2] = bool(np.any(unit.Mrf != 0) or np.any(unit.Crf != 0))


def run_compiled(system, history, progress=None, chunk: int = 500):
    """Fill ``history`` (a :class:`~vbi3d.solve.engine.RawHistory` with step 0 set) with the
    compiled loop. Returns (status, message)."""
    from vbi3d.solve.system import condense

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
    ud_hist = np.zeros_like(history.u)
    step = 1
    n = system.n_steps
    redo = {}
    while step < n:
        stop = min(n, step + chunk)
        code, at, resid = _kernel(
            step, stop, np.array(nm.c), a.coupling == "direct", a.tolerance, a.max_iterations,
            arr["feedback"], arr["derivatives"], kb, two_zw,
            arr["t_x0"], arr["t_len"], arr["t_nseg"], arr["t_act"], arr["t_nact"],
            arr["in_class"], arr["k_coef"],
            system.input_track.astype(np.int64), system.input_vx, system.x, r_irr, rd_irr,
            ra_irr,
            arr["u_n"], arr["u_nr"], arr["u_off"], arr["r_off"], arr["u_flag"], arr["Kg"],
            arr["KM"], arr["KC"],
            arr["Gr"], arr["Mrf"], arr["Crf"], arr["Bm"], arr["Sm"], arr["Hm"],
            arr["c_unit"], arr["c_nnz"], arr["c_col"], arr["c_val"], arr["c_k"], arr["c_c"], arr["c_one"], arr["c_open"],
            arr["c_input"],
            history.q, history.qd, history.qa, history.u, ud_hist, history.ua, history.P,
            history.r, history.iterations, history.lifted, history.gap, want_open,
        )
        history.steps_done = at
        if code == NOT_CONVERGED:
            t = system.time[at]
            return "failed", (
                f"wheel-rail iteration did not converge at step {at} (t = {t:.5f} s): relative "
                f"change {resid:.2e} > tolerance {a.tolerance:.1e} after {a.max_iterations} "
                "iterations; reduce the time step or use coupling = \"direct\""
            )
        if code == CONTACT_CHANGED:
            touched = {arr["c_unit"][cc] for cc in np.flatnonzero(want_open != arr["c_open"])}
            arr["c_open"][:] = want_open
            for e in touched:
                unit = system.units[e]
                mask = tuple(j for cc, (ee, j) in enumerate(arr["c_index"])
                             if ee == e and arr["c_open"][cc])
                condense(unit, nm, a.interaction, mask)
                _fill_unit(arr, e, unit)
                arr["derivatives"] = arr["derivatives"] or bool(arr["u_flag"][e, :2].any())
            redo[at] = redo.get(at, 0) + 1
            if redo[at] > 10:
                return "failed", (f"contact set did not settle at step {at} "
                                  f"(t = {system.time[at]:.4f} s)")
            step = at
            continue
        step = stop
        if progress is not None:
            progress(step - 1)
    return "finished", ""
