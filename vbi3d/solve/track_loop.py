"""The step loop with track structures (reference NumPy form).

The structure z = [u_track, q] (:mod:`vbi3d.solve.track_layout`) obeys, per Newmark step,

    A z = T^T P + M_z b_m + C_z b_c,        A = K_z + c1 C_z + c0 M_z   (constant),

and the vehicles' rail forces are affine in z through their condensed steps
(:mod:`vbi3d.solve.system`, eqs. 1-2) and the rail motion under the wheels,

    r = T z + r0,   r' = R1 z + r0',   r'' = R2 z + r0'',
    R1 = c1 T + V T',   R2 = c0 T + 2 c1 V T' + V^2 T''   (V = diag v_x; convective terms),

so P = p0 + G z with G = H_r T + H_v R1 + H_a R2.  The step is solved as the one linear system
(A - T^T G) z = T^T p0 + M_z b_m + C_z b_c it is: A is factorised once, and T^T G has rank
at most w (the rail inputs), so by the Woodbury identity

    z = A^(-1) (rhs + T^T c),    (I - G Z) c = G y,    y = A^(-1) rhs,   Z = A^(-1) T^T,

c = G z - p0 the forces' correction.  G Z = G_c D needs only the dynamic receptance D between
the inputs, local along the rails (:class:`~vbi3d.solve.track_solver.StepSolver`): a step
costs two solves with A and small products per wheel, linear in the train's length.

The fixed-point iteration of the point-contact loop is not used here: a wheel's Hertz spring
(~1.5 GN/m) is stiffer than the rail under it within one step, and that iteration would not
contract.  One-sided contacts are checked after the step as in :mod:`vbi3d.solve.engine`.
The run starts from the static equilibrium of the vehicles on the track (rails deflected
under the wheels, deck included).

Nonlinear contacts (Hertz, saturated creep, flanges: :mod:`vbi3d.solve.contact_law`) enter as
on point contacts, as correction loads c of the linear step (u += D c, p0 += E c,
:mod:`vbi3d.solve.wheels`): the step's forces P = p0 + (I - G Z)^-1 G (B y + D p0), with
I - G Z factorised once per step, give the rows under the inputs B z = B y + D P and so the
wheels' observations; Newton's method on each unit's corrections, with the unit's rails free
within the step (:mod:`vbi3d.solve.track_law`), and the step is solved again with the new
corrections until every unit's law residual is within its tolerance, or the track's and the
deck's answer to the last changes would be (:func:`~vbi3d.solve.contact_law.accept_law_change`,
as on point contacts: the changes are then kept with the rails held; ``iterations``: the
solves, law passes, of each step).  The final state is then the full solve with A.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla

from vbi3d.solve.contact_law import accept_law_change
from vbi3d.solve.contact_set import law_failed, record_contacts, update_contacts
from vbi3d.solve.system import unit_history
from vbi3d.solve.track_law import track_jacobian, track_law
from vbi3d.solve.track_layout import input_rows
from vbi3d.solve.track_solver import StepSolver
from vbi3d.solve.wheels import (
    MAX_LAW_PASSES,
    Scratch,
    corrected_loads,
    law_pass,
    law_tolerance,
    static_corrections,
    wheel_laws,
)

__all__ = ["integrate_track", "static_start"]

MAX_STATIC_ROUNDS = 50  # rounds of the static start (track, then contacts) before giving up


def _static_condensed(unit, interaction: str):
    """(P_s, H_s): the unit's rail forces P = P_s + H_s r in static equilibrium of its free
    DOFs (moving loads: the static forces, H_s = 0)."""
    model = unit.model
    n = model.n_dofs
    nr = model.n_rail
    if interaction == "moving-load":
        return np.asarray(unit.static_forces, dtype=float), np.zeros((nr, nr))
    K = model.K.toarray()
    g = np.asarray(model.gravity, dtype=float)
    if n == 0:
        return g.copy(), -K
    Kff, Kfr, Krf, Krr = K[:n, :n], K[:n, n:], K[n:, :n], K[n:, n:]
    X = np.linalg.solve(Kff, np.column_stack([g[:n], Kfr]))
    return g[n:] - Krf @ X[:, 0], -(Krr - Krf @ X[:, 1:])


def static_start(system, h) -> np.ndarray:
    """Static equilibrium of vehicles, track and deck at t = 0; fills step 0 of h, returns z.

    (K_z - T^T H_s T) z = T^T (P_s + P_c) by the Woodbury identity on a factorised K_z, P_c
    the rail forces of the nonlinear contacts' corrections (:mod:`vbi3d.solve.wheels`; Hertz
    compresses more than its tangent at the static load), found with the rails held at the
    last rail deflection and repeated until they no longer change (the track, some 100 MN/m
    under a wheel, is an order softer than the wheel's Hertz spring: a few rounds).  Each
    unit with nonlinear contacts keeps its corrections in ``unit._law_c0``."""
    lay = system.structure
    rows = input_rows(system, 0)
    r_irr = system.irr[0][0]
    w, n = system.n_inputs, lay.n
    Hs = np.zeros((w, w))
    Ps = np.zeros(w)
    for unit in system.units:
        i = unit.inputs
        P_u, H_u = _static_condensed(unit, system.analysis.interaction)
        Hs[np.ix_(i, i)] = H_u
        Ps[i] = P_u + H_u @ r_irr[i]
    lu = spla.splu(lay.K.tocsc())
    Z = lu.solve(np.column_stack([rows.transpose(e, n) for e in np.eye(w)]))  # K^-1 T^T
    TZ = np.column_stack([rows.apply(Z[:, j]) for j in range(w)])
    woodbury = scipy.linalg.lu_factor(np.eye(w) - Hs @ TZ)
    vbi = system.analysis.interaction == "vbi"
    law_units = [u for u in system.units if vbi and wheel_laws(u.model) is not None]
    tol = law_tolerance(system.analysis)
    Pc = np.zeros(w)
    for unit in system.units:
        unit._law_c0 = np.zeros(0)
    for _round in range(MAX_STATIC_ROUNDS):
        y = lu.solve(rows.transpose(Ps + Pc, n))
        z = y + Z @ scipy.linalg.lu_solve(woodbury, Hs @ rows.apply(y))
        r = rows.apply(z) + r_irr
        for unit in system.units:
            model, nf = unit.model, unit.model.n_dofs
            if nf and system.analysis.interaction != "moving-load":
                K = model.K.toarray()
                h.u[0, unit.dofs] = np.linalg.solve(K[:nf, :nf], model.gravity[:nf]
                                                    - K[:nf, nf:] @ r[unit.inputs])
        P = Ps + Hs @ (r - r_irr)
        Pc_new = np.zeros(w)
        for unit in law_units:
            i = unit.inputs
            unit._law_c0, h.u[0, unit.dofs], _ = static_corrections(
                unit, h.u[0, unit.dofs], r[i], tol)
            lw = wheel_laws(unit.model)
            full = np.concatenate([h.u[0, unit.dofs], r[i]])
            Pc_new[i] = (unit.model.rail_forces(full) + lw.W[:, unit.model.n_dofs:].T
                         @ unit._law_c0 - P[i])
        scale = max([wheel_laws(u.model).scale for u in law_units], default=1.0)
        done = np.max(np.abs(Pc_new - Pc), initial=0.0) <= tol * scale
        Pc = Pc_new
        if done:
            break
    else:
        raise RuntimeError("no static equilibrium of the vehicles on the track structure "
                           f"with the nonlinear contacts after {MAX_STATIC_ROUNDS} rounds")
    h.P[0] = P + Pc
    h.q[0] = z[lay.n_track:]
    if h.rail is not None:
        h.rail[0] = r
    return z


def integrate_track(system, h, progress=None, *, compiled: bool = True):
    """Run the time loop on the track structures (see the module docstring): the compiled
    twin of :mod:`vbi3d.solve.track_kernel` (default, where numba is available) or this
    module's NumPy statement of it."""
    from threadpoolctl import threadpool_limits

    from vbi3d.solve import kernel, track_kernel

    # small dense products: BLAS threads only contend (a 6 x 6 solve took 7 ms threaded)
    with threadpool_limits(limits=1, user_api="blas"):
        if compiled and kernel.AVAILABLE and track_kernel.AVAILABLE:
            return track_kernel.run_track_compiled(system, h, static_start(system, h),
                                                   progress)
        return _integrate(system, h, progress)


def _integrate(system, h, progress):
    from vbi3d.solve.divergence import mode_scales, stop_if_bad

    scales = mode_scales(system.bridge)
    lay = system.structure
    nm = system.newmark
    c0, c1, *_ = nm.c
    a = system.analysis
    n, w, d = system.n_steps, system.n_inputs, system.n_dofs
    Mz, Cz = lay.M, lay.C
    solver = StepSolver(lay, nm)
    r_irr, rd_irr, ra_irr = system.irr
    vx = system.input_vx
    contact_units = [u for u in system.units if u.model.contacts and a.interaction == "vbi"]

    z = static_start(system, h)
    zd = np.zeros(lay.n)
    za = np.zeros(lay.n)
    u = h.u[0].copy()
    ud = np.zeros(d)
    ua = np.zeros(d)
    nt = lay.n_track
    eye = np.eye(w)
    # nonlinear contacts: the units with a law and their corrections (from the static state)
    law_units = [k for k, unit in enumerate(system.units)
                 if a.interaction == "vbi" and wheel_laws(unit.model) is not None]
    corr = {k: system.units[k]._law_c0.copy() for k in law_units}
    scratch = Scratch(max([wheel_laws(system.units[k].model).n_wheels for k in law_units],
                          default=1))
    law_tol = law_tolerance(a)
    for step in range(1, n):
        rows = input_rows(system, step)
        bm, bc = nm.history(z, zd, za)
        rhs_hist = Mz @ bm + Cz @ bc
        y_h = solver.solve(rhs_hist)
        By_h = np.concatenate([rows.apply(y_h, k) for k in range(3)])
        r0 = r_irr[step]
        rd0 = -rows.apply(bc) + rd_irr[step]
        ra0 = -rows.apply(bm) - 2.0 * vx * rows.apply(bc, 1) + ra_irr[step]
        D = solver.receptance(rows)  # (3w, w): B A^-1 T^T
        vm, vc = nm.history(u, ud, ua)
        for _attempt in range(10):
            p0_lin = np.empty(w)
            Gc = np.zeros((w, 3 * w))  # G z = Gc [T z; T' z; T'' z]
            hu_lin = {}
            for k, unit in enumerate(system.units):
                i = unit.inputs
                hu_lin[k], p0_lin[i] = unit_history(unit, vm, vc, r0, rd0, ra0)
                Hr, Hv, Ha = unit.H
                v_i = vx[i]
                Gc[np.ix_(i, i)] = Hr + c1 * Hv + c0 * Ha
                Gc[np.ix_(i, w + i)] = (Hv + 2.0 * c1 * Ha) * v_i
                Gc[np.ix_(i, 2 * w + i)] = Ha * v_i**2
            # P = p0 + c: the forces' correction c = G z - p0 solves (I - G Z) c = G y,
            # y = A^-1 (rhs + T^T p0), and the rows under the inputs are B z = B y_h + D P
            woodbury = scipy.linalg.lu_factor(eye - Gc @ D)
            laws = {k: track_law(system.units[k], nm, vx[system.units[k].inputs])
                    for k in law_units}
            jac = {}  # the laws' Jacobians with each unit's rails free within the step
            for k in law_units:
                _, _, Ek, Jo, _, K, _ = laws[k]
                i = system.units[k].inputs
                rows3 = np.concatenate([i, w + i, 2 * w + i])
                jac[k] = track_jacobian(Jo, K, Ek, D[np.ix_(rows3, i)], Gc[np.ix_(i, rows3)])
            dc_prev = 0.0  # the last pass's largest change of a correction / wheel load
            for _pass in range(MAX_LAW_PASSES):
                hu, p0 = corrected_loads(system, law_units, laws, corr, hu_lin, p0_lin)
                P = p0 + scipy.linalg.lu_solve(woodbury, Gc @ (By_h + D @ p0))
                if not law_units:
                    break
                Bz = (By_h + D @ P).reshape(3, w)
                r_tot, rd_tot, _, u1 = _rail_and_vehicles(system, Bz, r0, rd0, ra0, hu, c0, c1)
                ud1, _ = nm.update(u1, u, ud, ua)
                settled = law_pass(system, law_units, laws, jac, corr, u1, ud1, r_tot,
                                   rd_tot, law_tol, scratch)
                if settled is None:
                    return law_failed(h, system, step)
                if settled:
                    break
                if accept_law_change(scratch.res_pass, scratch.dc_pass, dc_prev, a.tolerance,
                                     law_tol):
                    # the changes kept with the rails held: the vehicles' loads and the rail
                    # forces move by D dc and E dc; the track and the deck answer them in
                    # the final solve
                    p_old = p0
                    hu, p0 = corrected_loads(system, law_units, laws, corr, hu_lin, p0_lin)
                    P = P + (p0 - p_old)
                    break
                dc_prev = scratch.dc_pass
            else:
                return law_failed(h, system, step)
            passes = _pass + 1
            z1 = solver.solve(rhs_hist + rows.transpose(P, lay.n))
            Bz = np.stack([rows.apply(z1, k) for k in range(3)])
            P = p0 + Gc @ Bz.ravel()
            r_tot, rd_tot, _, u1 = _rail_and_vehicles(system, Bz, r0, rd0, ra0, hu, c0, c1)
            ud1, ua1 = nm.update(u1, u, ud, ua)
            changed = False
            for unit in contact_units:
                changed |= update_contacts(unit, u1, ud1, r_tot, rd_tot, system)
            if not changed:
                break
        else:
            h.status, h.message = "failed", (
                f"contact set did not settle at step {step} (t = {system.time[step]:.4f} s)")
            return h
        zd1, za1 = nm.update(z1, z, zd, za)
        z, zd, za, u, ud, ua = z1, zd1, za1, u1, ud1, ua1
        h.q[step], h.qd[step], h.qa[step] = z[nt:], zd[nt:], za[nt:]
        h.u[step], h.ua[step] = u, ua
        h.P[step] = P
        h.iterations[step] = passes  # (linear solves of the step: law passes)
        for unit in contact_units:
            record_contacts(h, step, unit, u, ud, r_tot, rd_tot)
        if h.rail is not None:
            h.rail[step] = r_tot
        h.steps_done = step + 1
        if (step % 100 == 0 or step == n - 1) and stop_if_bad(system, h, max(1, step - 99),
                                                              step + 1, scales):
            return h  # NaN or exploded: stopped at the first bad step
        if progress is not None:
            progress(step)
    h.status = "finished"
    return h


def _rail_and_vehicles(system, Bz, r0, rd0, ra0, hu, c0, c1):
    """The rail motion under the inputs (r, r', r'') from the rows B z (3, w) and the
    vehicles' free DOFs u1 from their histories ``hu`` (eq. 1 of :mod:`vbi3d.solve.system`)."""
    vx = system.input_vx
    Tz, T1z, T2z = Bz
    r = Tz + r0
    rd = c1 * Tz + vx * T1z + rd0
    ra = c0 * Tz + 2.0 * c1 * vx * T1z + vx**2 * T2z + ra0
    u1 = np.empty(system.n_dofs)
    for k, unit in enumerate(system.units):
        i = unit.inputs
        Sr, Sv, Sa = unit.S
        u1[unit.dofs] = hu[k] + Sr @ r[i] + Sv @ rd[i] + Sa @ ra[i]
    return r, rd, ra, u1
