"""The step loop: Newmark's step of the bridge's modes coupled to the vehicles through the
wheel-rail loop, the compiled statement of ``engine._integrate_numpy`` (docs/theory.md,
Secs. 4-7; docs/kernel.md, "The step loop").

:func:`_kernel` runs the steps [start, stop): per step the predictor and history terms
(Sec. 4, (5.1)-(5.2)), the fixed-point iteration on q with Aitken's relaxation and the error
estimate of :func:`error_estimate` (Sec. 6; or the direct coupling, (6.1)), the vehicles'
update, the passes of the nonlinear contact laws (Sec. 7) and the test of the one-sided
contacts.  It returns to the driver (:mod:`vbi3d.solve.compiled.driver`) with a status code
when a contact opens or closes, a step fails, or the chunk ends.

Its arguments are the named structures of :mod:`vbi3d.solve.compiled.structs`, unpacked into
locals at the top so that the loop reads plain arrays.
"""

from __future__ import annotations

import numpy as np

from vbi3d.solve.compiled.corrections import _add_correction, _add_delta, _observe
from vbi3d.solve.compiled.jit import _njit
from vbi3d.solve.compiled.rails import _rail_forces, _rail_motion
from vbi3d.solve.compiled.rows import _modal_forces, _row_changes, _row_dots, _row_forces, _shapes
from vbi3d.solve.compiled.vehicles import (
    _lane_histories,
    _lane_update,
    _unit_histories,
    _vehicle_update,
)
from vbi3d.solve.contact_law import (
    N_CORR,
    N_OBS,
    _solve_in_place,
    accept_law_change,
    contact_force,
    lifted_by_law,
    solve_unit,
)
from vbi3d.solve.wheels import MAX_LAW_PASSES, MAX_NEWTON

__all__ = ["error_estimate", "FINISHED", "CONTACT_CHANGED", "NOT_CONVERGED", "LAW_FAILED"]

FINISHED, CONTACT_CHANGED, NOT_CONVERGED, LAW_FAILED = 0, 1, 2, 3


@_njit
def error_estimate(change, theta):
    """Error of an iterate of the wheel-rail loop, from the change its pass made and the
    contraction theta of the iteration (the larger ratio of successive changes of the last two
    passes): theta / (1 - theta) * change bounds the distance to the fixed point of a map
    contracting by theta.  It is smaller than the change when theta < 1/2 (the iteration stops
    earlier than a test on the change would) and larger when the iteration converges slowly
    (it stops later).  Without a contraction yet, or when the changes grow (at round-off), the
    change itself is the measure, as in a plain test on successive iterates."""
    if theta < 1.0:
        return theta / (1.0 - theta) * change
    return change


