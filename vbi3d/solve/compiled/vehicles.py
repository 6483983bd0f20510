"""The vehicles' step: their history terms before the wheel-rail loop and their new DOFs
after it (docs/kernel.md, "Units and their step matrices", "Lanes").

Symbols of docs/theory.md, (5.1)-(5.2):

* :func:`_unit_histories` (and :func:`_lane_histories` for many identical units side by
  side): h = K_hat^-1 (g_f + M_ff m_f + C_ff c_f) + u_const, and through
  :func:`_history_forces` P_h = g_r + M_rf m_f + C_rf c_f - B h;
* :func:`_vehicle_update` (:func:`_lane_update`): u_f = h + S_r r + S_v r' + S_a r''.
"""

from __future__ import annotations

import numpy as np

from vbi3d.solve.compiled.jit import _njit
from vbi3d.solve.compiled.rails import _rail_state


@_njit
def _unit_histories(u_tab, u_lane, u_n, u_nr, u_off, r_off, Uc, KMC, Gr, ph_nnz, ph_col,
                    ph_val, vm, vc, z, hu, Ph):
    """The step's history terms of every unit: hu = K_hat^-1 (g + M vm + C vc) + u_const, as
    one dense product [K_hat^-1 M  K_hat^-1 C] [vm, vc] + (K_hat^-1 g + u_const), and Ph
    (:func:`_history_forces`; z holds the unit's [vm, vc]).

    (M and C as sparse rows before the dense K_hat^-1 took more time than the zeros of the
    products folded into one: short gathered sums are several times dearer per term.)"""
    nmax = KMC.shape[1]
    for e in range(u_tab.shape[0]):
        if u_lane[e] >= 0:  # (see _lane_histories)
            continue
        t, n, nr, o, orr = u_tab[e], u_n[e], u_nr[e], u_off[e], r_off[e]
        for a in range(n):
            z[a] = vm[o + a]
            z[nmax + a] = vc[o + a]
        Ke = KMC[t]
        for a in range(n):
            acc = Uc[t, a]
            # over the padded width (multiples of 16, zero columns): the vectorised loop
            # covers it all, no scalar remainder (z's padding is zero)
            for b in range(2 * nmax):
                acc += Ke[a, b] * z[b]
            hu[o + a] = acc
        _history_forces(t, nr, 2 * nmax, Gr, ph_nnz, ph_col, ph_val, z, 0, 1, hu, o, Ph, orr)


@_njit(inline="always")
def _history_forces(t, nr, nvc, Gr, ph_nnz, ph_col, ph_val, z, zo, zs, hu, o, Ph, orr):
    """Ph = g_r + M_rf vm + C_rf vc - B hu of one unit of table entry t: sparse rows over its
    [vm, vc, hu] (columns c below nvc = 2 nmax: its [vm, vc] padded, z[zo + c zs]; the others
    its hu, from hu[o]), into Ph from Ph[orr].  (Offsets, not views: see loop._kernel's note on
    reference counts.)"""
    for a in range(nr):
        acc = Gr[t, a]
        for k in range(ph_nnz[t, a]):
            c = ph_col[t, a, k]
            acc += ph_val[t, a, k] * (z[zo + c * zs] if c < nvc else hu[o + c - nvc])
        Ph[orr + a] = acc


@_njit
def _vehicle_update(u_tab, u_lane, u_n, u_off, r_off, x_n, x_idx, Sx, hu, rall, xb, u1):
    """The vehicles' new free DOFs u = h + S_r r + S_v r' + S_a r'' (eq. 1), as S_x x over the
    unit's rail state x (see :func:`_rail_forces`)."""
    for e in range(u_tab.shape[0]):
        if u_lane[e] >= 0:  # (see _lane_update)
            continue
        t, n, o, orr = u_tab[e], u_n[e], u_off[e], r_off[e]
        _rail_state(rall, x_idx[t], x_n[t], orr, xb)
        Se = Sx[t]
        for a in range(n):
            acc = 0.0
            for b in range(xb.shape[0]):
                acc += Se[a, b] * xb[b]
            u1[o + a] = hu[o + a] + acc


@_njit
def _lane_histories(g_tab, g_start, g_units, u_n, u_nr, u_off, r_off, Uc, KMC, Gr, ph_nnz,
                    ph_col, ph_val, vm, vc, zbuf, hbuf, hu, Ph):
    """:func:`_unit_histories` for the units that share a table entry with many others, side
    by side ("lanes"): group g is entry g_tab[g] with the units g_units[g_start[g]:
    g_start[g + 1]], and its dense products are one matrix product (BLAS) over them, which
    costs less than one small product per unit (perf_ref's 20 cars: 3.6 against 5.1 us).
    zbuf, hbuf: scratch for the groups' [vm, vc] and products, lane by lane."""
    nmax = KMC.shape[1]
    for g in range(g_tab.shape[0]):
        t, l0, nl = g_tab[g], g_start[g], g_start[g + 1] - g_start[g]
        Z = zbuf[2 * nmax * l0:2 * nmax * (l0 + nl)].reshape(2 * nmax, nl)
        HU = hbuf[nmax * l0:nmax * (l0 + nl)].reshape(nmax, nl)
        for j in range(nl):
            e = g_units[l0 + j]
            o = u_off[e]
            for a in range(u_n[e]):
                Z[a, j] = vm[o + a]
                Z[nmax + a, j] = vc[o + a]
        np.dot(KMC[t], Z, HU)  # (Z's padding rows stay zero)
        for j in range(nl):
            e = g_units[l0 + j]
            o, orr, n, nr = u_off[e], r_off[e], u_n[e], u_nr[e]
            for a in range(n):
                hu[o + a] = HU[a, j] + Uc[t, a]
            _history_forces(t, nr, 2 * nmax, Gr, ph_nnz, ph_col, ph_val, zbuf, 2 * nmax * l0 + j,
                            nl, hu, o, Ph, orr)


@_njit
def _lane_update(g_tab, g_start, g_units, u_n, u_off, r_off, x_n, x_idx, Sx, hu, rall, xbuf,
                 ubuf, u1):
    """:func:`_vehicle_update` for the lane groups (see :func:`_lane_histories`)."""
    nmax, xw = Sx.shape[1], Sx.shape[2]
    for g in range(g_tab.shape[0]):
        t, l0, nl = g_tab[g], g_start[g], g_start[g + 1] - g_start[g]
        X = xbuf[xw * l0:xw * (l0 + nl)].reshape(xw, nl)
        U1 = ubuf[nmax * l0:nmax * (l0 + nl)].reshape(nmax, nl)
        ix = x_idx[t]
        for j in range(nl):
            orr = r_off[g_units[l0 + j]]
            for b in range(x_n[t]):
                X[b, j] = rall[ix[b] + orr]
        np.dot(Sx[t], X, U1)
        for j in range(nl):
            e = g_units[l0 + j]
            o = u_off[e]
            for a in range(u_n[e]):
                u1[o + a] = hu[o + a] + U1[a, j]