@_njit
def _kernel(start, stop, scheme, bridge, inputs, tracks, points, units, row_tables, lanes,
            contacts, laws, hist, work):
    """The steps [start, stop); returns (status code, the step it stopped at, the residual
    of a step that failed).  The arguments are :mod:`vbi3d.solve.compiled.structs`'s; ``work``
    (:func:`~vbi3d.solve.compiled.structs.scratch`) fresh for each call."""
    # the structures' arrays as locals, under the names the loop and docs/kernel.md use
    c, direct, tol, max_iter = scheme.c, scheme.direct, scheme.tol, scheme.max_iter
    feedback, derivatives = scheme.feedback, scheme.derivatives
    kb, two_zw = bridge.kb, bridge.two_zw
    t_x0, t_len, t_nseg, t_act, t_nact = (tracks.t_x0, tracks.t_len, tracks.t_nseg,
                                          tracks.t_act, tracks.t_nact)
    p_col, p_track, p_group, g_coef = (points.p_col, points.p_track, points.p_group,
                                       points.g_coef)
    in_row, in_drow, in_ddrow, is_r = (points.in_row, points.in_drow, points.in_ddrow,
                                       points.is_r)
    X, R_irr, RD_irr, RA_irr, in_vx = (inputs.X, inputs.R_irr, inputs.RD_irr, inputs.RA_irr,
                                       inputs.in_vx)
    u_tab, u_n, u_nr, u_off, r_off = units.u_tab, units.u_n, units.u_nr, units.u_off, units.r_off
    Uc, KMC, Gr = units.Uc, units.KMC, units.Gr
    ph_nnz, ph_col, ph_val = units.ph_nnz, units.ph_col, units.ph_val
    x_n, x_idx, Hx, Sx, Hm = units.x_n, units.x_idx, units.Hx, units.Sx, units.Hm
    Hs, u_hs, p_first, u_np = row_tables.Hs, row_tables.u_hs, row_tables.p_first, row_tables.u_np
    u_lane, g_tab, g_start, g_units = lanes.u_lane, lanes.g_tab, lanes.g_start, lanes.g_units
    c_fi, c_fv, c_ri, c_rv = contacts.c_fi, contacts.c_fv, contacts.c_ri, contacts.c_rv
    c_k, c_c, c_G, c_one = contacts.c_k, contacts.c_c, contacts.c_G, contacts.c_one
    c_open, c_input, c_law = contacts.c_open, contacts.c_input, contacts.c_law
    has_law, law_tol, l_nw, l_off, l_scale, LC = (laws.has_law, laws.law_tol, laws.l_nw,
                                                  laws.l_off, laws.l_scale, laws.LC)
    l_D, l_E, l_Jo, l_oc, l_ou, l_ov = (laws.l_D, laws.l_E, laws.l_Jo, laws.l_oc, laws.l_ou,
                                        laws.l_ov)
    l_par, l_tread, l_blk, l_nb = laws.l_par, laws.l_tread, laws.l_blk, laws.l_nb
    Q, QD, QA, U, UD, UA, P = hist.Q, hist.QD, hist.QA, hist.U, hist.UD, hist.UA, hist.P
    ITER, LIFT, GAP, want_open = hist.ITER, hist.LIFT, hist.GAP, hist.want_open
    c0, c1, c2, c3, c4, c5 = c[0], c[1], c[2], c[3], c[4], c[5]
    dt = c2 / c0
    m = kb.shape[0]
    w = X.shape[1]
    nU = u_tab.shape[0]
    d = U.shape[1]
    p_seg, p_idx, p_n, psi = work.p_seg, work.p_idx, work.p_n, work.psi
    s0, ds, s_new, s1, Prow = work.s0, work.ds, work.s_new, work.s1, work.Prow
    au = work.au
    bm, bc, hist_b, q1, res, res_prev, Qf = (work.bm, work.bc, work.hist_b, work.q1, work.res,
                                             work.res_prev, work.Qf)
    rd0, ra0, rall, xb, Ph = work.rd0, work.ra0, work.rall, work.xb, work.Ph
    r = rall[:w]
    rd = rall[w:2 * w]
    ra = rall[2 * w:]
    hu, vm, vc, z = work.hu, work.vm, work.vc, work.z
    zbuf, hbuf, xbuf, ubuf = work.zbuf, work.hbuf, work.xbuf, work.ubuf
    A, G, Psi, R1, R2, rhs, p0 = work.A, work.G, work.Psi, work.R1, work.R2, work.rhs, work.p0
    one_block = work.one_block
    changes = work.changes
    obs0, l_dc, l_c, l_obs, l_phi = work.obs0, work.l_dc, work.l_c, work.l_obs, work.l_phi
    l_Jphi, l_A, l_R = work.l_Jphi, work.l_A, work.l_R

    for step in range(start, stop):
        # the step's rows of the history are its working arrays (a step redone after a
        # change of contact rewrites them; the velocities' ring keeps the previous row)
        u1, ud1, ua1, Pc = U[step], UD[step & 1], UA[step], P[step]
        _shapes(X[step], p_col, p_track, p_seg, t_x0, t_len, t_nseg, t_act, t_nact, p_group,
                g_coef, p_n, p_idx, psi)
        for j in range(m):
            q, qd, qa = Q[step - 1, j], QD[step - 1, j], QA[step - 1, j]
            bm[j] = c0 * q + c2 * qd + c3 * qa
            bc[j] = c1 * q + c4 * qd + c5 * qa
            hist_b[j] = bm[j] + two_zw[j] * bc[j]
            q1[j] = q + dt * qd + 0.5 * dt * dt * qa  # predictor
        r0 = R_irr[step]
        # rail velocity and acceleration at q = 0 (history and convection), where used
        if derivatives >= 1:
            _row_dots(p_n, p_idx, psi, bc, s1)
            for i in range(w):
                rd0[i] = -s1[in_row[i]] + RD_irr[step, i]
        if derivatives >= 2:
            _row_dots(p_n, p_idx, psi, bm, s0)
            for i in range(w):
                ra0[i] = -s0[in_row[i]] - 2.0 * in_vx[i] * s1[in_drow[i]] + RA_irr[step, i]
        for k in range(d):
            uu, vv, aa = U[step - 1, k], UD[(step - 1) & 1, k], UA[step - 1, k]
            vm[k] = c0 * uu + c2 * vv + c3 * aa
            vc[k] = c1 * uu + c4 * vv + c5 * aa
        _unit_histories(u_tab, u_lane, u_n, u_nr, u_off, r_off, Uc, KMC, Gr, ph_nnz, ph_col,
                        ph_val, vm, vc, z, hu, Ph)
        if g_tab.shape[0]:
            _lane_histories(g_tab, g_start, g_units, u_n, u_nr, u_off, r_off, Uc, KMC, Gr,
                            ph_nnz, ph_col, ph_val, vm, vc, zbuf, hbuf, hu, Ph)
        # units with no input on the bridge: their rail motion is the irregularity's whatever
        # q is, so their forces are fixed for the step: computed once here (the same products
        # as in the iteration), left out of it, and their share of the convergence test's
        # scales (max |P|, max |r|) taken here
        n_au = np.int64(0)  # (not the literal 0: one signature for the callees)
        n_off = nU
        rmax0 = 1e-9
        for e in range(nU):
            on = False
            for p in range(p_first[e], p_first[e] + u_np[e]):
                if p_n[p] > 0:
                    on = True
                    break
            if on:
                au[n_au] = e
                n_au += 1
            else:
                n_off -= 1
                au[n_off] = e
                # (the rail motion of the units on the bridge is set by the iteration)
                for i in range(r_off[e], r_off[e] + u_nr[e]):
                    r[i] = r0[i]
                    rmax0 = max(rmax0, abs(r0[i]))
                    rd[i] = rd0[i]
                    if derivatives >= 2:
                        ra[i] = ra0[i]
        if has_law:  # the corrections of the nonlinear contacts: loads of the linear step
            for e in range(nU):
                t = u_tab[e]
                nc = N_CORR * l_nw[t]
                if nc:
                    _add_correction(l_D, l_E, t, LC, l_off[e], nc, u_n[e], u_nr[e],
                                    u_off[e], r_off[e], hu, Ph)
        settled = False
        dc_prev = 0.0  # the last pass's largest change of a correction / wheel load
        for law_pass in range(MAX_LAW_PASSES):  # (one pass without nonlinear contacts)
            Pmax0 = _rail_forces(u_tab, u_nr, r_off, x_n, x_idx, Hx, Ph, rall, xb, Pc,
                                 au[n_au:], nU - n_au)
            Pmax0 = max(Pmax0, 1.0)

            # -- the wheel-rail compatibility loop ----------------------------------------
            iters = 0
            converged = False
            resid = np.inf
            if direct:
                for i in range(w):  # (loops, not slices: a slice's checks compile for seconds)
                    for j in range(m):
                        Psi[i, j] = 0.0
                        R1[i, j] = 0.0
                        R2[i, j] = 0.0
                for i in range(w):  # (direct coupling: every input has its derivative rows)
                    p, k = in_row[i] >> 2, in_row[i] & 3
                    pd, kd = in_drow[i] >> 2, in_drow[i] & 3
                    pdd, kdd = in_ddrow[i] >> 2, in_ddrow[i] & 3
                    vx = in_vx[i]
                    for a in range(p_n[p]):
                        j = p_idx[p, a]  # (points at one x share their segment's active modes)
                        ps, dp, ddp = psi[p, a, k], psi[pd, a, kd], psi[pdd, a, kdd]
                        Psi[i, j] = ps
                        R1[i, j] = c1 * ps + vx * dp
                        R2[i, j] = c0 * ps + 2.0 * c1 * vx * dp + vx * vx * ddp
                for i in range(w):
                    for j in range(m):
                        G[i, j] = 0.0
                for i in range(w):
                    p0[i] = Ph[i]
                for e in range(nU):
                    t, nr, o = u_tab[e], u_nr[e], r_off[e]
                    for a in range(nr):
                        for b in range(nr):
                            hr, hv, ha = Hm[t, 0, a, b], Hm[t, 1, a, b], Hm[t, 2, a, b]
                            p0[o + a] += hr * r0[o + b] + hv * rd0[o + b] + ha * ra0[o + b]
                            for j in range(m):
                                G[o + a, j] += hr * Psi[o + b, j] + hv * R1[o + b, j] + ha * R2[o + b, j]
                for j in range(m):
                    acc = hist_b[j]
                    for i in range(w):
                        acc += Psi[i, j] * p0[i]
                    rhs[j] = acc
                # A = diag(kb) - Psi^T G, solved in place (loops, not BLAS and LAPACK: their
                # wrappers cost a quarter of the kernel's compile time; this path is the
                # option, the iteration the default)
                for j in range(m):
                    for k in range(m):
                        acc = 0.0
                        for i in range(w):
                            acc += Psi[i, j] * G[i, k]
                        A[j, k] = -acc
                    A[j, j] += kb[j]
                # (one block: rows [0, 1] scaled by m; ``direct``, True here, as a value)
                _solve_in_place(A, rhs, one_block, np.int64(1), m, direct)
                for j in range(m):
                    q1[j] = rhs[j]
                iters = 1
                converged = True
            omega_r = 1.0
            have_prev = False
            changes[0], changes[1] = 0.0, 0.0  # the last contraction ratio and change
            fresh = False  # Pc and the rows s0 belong to the accepted q1
            r_scale = 1e-9
            dP, Pmax, dr = 0.0, 1.0, 0.0  # (the changes the test reads, from the second pass on)
            while not converged:
                iters += 1
                # one evaluation of the coupling at q1 for the units on the bridge: rail motion
                # and rail forces P = P_h + H_r r + H_v r' + H_a r'' (eq. 2); the changes from the
                # previous iterate and the largest magnitudes are the convergence test's.  (The
                # loop calls these leaves itself: a compiled helper that calls others counts a
                # reference up and down, atomically, for every array it is passed; in a profile
                # of perf_ref NRT_incref/decref fell from 3.7 to 1.8 % of the samples.)
                if iters == 1:
                    # (no previous iterate: nothing of it is tested but r's scale)
                    _row_dots(p_n, p_idx, psi, q1, s0)
                    rmax = _rail_motion(s0, in_row, in_drow, in_ddrow, in_vx, c0, c1, r0, rd0,
                                        ra0, rall, derivatives, au, n_au, u_nr, r_off)
                    _rail_forces(u_tab, u_nr, r_off, x_n, x_idx, Hx, Ph, rall, xb, Pc, au, n_au)
                    r_scale = max(rmax, rmax0)  # (the test's scale of r: the first iterate's)
                else:  # the later passes in the points' rows
                    _row_dots(p_n, p_idx, psi, q1, s_new)
                    dr = _row_changes(s_new, s0, ds, is_r)
                    dP, Pmax = _row_forces(ds, Hs, u_hs, p_first, Pc, au, n_au, u_nr, r_off)
                if not feedback:  # moving loads: the forces do not depend on the bridge
                    _modal_forces(p_n, p_idx, psi, in_row, Pc, Prow, Qf, au, n_au, u_nr, r_off)
                    for j in range(m):
                        q1[j] = (Qf[j] + hist_b[j]) / kb[j]
                    converged = True
                    break
                if have_prev:
                    # changes from the previous iterate (the units off the bridge change nothing:
                    # their share of the scales is in Pmax0, rmax0), and the error estimate of
                    # the iterate they belong to (see error_estimate)
                    change = max(dP / max(Pmax, Pmax0), dr / r_scale)
                    theta = change / changes[1] if changes[1] > 0.0 else np.inf
                    resid = error_estimate(change, max(theta, changes[0]))
                    changes[0], changes[1] = theta, change
                    if resid <= tol:
                        converged = True
                        fresh = True
                        break
                if iters >= max_iter:
                    break
                # (modal forces only now: the pass that shows convergence does not need them)
                _modal_forces(p_n, p_idx, psi, in_row, Pc, Prow, Qf, au, n_au, u_nr, r_off)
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
                have_prev = True
            if not converged:
                return NOT_CONVERGED, step, resid
            # rail motion (the rates only where a unit feels them: otherwise rd, ra enter nothing
            # below) and forces of the accepted q1: when the iteration stops on the convergence
            # test, q1 is not moved after its last pass, which left the forces and rows computed
            if fresh:
                _rail_motion(s0, in_row, in_drow, in_ddrow, in_vx, c0, c1, r0, rd0, ra0, rall,
                             derivatives, au, n_au, u_nr, r_off)
            else:
                _row_dots(p_n, p_idx, psi, q1, s0)
                _rail_motion(s0, in_row, in_drow, in_ddrow, in_vx, c0, c1, r0, rd0, ra0, rall,
                             derivatives, au, n_au, u_nr, r_off)
                _rail_forces(u_tab, u_nr, r_off, x_n, x_idx, Hx, Ph, rall, xb, Pc, au, n_au)
            _vehicle_update(u_tab, u_lane, u_n, u_off, r_off, x_n, x_idx, Sx, hu, rall, xb, u1)
            if g_tab.shape[0]:
                _lane_update(g_tab, g_start, g_units, u_n, u_off, r_off, x_n, x_idx, Sx, hu, rall,
                             xbuf, ubuf, u1)
            for k in range(d):
                du = u1[k] - U[step - 1, k]
                ud1[k] = c1 * du - c4 * UD[(step - 1) & 1, k] - c5 * UA[step - 1, k]
                ua1[k] = c0 * du - c2 * UD[(step - 1) & 1, k] - c3 * UA[step - 1, k]
            if not has_law:
                settled = True
                break
            # the nonlinear contacts: the residual of each unit's law at this state, and
            # Newton's corrections with its rails held; the step is coupled again until every
            # residual is within the tolerance, or the bridge's answer to the changes would be
            # (accept_law_change)
            settled = True
            res_pass, dc_pass = 0.0, 0.0
            # the first pass: every unit; the later ones only those on the bridge, au[:n_au]
            # (a unit off it left the first at Newton's converged state with its rails held,
            # which are its rails: later passes change nothing)
            for k in range(nU if law_pass == 0 else n_au):
                e = au[k]
                t = u_tab[e]
                nw = l_nw[t]
                if nw == 0:
                    continue
                _observe(l_oc, l_ou, l_ov, t, N_OBS * nw, u_n[e], u_off[e], r_off[e],
                         u1, ud1, r, rd, obs0)
                lo = l_off[e]
                tol_e = law_tol * l_scale[e]
                for a in range(N_CORR * nw):
                    l_c[a] = LC[lo + a]
                res0, its = solve_unit(nw, t, obs0, l_Jo, l_par, l_tread, l_blk, l_nb[t], l_c,
                                       l_dc, tol_e, np.int64(MAX_NEWTON), l_obs, l_phi, l_Jphi,
                                       l_A, l_R)
                if its >= MAX_NEWTON:
                    return LAW_FAILED, step, res0
                res_pass = max(res_pass, res0 / l_scale[e])
                if res0 > tol_e:
                    settled = False
                    nc = N_CORR * nw
                    big = 0.0
                    for a in range(nc):
                        LC[lo + a] += l_dc[a]
                        big = max(big, abs(l_dc[a]))
                    dc_pass = max(dc_pass, big / l_scale[e])
                    # (and into the state with the rails held, u1 and Pc: kept if the changes
                    # are accepted, else the next pass recomputes them)
                    _add_delta(l_D, l_E, t, l_dc, nc, u_n[e], u_nr[e], u_off[e], r_off[e],
                               hu, Ph, u1, Pc)
            if settled:
                break
            if accept_law_change(res_pass, dc_pass, dc_prev, tol, law_tol):
                for k in range(d):  # the vehicles' rates at the accepted state
                    du = u1[k] - U[step - 1, k]
                    ud1[k] = c1 * du - c4 * UD[(step - 1) & 1, k] - c5 * UA[step - 1, k]
                    ua1[k] = c0 * du - c2 * UD[(step - 1) & 1, k] - c3 * UA[step - 1, k]
                settled = True
                break
            dc_prev = dc_pass
        if not settled:
            return LAW_FAILED, step, 0.0
        # one-sided contacts: open in tension, close on penetration
        changed = False
        for cc in range(c_k.shape[0]):
            # relative displacement wheel - rail: a sparse row over the free DOFs and one over
            # the rail inputs (absolute indices; padding has weight 0)
            gap = 0.0
            for a in range(c_fi.shape[1]):
                gap += c_fv[cc, a] * u1[c_fi[cc, a]]
            for a in range(c_ri.shape[1]):
                gap += c_rv[cc, a] * r[c_ri[cc, a]]
            GAP[step, c_input[cc]] = gap
            if not (c_law[cc] or c_one[cc]):
                continue
            gv = 0.0
            if c_c[cc] != 0.0:  # (the gap's rate only where there is contact damping)
                for a in range(c_fi.shape[1]):
                    gv += c_fv[cc, a] * ud1[c_fi[cc, a]]
                for a in range(c_ri.shape[1]):
                    gv += c_rv[cc, a] * rd[c_ri[cc, a]]
            if c_law[cc]:  # the law lifts the wheel: its contact stays closed in the tables
                if lifted_by_law(gap, gv, c_k[cc], c_c[cc], c_G[cc]):
                    LIFT[step, c_input[cc]] = True
            else:
                # the force it carries (or would carry): an open contact closes only when the
                # wheel is below the rail and the force would push (with contact damping a
                # wheel leaving the rail fast would pull), a closed one opens when it pulls
                force = contact_force(gap, gv, c_k[cc], c_c[cc], c_G[cc])
                flip = (gap < 0.0 and force > 0.0) if c_open[cc] else force < 0.0
                if flip:
                    if not changed:  # (want_open: the contact set wanted, written on a change)
                        for a in range(want_open.shape[0]):
                            want_open[a] = c_open[a]
                        changed = True
                    want_open[cc] = 1 - c_open[cc]
                if c_open[cc]:  # (the row starts all False)
                    LIFT[step, c_input[cc]] = True
        if changed:
            for cc in range(c_k.shape[0]):  # (the step is redone: its row starts again)
                LIFT[step, c_input[cc]] = False
            return CONTACT_CHANGED, step, 0.0
        for j in range(m):
            du = q1[j] - Q[step - 1, j]
            Q[step, j] = q1[j]
            QD[step, j] = c1 * du - c4 * QD[step - 1, j] - c5 * QA[step - 1, j]
            QA[step, j] = c0 * du - c2 * QD[step - 1, j] - c3 * QA[step - 1, j]
        ITER[step] = iters
    return FINISHED, stop, 0.0

