"""The compiled step loop on track structures (numba): the algorithm of :mod:`track_loop`.

:mod:`vbi3d.solve.track_loop` is the readable statement; this module is its fast twin over
packed arrays of the layout, and the tests hold the two to the same answers.  The step is the
same linear solve (the wheels' forces by the Woodbury identity, A by its Schur complement on
the modes, eqs. of :mod:`vbi3d.solve.track_solver`); what makes it cheap:

* **two banded solves per step, not four**: with y' = A_tt^-1 b_t of the step's history and
  f the wheels' forces, the modes come from the small algebra alone,

      q = S^-1 (b_q - A_qt y') - S^-1 U_T^T f,

  and only the final track state needs a second banded solve,
  u_t = A_tt^-1 (b_t + T_t^T f - A_tq q); the history's rows under the wheels are
  B_t y' - U S^-1 (b_q - A_qt y'), so y = A^-1 b is never formed;
* **the rail's receptance from a band of A_tt^-1** (in the banded factor's order, as wide as
  the distance where A_tt^-1 has decayed below 1e-11 of its value at the load), computed
  once by the recurrence of the inverse of a banded Cholesky factor (Z = U^-1 U^-T, row by
  row from the last): a pair of wheels on one rail costs a 4 x 4 block, with no patch to
  find or factorise in the loop;
* **the modes a wheel sees**: the rows of W = A_tt^-1 A_tq under a rail element, and the
  deck's shapes on a segment, are non-zero on the modes of the spans within reach only (on a
  viaduct of simply supported spans, one span's); those lists are found once, and the
  wheels' modal rows, their products with S^-1 and the receptance's modal term run over them;
* the wheels' forces: a wheel's force reaches the rail 80 m away at 1e-9 of its own, 200 m
  away at 1e-20, so the receptance D = D_rail + U V and I - G D are banded along the train
  (V = S^-1 U_T^T, each mode's row cut at :data:`D_CUT` of its largest). D's modal term is
  kept as that product, never formed: G D = G D_rail + (G U) V, D f = D_rail f + U (V f);
  its rail term is written only for the pairs of inputs on one rail within reach. I - G D is
  LU-factorised once per step inside its band (:func:`band_lu`: n kl (kl + ku) against
  n^3/3; LAPACK's dense dgetrf where the band is more than half the matrix) and solved per
  law pass (the nonlinear contacts' passes of :mod:`track_loop`, each unit's Jacobian with
  its rails free from :mod:`vbi3d.solve.track_law`, computed once per step and unit);
* vehicles enter through their condensed step matrices as in :mod:`vbi3d.solve.kernel`; the
  loop returns to Python when a one-sided contact opens or closes (the unit is condensed
  again and the step redone; a wheel the nonlinear law lifts itself stays closed,
  :mod:`vbi3d.solve.contact_law` "Lifting") and at the end of a chunk (progress bar, Ctrl-C).

The banded solves' length is that of the modelled track (the stretch the wheels cover plus
margins), not the train's: with a short train on a long viaduct they dominate a step.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from vbi3d.solve.contact_law import (
    N_CORR,
    N_OBS,
    N_PAR,
    accept_law_change,
    contact_force,
    lifted_by_law,
    solve_unit,
)
from vbi3d.solve.kernel import _njit, numba
from vbi3d.solve.track_law import track_law
from vbi3d.solve.wheels import MAX_LAW_PASSES, MAX_NEWTON, law_tolerance, separated, wheel_laws

__all__ = ["pack_track", "run_track_compiled", "inverse_band", "AVAILABLE"]

FINISHED, CONTACT_CHANGED, LAW_FAILED, SINGULAR = 0, 1, 2, 3
LIFTED_BY_LAW = 2  # k_one of a contact the law lifts (contact_law, "Lifting"); 1: one-sided

W_CUT = 1e-14
"""Entries of W below this fraction of their mode's largest are taken as zero."""

ROUND_OFF = 1e-16
"""Entries of a unit's rail-input matrices (H, and its law's E and K) below this fraction of
their row's largest are taken as zero: below the round-off of the products that made them (a
wheelset's response to a rail input three bodies away, through the step's inertia), and the
loop skips zeros."""


def _rows_cut(A: np.ndarray) -> np.ndarray:
    """A copy of A (rows along its last axis) without the entries below ROUND_OFF of their
    row's largest."""
    A = np.array(A, dtype=float)
    big = np.abs(A).max(axis=-1, keepdims=True)
    A[np.abs(A) <= ROUND_OFF * big] = 0.0
    return A


# -- dense LU ------------------------------------------------------------------------------
# The wheels' forces solve (I - G D) c = r once per law pass with the same matrix: LAPACK's
# LU (dgetrf, through numba's own binding: cacheable, unlike a ctypes pointer) once per step,
# then two triangular solves per pass (w = 320: 0.9 ms against 1.2 ms for one np.linalg.solve
# and 3 ms for np.linalg.inv, one thread).
# The binding is numba's internal API: should a numba release move it, AVAILABLE is False and
# the track runs take the NumPy loop of track_loop.py (the same answers, slower).
_getrf, F_INT = None, np.int32
if numba is not None:
    try:
        from numba import types as _types
        from numba.np.linalg import F_INT_nbtype, F_INT_nptype, ensure_lapack

        ensure_lapack()
        _getrf = _types.ExternalFunction("numba_xxgetrf", _types.intc(
            _types.char, _types.intp, _types.intp, _types.CPointer(_types.float64),
            _types.intp, _types.CPointer(F_INT_nbtype)))
        F_INT = F_INT_nptype
    except (ImportError, AttributeError, TypeError):  # pragma: no cover - numba's internals
        _getrf = None
AVAILABLE = _getrf is not None
"""Whether the compiled track loop can run (numba and its LAPACK binding are there)."""


@_njit
def _lu_solve(A, piv, b):
    """b <- A^-1 b from dgetrf's factors of A (row-major, so LAPACK factorised A^T = P L U:
    A = U^T L^T P^T, U^T the lower triangle of A as stored, L^T the strict upper one, unit
    diagonal; piv 1-based, LAPACK's)."""
    n = A.shape[0]
    for r in range(n):
        s = b[r]
        for c in range(r):
            s -= A[r, c] * b[c]
        b[r] = s / A[r, r]
    for r in range(n - 1, -1, -1):
        s = b[r]
        for c in range(r + 1, n):
            s -= A[r, c] * b[c]
        b[r] = s
    for i in range(n - 1, -1, -1):
        p = piv[i] - 1
        if p != i:
            t = b[i]
            b[i] = b[p]
            b[p] = t


BANDED_BELOW = 0.5
"""I - G D is factorised within its band when kl + ku is below this share of its order (above,
LAPACK's dense LU is the faster); 0: always dense."""

D_CUT = 1e-14
"""Entries of a mode's row of V = S^-1 U_T^T (the receptance's modal term D = ... + U V) below
this fraction of the row's largest are taken as zero: a wheel's force reaches the rail 80 m
away at 1e-9 of its own and 200 m away at 1e-20, so I - G D is banded in the inputs' order
(along the train) and is factorised as such."""


@_njit
def band_lu(A, n, kl, ku, piv):
    """LU factors of A (n x n, dense storage) with kl sub- and ku superdiagonals, by Gaussian
    elimination with partial pivoting inside the band (the rows exchanged from column k on,
    the multipliers left where they were made, as LINPACK's dgbfa): U then has kl + ku
    superdiagonals, which must be zero in A on entry.  piv[k] the row exchanged with k.
    Returns False for a zero pivot.  Costs n kl (kl + ku) against n^3 / 3 for the dense LU."""
    for k in range(n):
        i1 = min(n - 1, k + kl)
        j1 = min(n - 1, k + kl + ku)
        p, big = k, abs(A[k, k])
        for i in range(k + 1, i1 + 1):
            if abs(A[i, k]) > big:
                p, big = i, abs(A[i, k])
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(k, j1 + 1):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, i1 + 1):
            f = A[i, k] * inv
            A[i, k] = f
            if f != 0.0:
                for j in range(k + 1, j1 + 1):
                    A[i, j] -= f * A[k, j]
    return True


@_njit
def band_lu_solve(A, n, kl, ku, piv, b):
    """b <- A^-1 b from :func:`band_lu`'s factors."""
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
        bk = b[k]
        if bk != 0.0:
            for i in range(k + 1, min(n - 1, k + kl) + 1):
                b[i] -= A[i, k] * bk
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, min(n - 1, i + kl + ku) + 1):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]


# -- banded algebra ------------------------------------------------------------------------
def sweep_rows(Ut):
    """The factor U of A_tt (``Ut`` as in :func:`inverse_band`) as the rows the two sweeps of
    :func:`_band_solve` read, side by side in one (n, 2 bw) array: LR[j, k] = U[j - bw + k, j]
    (the entries left of the diagonal in U^T's row j, zero before the first row) and
    LR[i, bw + k] = U[i, i + 1 + k] (U's row i right of the diagonal, zero past the last)."""
    n, bw1 = Ut.shape
    bw = bw1 - 1
    LR = np.zeros((n, 2 * bw))
    if not bw:
        return LR
    LR[:, :bw] = Ut[:, :bw]
    for j in range(min(bw, n)):
        LR[j, :bw - j] = 0.0  # (rows above the first: not part of U)
    for k in range(bw):  # U[i, i + 1 + k] = Ut[i + 1 + k, bw - 1 - k]
        LR[:n - 1 - k, bw + k] = Ut[1 + k:, bw - 1 - k]
    return LR


@_njit
def _band_solve(LR, inv_d, perm, blocks, b, x, wp):
    """x = A_tt^-1 b with A_tt[perm][:, perm] = U^T U, U upper banded, its rows as
    :func:`sweep_rows` lays them out; b in the factor's order (b[j] is the right-hand side of
    DOF perm[j]), x in the DOFs' order; wp: scratch of n + 2 bw, zero in its first and last bw.
    U is block diagonal: ``blocks`` (first row, order, copies) lists each distinct block, its
    copies following it with the same rows of U (StepSolver.blocks); the copies (the two
    rails of a track) are swept in pairs, side by side (1.5x faster than one after the
    other: a sweep waits on its own last row, and the pair shares the loads of U)."""
    bw = LR.shape[1] // 2
    for g in range(blocks.shape[0]):
        s0, nb, nc = blocks[g, 0], blocks[g, 1], blocks[g, 2]
        for r in range(0, nc - 1, 2):
            _sweeps(LR, inv_d, b, wp, bw, s0, nb, r * nb, (r + 1) * nb)
        if nc % 2:
            _sweep_one(LR, inv_d, b, wp, bw, s0, nb, (nc - 1) * nb)
    for j in range(LR.shape[0]):
        x[perm[j]] = wp[bw + j]


@_njit
def _sweep_one(LR, inv_d, b, wp, bw, s0, nb, o):
    """The two sweeps over the rows s0 + o ... s0 + o + nb - 1 with the rows s0 ... of U.
    Each row needs the row solved just before it: its older terms go in two accumulators
    while that row is being solved, and its term comes last (a row waits for one product,
    not for bw in series: 1.8x faster at bw = 7)."""
    for j in range(s0, s0 + nb):  # U^T y = b; y_j at wp[bw + j]
        jo = j + o
        a0 = b[jo]
        a1 = 0.0
        k = 0
        while k + 1 < bw - 1:
            a0 -= LR[j, k] * wp[jo + k]
            a1 -= LR[j, k + 1] * wp[jo + k + 1]
            k += 2
        if k < bw - 1:
            a0 -= LR[j, k] * wp[jo + k]
        if bw:
            a0 -= LR[j, bw - 1] * wp[jo + bw - 1]
        wp[bw + jo] = (a0 + a1) * inv_d[j]
    for i in range(s0 + nb - 1, s0 - 1, -1):  # U x = y
        io = i + o
        a0 = wp[bw + io]
        a1 = 0.0
        k = bw - 1
        while k - 1 > 0:
            a0 -= LR[i, bw + k] * wp[bw + io + 1 + k]
            a1 -= LR[i, bw + k - 1] * wp[bw + io + k]
            k -= 2
        if k > 0:
            a0 -= LR[i, bw + k] * wp[bw + io + 1 + k]
        if bw:
            a0 -= LR[i, bw] * wp[bw + io + 1]
        wp[bw + io] = (a0 + a1) * inv_d[i]


@_njit
def _sweeps(LR, inv_d, b, wp, bw, s0, nb, o, p):
    """The two sweeps over the rows s0 + o ... s0 + o + nb - 1 and s0 + p ... of two copies,
    with the rows s0 ... of U, side by side (as :func:`_sweep_one` for one)."""
    for j in range(s0, s0 + nb):  # U^T y = b; y_j at wp[bw + j]
        jo = j + o
        jp = j + p
        a0 = b[jo]
        a1 = 0.0
        c0 = b[jp]
        c1 = 0.0
        k = 0
        while k + 1 < bw - 1:
            l0 = LR[j, k]
            l1 = LR[j, k + 1]
            a0 -= l0 * wp[jo + k]
            a1 -= l1 * wp[jo + k + 1]
            c0 -= l0 * wp[jp + k]
            c1 -= l1 * wp[jp + k + 1]
            k += 2
        if k < bw - 1:
            a0 -= LR[j, k] * wp[jo + k]
            c0 -= LR[j, k] * wp[jp + k]
        if bw:
            a0 -= LR[j, bw - 1] * wp[jo + bw - 1]
            c0 -= LR[j, bw - 1] * wp[jp + bw - 1]
        wp[bw + jo] = (a0 + a1) * inv_d[j]
        wp[bw + jp] = (c0 + c1) * inv_d[j]
    for i in range(s0 + nb - 1, s0 - 1, -1):  # U x = y
        io = i + o
        ip = i + p
        a0 = wp[bw + io]
        a1 = 0.0
        c0 = wp[bw + ip]
        c1 = 0.0
        k = bw - 1
        while k - 1 > 0:
            l0 = LR[i, bw + k]
            l1 = LR[i, bw + k - 1]
            a0 -= l0 * wp[bw + io + 1 + k]
            a1 -= l1 * wp[bw + io + k]
            c0 -= l0 * wp[bw + ip + 1 + k]
            c1 -= l1 * wp[bw + ip + k]
            k -= 2
        if k > 0:
            a0 -= LR[i, bw + k] * wp[bw + io + 1 + k]
            c0 -= LR[i, bw + k] * wp[bw + ip + 1 + k]
        if bw:
            a0 -= LR[i, bw] * wp[bw + io + 1]
            c0 -= LR[i, bw] * wp[bw + ip + 1]
        wp[bw + io] = (a0 + a1) * inv_d[i]
        wp[bw + ip] = (c0 + c1) * inv_d[i]


@_njit
def inverse_band(Ut, width):
    """Z[i, k] = (A^-1)[i, i + k] for k <= width, in the factor's order (A = U^T U, U upper
    banded; Ut[j, k] = U[j - bw + k, j], column j of U with its diagonal last): from
    U Z = U^-T, row by row from the last,
    Z_ij = (delta_ij / U_ii - sum_{k=i+1}^{i+bw} U_ik Z_kj) / U_ii  (j >= i), the diagonal
    after the row's other entries (Z_ki = Z_ik)."""
    n, bw1 = Ut.shape
    bw = bw1 - 1
    Z = np.zeros((n, width + 1))
    for i in range(n - 1, -1, -1):
        d = Ut[i, bw]
        jmax = min(n - 1, i + width)
        for jj in range(i + 1, jmax + 2):  # the diagonal last: it needs the row's others
            j = jj if jj <= jmax else i
            s = 1.0 / d if j == i else 0.0
            kmax = min(n - 1, i + bw)
            for k in range(i + 1, kmax + 1):
                u = Ut[k, bw - k + i]
                if j >= k:
                    s -= u * Z[k, j - k]
                else:
                    s -= u * Z[j, k - j]
            Z[i, j - i] = s / d
    return Z


class TrackScratch(NamedTuple):
    """The track loop's working arrays, made for each call by :func:`track_scratch` (numba
    compiles each kind, shape and type of allocation the loop would make itself, with the
    messages of its checks).  Names and shapes as the loop reads them."""

    bm: np.ndarray
    bc: np.ndarray
    bm_p: np.ndarray
    bc_p: np.ndarray
    rhs: np.ndarray
    tmp: np.ndarray
    yp: np.ndarray
    wp: np.ndarray
    z1: np.ndarray
    g: np.ndarray
    yq: np.ndarray
    idx: np.ndarray
    vals: np.ndarray
    el: np.ndarray
    direct: np.ndarray
    n_act: np.ndarray
    act: np.ndarray
    U: np.ndarray
    D: np.ndarray
    V: np.ndarray
    v_lo: np.ndarray
    v_hi: np.ndarray
    used: np.ndarray
    union: np.ndarray
    By: np.ndarray
    Byp: np.ndarray
    rb: np.ndarray
    r0: np.ndarray
    rd0: np.ndarray
    ra0: np.ndarray
    p0: np.ndarray
    Gc: np.ndarray
    E: np.ndarray
    m_lo: np.ndarray
    m_hi: np.ndarray
    d_wlo: np.ndarray
    d_whi: np.ndarray
    ue_lo: np.ndarray
    ue_hi: np.ndarray
    near: np.ndarray
    umode: np.ndarray
    gu: np.ndarray
    vp: np.ndarray
    vf: np.ndarray
    rc: np.ndarray
    f: np.ndarray
    tq: np.ndarray
    Tz: np.ndarray
    P: np.ndarray
    r_t: np.ndarray
    rd_t: np.ndarray
    ra_t: np.ndarray
    vm: np.ndarray
    vc: np.ndarray
    hu: np.ndarray
    u1: np.ndarray
    ud1: np.ndarray
    ua1: np.ndarray
    tf: np.ndarray
    hul: np.ndarray
    piv: np.ndarray
    bpiv: np.ndarray
    p0l: np.ndarray
    jac_done: np.ndarray
    l_rl: np.ndarray
    l_rdl: np.ndarray
    l_u1: np.ndarray
    l_ud1: np.ndarray
    l_obs0: np.ndarray
    l_obs: np.ndarray
    l_dc: np.ndarray
    l_phi: np.ndarray
    l_R: np.ndarray
    l_Jphi: np.ndarray
    l_A: np.ndarray


def track_scratch(nt, m, w, nd, n_units, LR, Kinv, l_E, l_Jo) -> TrackScratch:
    """Fresh (zero) working arrays of :func:`_kernel`: nt track DOFs, m modes, w rail inputs,
    nd vehicle DOFs, n_units units; the other arguments as the loop's."""
    nz = nt + m
    bm = np.zeros(nz)
    bc = np.zeros(nz)
    bm_p = np.zeros(nz)
    bc_p = np.zeros(nz)
    rhs = np.zeros(nz)
    tmp = np.zeros(nz)
    yp = np.zeros(nt)
    wp = np.zeros(nt + LR.shape[1])  # (_band_solve's rows, between bw zeros on each side)
    z1 = np.zeros(nz)
    g = np.zeros(m)
    yq = np.zeros(m)
    idx = np.zeros((w, 4), dtype=np.int64)
    vals = np.zeros((3, w, 4))
    el = np.zeros(w, dtype=np.int64)
    direct = np.zeros((3, w, m))
    n_act = np.zeros(w, dtype=np.int64)
    act = np.zeros((w, m), dtype=np.int64)
    U = np.zeros((3, w, m))
    D = np.zeros((3 * w, w))
    V = np.zeros((m, w))
    v_lo = np.zeros(m, dtype=np.int64)
    v_hi = np.zeros(m, dtype=np.int64)
    used = np.zeros(m, dtype=np.int64)
    union = np.zeros(m, dtype=np.int64)
    By = np.zeros(3 * w)
    Byp = np.zeros(3 * w)
    rb = np.zeros(w)
    r0 = np.zeros(w)
    rd0 = np.zeros(w)
    ra0 = np.zeros(w)
    p0 = np.zeros(w)
    Gc = np.zeros((w, 3 * w))
    E = np.zeros((w, w))
    m_lo = np.zeros(w, dtype=np.int64)  # (the inputs each input's modes reach)
    m_hi = np.zeros(w, dtype=np.int64)
    d_wlo = np.full(3 * w, w, dtype=np.int64)  # (the columns of D's rows written: none)
    d_whi = np.full(3 * w, -1, dtype=np.int64)
    ue_lo = np.zeros(n_units, dtype=np.int64)
    ue_hi = np.zeros(n_units, dtype=np.int64)
    near = np.zeros(n_units, dtype=np.int64)
    umode = np.zeros(m, dtype=np.int64)
    gu = np.zeros(m)
    vp = np.zeros(m)
    vf = np.zeros(m)
    rc = np.zeros(w)
    f = np.zeros(w)
    tq = np.zeros(m)
    Tz = np.zeros((3, w))
    P = np.zeros(w)
    r_t = np.zeros(w)
    rd_t = np.zeros(w)
    ra_t = np.zeros(w)
    vm = np.zeros(nd)
    vc = np.zeros(nd)
    hu = np.zeros(nd)
    u1 = np.zeros(nd)
    ud1 = np.zeros(nd)
    ua1 = np.zeros(nd)
    nfm = Kinv.shape[1]
    tf = np.zeros(nfm)
    # the nonlinear contacts (track_law): linear step's loads and scratch of the law
    hul = np.zeros(nd)
    piv = np.zeros(w, dtype=F_INT)
    bpiv = np.zeros(w, dtype=np.int64)
    p0l = np.zeros(w)
    jac_done = np.zeros(n_units, dtype=np.int64)
    nrm = l_E.shape[1]
    ncm = l_E.shape[2]
    nom = l_Jo.shape[1]
    l_rl, l_rdl = np.zeros(nrm), np.zeros(nrm)
    l_u1, l_ud1 = np.zeros(nfm), np.zeros(nfm)
    l_obs0, l_obs = np.zeros(nom), np.zeros(nom)
    l_dc, l_phi, l_R = np.zeros(ncm), np.zeros(ncm), np.zeros(ncm)
    l_Jphi = np.zeros((ncm, N_OBS))
    l_A = np.zeros((ncm, ncm))
    return TrackScratch(
        bm, bc, bm_p, bc_p, rhs, tmp, yp, wp, z1, g, yq, idx, vals, el, direct, n_act, act, U, D, V, v_lo,
        v_hi, used, union, By, Byp, rb, r0, rd0, ra0, p0, Gc, E, m_lo, m_hi, d_wlo, d_whi, ue_lo,
        ue_hi, near, umode, gu, vp, vf, rc, f, tq, Tz, P, r_t, rd_t, ra_t, vm, vc,
        hu, u1, ud1, ua1, tf, hul, piv, bpiv, p0l, jac_done, l_rl, l_rdl, l_u1, l_ud1, l_obs0,
        l_obs, l_dc, l_phi, l_R, l_Jphi, l_A)


# -- the step loop -----------------------------------------------------------------------
@_njit
def _hermite(xi, le, phi, out, sign):
    """The rows (3, 4) of displacement, slope and curvature at xi, times sign: Hermite's for an
    Euler-Bernoulli rail (phi = 0), the interdependent interpolation of a Timoshenko element
    of shear parameter phi (vbi3d.track.beam.hermite)."""
    x2 = xi * xi
    x3 = x2 * xi
    h = 0.5 * phi
    s = sign / (1.0 + phi)
    out[0, 0] = s * (1 - 3 * x2 + 2 * x3 + phi * (1 - xi))
    out[0, 1] = s * le * (xi - 2 * x2 + x3 + h * (xi - x2))
    out[0, 2] = s * (3 * x2 - 2 * x3 + phi * xi)
    out[0, 3] = s * le * (-x2 + x3 - h * (xi - x2))
    out[1, 0] = s * (-6 * xi + 6 * x2 - phi) / le
    out[1, 1] = s * (1 - 4 * xi + 3 * x2 + h * (1 - 2 * xi))
    out[1, 2] = s * (6 * xi - 6 * x2 + phi) / le
    out[1, 3] = s * (-2 * xi + 3 * x2 - h * (1 - 2 * xi))
    out[2, 0] = s * (-6 + 12 * xi) / le**2
    out[2, 1] = s * (-4 + 6 * xi - phi) / le
    out[2, 2] = s * (6 - 12 * xi) / le**2
    out[2, 3] = s * (-2 + 6 * xi + phi) / le


@_njit
def _rows(x, in_line, in_sign, in_cls, l_off, l_nn, l_x0, l_le, l_shear, e_ptr,
          c_x0, c_len, c_nseg, c_coef, s_ptr, s_act, idx, vals, el, direct, n_act, act):
    """Each input's rail element, its Hermite rows (track inputs) or its shape rows on the
    modes (inputs without a rail line), and the modes its rows reach."""
    w = len(x)
    for i in range(w):
        g = in_line[i]
        if g >= 0:
            t = (x[i] - l_x0[g]) / l_le[g]
            e = int(np.floor(t))
            e = min(max(e, 0), l_nn[g] - 2)
            el[i] = e
            _hermite(t - e, l_le[g], l_shear[g], vals[:, i, :], in_sign[i])
            for k in range(4):
                idx[i, k] = l_off[g] + 2 * e + k
            q = e_ptr[g] + e
            na = s_ptr[q + 1] - s_ptr[q]
            n_act[i] = na
            for a in range(na):
                act[i, a] = s_act[s_ptr[q] + a]
        else:
            el[i] = -1
            c = in_cls[i]
            ns = c_nseg[c]
            # the last segment with x0 <= x (searchsorted right - 1)
            lo, hi = 0, ns - 1
            while lo < hi:
                mid = (lo + hi + 1) // 2
                if c_x0[c, mid] <= x[i]:
                    lo = mid
                else:
                    hi = mid - 1
            s = lo
            L = c_len[c, s]
            xi = (x[i] - c_x0[c, s]) / L
            if xi < -1e-12 or xi > 1.0 + 1e-12:
                n_act[i] = 0
                continue
            xi = min(max(xi, 0.0), 1.0)
            q = e_ptr[len(l_off)] + c * c_x0.shape[1] + s  # (segment lists after the elements')
            na = s_ptr[q + 1] - s_ptr[q]
            n_act[i] = na
            for a in range(na):
                mode = s_act[s_ptr[q] + a]
                act[i, a] = mode
                c0, c1, c2, c3 = (c_coef[c, s, mode, 0], c_coef[c, s, mode, 1],
                                  c_coef[c, s, mode, 2], c_coef[c, s, mode, 3])
                direct[0, i, mode] = c0 + xi * (c1 + xi * (c2 + xi * c3))
                direct[1, i, mode] = (c1 + xi * (2.0 * c2 + 3.0 * xi * c3)) / L
                direct[2, i, mode] = (2.0 * c2 + 6.0 * xi * c3) / (L * L)


@_njit
def _apply_rows(z, nt, in_line, idx, vals, direct, n_act, act, out, d):
    """Row set d of every input times z (out: (w,))."""
    w = idx.shape[0]
    for i in range(w):
        s = 0.0
        if in_line[i] >= 0:
            for k in range(4):
                s += vals[d, i, k] * z[idx[i, k]]
        else:
            for a in range(n_act[i]):
                mode = act[i, a]
                s += direct[d, i, mode] * z[nt + mode]
        out[i] = s


@_njit
def _zget(Zb, ip, p, q):
    a, b = ip[p], ip[q]
    if a > b:
        a, b = b, a
    if b - a >= Zb.shape[1]:
        return 0.0
    return Zb[a, b - a]


@_njit
def _add_modes(i, n_act, act, used, out, n):
    """Input i's modes not yet marked in ``used`` appended to out[n:] and marked; returns the
    new count (the caller clears the marks of out[:count] when its list is done)."""
    for a in range(n_act[i]):
        mode = act[i, a]
        if used[mode] == 0:
            used[mode] = 1
            out[n] = mode
            n += 1
    return n


@_njit
def _modal_product(V, v_lo, v_hi, union, nu, f, out):
    """out[mode] = V[mode] f over each mode in use, within its reach."""
    for a in range(nu):
        mode = union[a]
        s = 0.0
        for j in range(v_lo[mode], v_hi[mode] + 1):
            s += V[mode, j] * f[j]
        out[mode] = s


@_njit
def _law_state(e, w, c0, c1, c4, c5, nf, nr, o, u_in, By, D, d_lo, d_hi, U, n_act, act, vf, f,
               r0, rd0, ra0, in_vx, hu, Sx, u, ud, ua, oc, ou, ov, no, rl, rdl, u1, ud1, obs):
    """A unit's wheel observations at the step's forces f: its rail motion B z = B y + D f
    (D's rail term over its rows' columns d_lo..d_hi, its modal term U (V f), vf = V f),
    its free DOFs (eq. 1 of system.py) and O_u [u, r] + O_v [u', r'] (sparse rows: columns
    oc[e] of [free, rail], weights ou[e], ov[e])."""
    for a in range(nf):
        u1[a] = hu[o + a]
    for b in range(nr):
        ib = u_in[e, b]
        t0 = By[ib]
        t1 = By[w + ib]
        t2 = By[2 * w + ib]
        j0 = min(d_lo[ib], d_lo[w + ib], d_lo[2 * w + ib])
        j1 = max(d_hi[ib], d_hi[w + ib], d_hi[2 * w + ib])
        for j in range(j0, j1 + 1):  # (D's rows within their extents)
            fj = f[j]
            t0 += D[ib, j] * fj
            t1 += D[w + ib, j] * fj
            t2 += D[2 * w + ib, j] * fj
        for a in range(n_act[ib]):
            mode = act[ib, a]
            t0 += U[0, ib, mode] * vf[mode]
            t1 += U[1, ib, mode] * vf[mode]
            t2 += U[2, ib, mode] * vf[mode]
        v = in_vx[ib]
        rl[b] = t0 + r0[ib]
        rdl[b] = c1 * t0 + v * t1 + rd0[ib]
        ra = c0 * t0 + 2.0 * c1 * v * t1 + v * v * t2 + ra0[ib]
        for a in range(nf):
            u1[a] += Sx[0, e, a, b] * rl[b] + Sx[1, e, a, b] * rdl[b] + Sx[2, e, a, b] * ra
    for a in range(nf):
        ud1[a] = c1 * (u1[a] - u[o + a]) - c4 * ud[o + a] - c5 * ua[o + a]
    for k in range(no):
        s = 0.0
        for a in range(oc.shape[2]):
            col = oc[e, k, a]
            if col < nf:
                s += ou[e, k, a] * u1[col] + ov[e, k, a] * ud1[col]
            else:
                s += ou[e, k, a] * rl[col - nf] + ov[e, k, a] * rdl[col - nf]
        obs[k] = s


@_njit
def _solve_columns(A, B):
    """B <- A^-1 B by Gaussian elimination with partial pivoting, A overwritten: a unit's
    system over its rail inputs (a few tens), where numba's np.linalg.solve would add about
    5 s to the loop's compile time for its checks and messages."""
    n, m = A.shape[0], B.shape[1]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        if p != k:
            for j in range(k, n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
            for j in range(m):
                t = B[k, j]
                B[k, j] = B[p, j]
                B[p, j] = t
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                for j in range(m):
                    B[i, j] -= f * B[k, j]
    for k in range(n - 1, -1, -1):
        for i in range(k + 1, n):
            a = A[k, i]
            if a != 0.0:
                for j in range(m):
                    B[k, j] -= a * B[i, j]
        inv = 1.0 / A[k, k]
        for j in range(m):
            B[k, j] *= inv


@_njit
def _law_jacobian(e, w, nr, no, nc, u_in, D, U, n_act, act, V, Gc, l_E, l_Jo, l_K, l_Jt):
    """l_Jt[e] = Jo + K D_II (I - G_II D_II)^-1 E: the observations' response to the unit's
    corrections with its rails free (track_law.track_jacobian); D_II = D_rail + U V between
    the unit's inputs."""
    Dl = np.empty((3 * nr, nr))
    for d in range(3):
        for a in range(nr):
            ia = u_in[e, a]
            for b in range(nr):
                Dl[d * nr + a, b] = D[d * w + ia, u_in[e, b]]
            for q in range(n_act[ia]):  # (along V's rows: a unit's inputs are neighbours)
                mode = act[ia, q]
                u_m = U[d, ia, mode]
                if u_m != 0.0:
                    for b in range(nr):
                        Dl[d * nr + a, b] += u_m * V[mode, u_in[e, b]]
    Ml = np.zeros((nr, nr))
    for a in range(nr):
        ia = u_in[e, a]
        Ml[a, a] = 1.0
        for d in range(3):
            for k in range(nr):
                gk = Gc[ia, d * w + u_in[e, k]]
                if gk != 0.0:
                    for b in range(nr):
                        Ml[a, b] -= gk * Dl[d * nr + k, b]
    X = np.empty((nr, nc))
    for a in range(nr):
        for b in range(nc):
            X[a, b] = l_E[e, a, b]
    _solve_columns(Ml, X)
    # Jo + (K D_II) X, the products row by row (inner loops contiguous, zeros skipped)
    KD = np.zeros(nr)
    for k in range(no):
        for a in range(nr):
            KD[a] = 0.0
        for q in range(3 * nr):
            kq = l_K[e, k, q]
            if kq != 0.0:
                for a in range(nr):
                    KD[a] += kq * Dl[q, a]
        for b in range(nc):
            l_Jt[e, k, b] = l_Jo[e, k, b]
        for a in range(nr):
            ka = KD[a]
            if ka != 0.0:
                for b in range(nc):
                    l_Jt[e, k, b] += ka * X[a, b]


@_njit
def _corrected_loads(n_units, nd, w, l_nw, u_dof, u_nf, u_nr, u_in, l_D, l_E, LC, hul, p0l,
                     hu, p0):
    """hu = hul + D c, p0 = p0l + E c: the vehicles' histories and the rail forces of the
    linear step with the nonlinear contacts' corrections c = LC as loads."""
    for k in range(nd):
        hu[k] = hul[k]
    for i in range(w):
        p0[i] = p0l[i]
    for e in range(n_units):
        nc = N_CORR * l_nw[e]
        if nc:
            o = u_dof[e]
            for a in range(u_nf[e]):
                s = 0.0
                for b in range(nc):
                    s += l_D[e, a, b] * LC[e, b]
                hu[o + a] += s
            for a in range(u_nr[e]):
                s = 0.0
                for b in range(nc):
                    s += l_E[e, a, b] * LC[e, b]
                p0[u_in[e, a]] += s


@_njit
def _kernel(start, stop, c, nt, m, mc_band, mc_ptr, mc_idx, mc_m, mc_c,
            LR, inv_d, perm, iperm, blocks, Zb, aq_ptr, aq_idx, aq_pidx, aq_val, Sinv, W,
            in_line, in_track, in_sign, in_cls, in_vx, reach, l_off, l_nn, l_x0, l_le, l_shear,
            e_ptr, s_ptr, s_act, c_x0, c_len, c_nseg, c_coef,
            x_all, r_irr, rd_irr, ra_irr,
            u_nf, u_nr, u_dof, u_in, Kinv, Mff, Cff, Mrf, Crf, Bm, Sx, Hx, g_f, g_r, u_const,
            k_unit, k_in, k_one, k_k, k_c, k_G, k_wf, k_wr, k_open, want_open,
            banded_below, has_law, tol, law_tol, l_nw, l_D, l_E, l_Jo, l_K, l_oc, l_ou, l_ov, l_par, l_tread,
            l_blk, l_nb, l_scale,
            LC, l_Jt,
            z, zd, za, u, ud, ua,
            hq, hqd, hqa, hu_out, hua, hP, hit, hlift, hgap, hrail, work):
    c0, c1, c2, c3, c4, c5 = c[0], c[1], c[2], c[3], c[4], c[5]
    nz = nt + m
    w = len(in_line)
    nd = len(u)
    n_units = len(u_nf)
    # the working arrays (track_scratch)
    (bm, bc, bm_p, bc_p, rhs, tmp, yp, wp, z1, g, yq, idx, vals, el, direct, n_act, act, U, D,
     V, v_lo, v_hi,
     used, union, By, Byp, rb, r0, rd0, ra0, p0, Gc, E, m_lo, m_hi, d_wlo, d_whi, ue_lo, ue_hi,
     near, umode, gu, vp, vf, rc, f, tq, Tz, P,
     r_t, rd_t, ra_t, vm, vc, hu, u1, ud1, ua1, tf, hul, piv, bpiv, p0l, jac_done, l_rl, l_rdl,
     l_u1, l_ud1, l_obs0, l_obs, l_dc, l_phi, l_R, l_Jphi, l_A) = work
    reach_max = 0  # (the farthest two inputs on one rail line interact, in elements)
    for li in range(len(reach)):
        reach_max = max(reach_max, reach[li])
    for step in range(start, stop):
        x = x_all[step]
        # -- rows of the inputs at their new positions
        for i in range(w):
            for a in range(n_act[i]):
                mode = act[i, a]
                for d in range(3):
                    direct[d, i, mode] = 0.0
                    U[d, i, mode] = 0.0
        _rows(x, in_line, in_sign, in_cls, l_off, l_nn, l_x0, l_le, l_shear, e_ptr, c_x0, c_len, c_nseg, c_coef, s_ptr, s_act, idx, vals, el, direct, n_act, act)
        # -- history: rhs = M bm + C bc; y' = A_tt^-1 rhs_t; the modes of y = A^-1 rhs
        # In the factor's order (the track DOFs as perm orders them, then the modes) M_tt and
        # C_tt are symmetric bands: their upper diagonals are swept along the track, each a
        # contiguous (vectorised) loop; the modes' rows are a CSR, whose entries on the track
        # are also the track rows' coupling to the modes (M_z and C_z are symmetric)
        for j in range(nt):
            k = perm[j]
            bm_p[j] = c0 * z[k] + c2 * zd[k] + c3 * za[k]
            bc_p[j] = c1 * z[k] + c4 * zd[k] + c5 * za[k]
        for k in range(nt, nz):
            bm_p[k] = c0 * z[k] + c2 * zd[k] + c3 * za[k]
            bc_p[k] = c1 * z[k] + c4 * zd[k] + c5 * za[k]
        mb, cb = mc_band[0, 0], mc_band[1, 0]
        for j in range(nt):
            rhs[j] = mb[j] * bm_p[j] + cb[j] * bc_p[j]
        for o in range(1, mc_band.shape[1]):
            mb, cb = mc_band[0, o], mc_band[1, o]
            for j in range(nt - o):
                rhs[j] += mb[j] * bm_p[j + o] + cb[j] * bc_p[j + o]
            for j in range(nt - o):
                rhs[j + o] += mb[j] * bm_p[j] + cb[j] * bc_p[j]
        for j in range(m):
            k = nt + j
            bmk, bck = bm_p[k], bc_p[k]
            s = 0.0
            for p in range(mc_ptr[j], mc_ptr[j + 1]):
                col = mc_idx[p]
                s += mc_m[p] * bm_p[col] + mc_c[p] * bc_p[col]
                if col < nt:
                    rhs[col] += mc_m[p] * bmk + mc_c[p] * bck
            rhs[k] = s
        _band_solve(LR, inv_d, perm, blocks, rhs[:nt], yp, wp)
        for j in range(m):
            s = rhs[nt + j]
            for p in range(aq_ptr[j], aq_ptr[j + 1]):
                s -= aq_val[p] * yp[aq_idx[p]]
            g[j] = s
        for j in range(m):
            s = 0.0
            for k in range(m):
                s += Sinv[j, k] * g[k]
            yq[j] = s
        # -- U = B_t W - B_q on each input's modes
        nu = 0
        for i in range(w):
            nu = _add_modes(i, n_act, act, used, union, nu)
            for a in range(n_act[i]):
                mode = act[i, a]
                if in_line[i] >= 0:
                    for d in range(3):
                        s = 0.0
                        for k in range(4):
                            s += vals[d, i, k] * W[idx[i, k], mode]
                        U[d, i, mode] = s
                else:
                    for d in range(3):
                        U[d, i, mode] = -direct[d, i, mode]
        for a in range(nu):
            used[union[a]] = 0
        # -- the history's rows under the inputs: B y = B_t y' - U yq
        for d in range(3):
            for i in range(w):
                s = 0.0
                if in_line[i] >= 0:
                    for k in range(4):
                        s += vals[d, i, k] * yp[idx[i, k]]
                for a in range(n_act[i]):
                    mode = act[i, a]
                    s -= U[d, i, mode] * yq[mode]
                By[d * w + i] = s
        # -- the receptance D = B A^-1 T^T: rail band + modes
        for j in range(w):  # V = S^-1 U_T^T on the modes in use
            for a in range(nu):
                s = 0.0
                ma = union[a]
                for b in range(n_act[j]):
                    mb = act[j, b]
                    s += Sinv[ma, mb] * U[0, j, mb]
                V[ma, j] = s
        for a in range(nu):  # the inputs each mode's row of V reaches (D_CUT of its largest)
            ma = union[a]
            big = 0.0
            for j in range(w):
                big = max(big, abs(V[ma, j]))
            v_lo[ma], v_hi[ma] = w, -1
            for j in range(w):
                if abs(V[ma, j]) > D_CUT * big:
                    v_lo[ma] = min(v_lo[ma], j)
                    v_hi[ma] = j
        # D = D_rail + U V: its modal term is kept as the product (V = S^-1 U_T^T, each mode's
        # row cut at D_CUT of its largest); its rail term is written where it can be non-zero,
        # the inputs on the row's rail line within reach, found through their units
        for k in range(3 * w):
            for j in range(d_wlo[k], d_whi[k] + 1):
                D[k, j] = 0.0
        for e in range(n_units):  # the rail elements each unit's inputs are on
            lo, hi = 1 << 62, -(1 << 62)
            for b in range(u_nr[e]):
                ib = u_in[e, b]
                if in_line[ib] >= 0:
                    lo, hi = min(lo, el[ib]), max(hi, el[ib])
            ue_lo[e], ue_hi[e] = lo, hi
        for e in range(n_units):
            n_near = 0
            for e2 in range(n_units):
                if ue_lo[e2] <= ue_hi[e] + reach_max and ue_hi[e2] >= ue_lo[e] - reach_max:
                    near[n_near] = e2
                    n_near += 1
            for b0 in range(u_nr[e]):
                i = u_in[e, b0]
                lo, hi = w, -1
                for a in range(n_act[i]):
                    lo, hi = min(lo, v_lo[act[i, a]]), max(hi, v_hi[act[i, a]])
                m_lo[i], m_hi[i] = lo, hi
                li = in_line[i]
                wlo, whi = w, -1
                if li >= 0:  # the rail term: A_tt^-1 between the two inputs' DOFs
                    for tn in range(n_near):
                        e2 = near[tn]
                        for b2 in range(u_nr[e2]):
                            j = u_in[e2, b2]
                            if in_line[j] != li or abs(el[i] - el[j]) > reach[li]:
                                continue
                            t0 = t1 = t2 = t3 = 0.0  # (A_tt^-1 T_j^T at i's four DOFs)
                            for bb in range(4):
                                vb = vals[0, j, bb]
                                dof_j = idx[j, bb]
                                t0 += _zget(Zb, iperm, idx[i, 0], dof_j) * vb
                                t1 += _zget(Zb, iperm, idx[i, 1], dof_j) * vb
                                t2 += _zget(Zb, iperm, idx[i, 2], dof_j) * vb
                                t3 += _zget(Zb, iperm, idx[i, 3], dof_j) * vb
                            for d in range(3):
                                k = d * w + i
                                s = D[k, j]
                                if vals[d, i, 0] != 0.0:
                                    s += vals[d, i, 0] * t0
                                if vals[d, i, 1] != 0.0:
                                    s += vals[d, i, 1] * t1
                                if vals[d, i, 2] != 0.0:
                                    s += vals[d, i, 2] * t2
                                if vals[d, i, 3] != 0.0:
                                    s += vals[d, i, 3] * t3
                                D[k, j] = s
                            wlo, whi = min(wlo, j), max(whi, j)
                for d in range(3):
                    d_wlo[d * w + i], d_whi[d * w + i] = wlo, whi
        # -- rail motion offsets: r = T z + r0 (and rates, with the convective terms)
        for i in range(w):  # (bm, bc in the DOFs' order, where the rows read them)
            if in_line[i] >= 0:
                for k in range(4):
                    col = idx[i, k]
                    bm[col] = c0 * z[col] + c2 * zd[col] + c3 * za[col]
                    bc[col] = c1 * z[col] + c4 * zd[col] + c5 * za[col]
        for k in range(nt, nz):
            bm[k] = bm_p[k]
            bc[k] = bc_p[k]
        _apply_rows(bc, nt, in_line, idx, vals, direct, n_act, act, rb, np.int64(0))
        for i in range(w):
            r0[i] = r_irr[step, i]
            rd0[i] = -rb[i] + rd_irr[step, i]
        _apply_rows(bm, nt, in_line, idx, vals, direct, n_act, act, ra0, np.int64(0))
        _apply_rows(bc, nt, in_line, idx, vals, direct, n_act, act, rb, np.int64(1))
        for i in range(w):
            ra0[i] = -ra0[i] - 2.0 * in_vx[i] * rb[i] + ra_irr[step, i]
        # -- vehicles: history, p0 and G (P = p0 + Gc [T z; T' z; T'' z])
        for k in range(nd):
            vm[k] = c0 * u[k] + c2 * ud[k] + c3 * ua[k]
            vc[k] = c1 * u[k] + c4 * ud[k] + c5 * ua[k]
        for e in range(n_units):
            nf, nr, o = u_nf[e], u_nr[e], u_dof[e]
            for a in range(nf):
                s = g_f[e, a]
                for b in range(nf):
                    s += Mff[e, a, b] * vm[o + b] + Cff[e, a, b] * vc[o + b]
                tf[a] = s
            for a in range(nf):
                s = u_const[e, a]
                for b in range(nf):
                    s += Kinv[e, a, b] * tf[b]
                hu[o + a] = s
            for a in range(nr):
                ia = u_in[e, a]
                s = g_r[e, a]
                for b in range(nf):
                    s += (Mrf[e, a, b] * vm[o + b] + Crf[e, a, b] * vc[o + b]
                          - Bm[e, a, b] * hu[o + b])
                for b in range(nr):
                    ib = u_in[e, b]
                    s += Hx[0, e, a, b] * r0[ib] + Hx[1, e, a, b] * rd0[ib] + Hx[2, e, a, b] * ra0[ib]
                    v = in_vx[ib]
                    Gc[ia, ib] = Hx[0, e, a, b] + c1 * Hx[1, e, a, b] + c0 * Hx[2, e, a, b]
                    Gc[ia, w + ib] = (Hx[1, e, a, b] + 2.0 * c1 * Hx[2, e, a, b]) * v
                    Gc[ia, 2 * w + ib] = Hx[2, e, a, b] * v * v
                p0[ia] = s
        # -- (I - Gc D) c = Gc (B y + D p0): the matrix (fixed within the step), banded in the
        # inputs' order (D_CUT): each unit's rows reach the columns its inputs' rows of D reach
        kl, ku = np.int64(0), np.int64(0)  # (not literals: one signature of band_lu)
        for e in range(n_units):
            lo, hi = w, -1
            for b in range(u_nr[e]):
                ib = u_in[e, b]
                lo, hi = min(lo, ib, m_lo[ib]), max(hi, ib, m_hi[ib])
                for d in range(3):
                    lo, hi = min(lo, d_wlo[d * w + ib]), max(hi, d_whi[d * w + ib])
            for b in range(u_nr[e]):
                ib = u_in[e, b]
                kl, ku = max(kl, ib - lo), max(ku, hi - ib)
        banded = kl + ku < banded_below * w  # (else LAPACK's dense LU is the faster)
        for e in range(n_units):
            nr = u_nr[e]
            n_um = 0  # the modes of the unit's inputs
            for b in range(nr):
                n_um = _add_modes(u_in[e, b], n_act, act, used, umode, n_um)
            for a in range(n_um):
                used[umode[a]] = 0
            for a in range(nr):
                ia = u_in[e, a]
                j0, j1 = (max(0, ia - kl), min(w - 1, ia + kl + ku)) if banded else (0, w - 1)
                for j in range(j0, j1 + 1):
                    E[ia, j] = 0.0
                for um in range(n_um):
                    gu[um] = 0.0
                for b in range(nr):  # G_c D_rail row by row of D, where it is written
                    ib = u_in[e, b]
                    for d in range(3):
                        gd = Gc[ia, d * w + ib]
                        if gd == 0.0:
                            continue
                        k = d * w + ib
                        for j in range(d_wlo[k], d_whi[k] + 1):
                            E[ia, j] -= gd * D[k, j]
                        for um in range(n_um):
                            gu[um] += gd * U[d, ib, umode[um]]
                for um in range(n_um):  # (G_c U) V over each mode's reach
                    mode = umode[um]
                    gt = gu[um]
                    if gt != 0.0:
                        for j in range(v_lo[mode], v_hi[mode] + 1):
                            E[ia, j] -= gt * V[mode, j]
                E[ia, ia] += 1.0
        if banded:
            if not band_lu(E, w, kl, ku, bpiv):
                return SINGULAR, step
        elif _getrf(ord("d"), w, w, E.ctypes, w, piv.ctypes) != 0:
            return SINGULAR, step
        if has_law:
            for k in range(nd):
                hul[k] = hu[k]
            for i in range(w):
                p0l[i] = p0[i]
            for e in range(n_units):
                jac_done[e] = 0
        settled = False
        passes = 0
        dc_prev = 0.0  # the last pass's largest change of a correction / wheel load
        for _pass in range(MAX_LAW_PASSES):  # (one pass without nonlinear contacts)
            passes += 1
            if has_law:  # the corrections of the nonlinear contacts: loads of the linear step
                _corrected_loads(n_units, nd, w, l_nw, u_dof, u_nf, u_nr, u_in, l_D, l_E, LC,
                                 hul, p0l, hu, p0)
            _modal_product(V, v_lo, v_hi, union, nu, p0, vp)  # B y + D p0, then
            for d in range(3):                                # rc = Gc (B y + D p0)
                for i in range(w):
                    k = d * w + i
                    t = By[k]
                    for j in range(d_wlo[k], d_whi[k] + 1):
                        t += D[k, j] * p0[j]
                    for a in range(n_act[i]):
                        mode = act[i, a]
                        t += U[d, i, mode] * vp[mode]
                    Byp[k] = t
            for e in range(n_units):
                nr = u_nr[e]
                for a in range(nr):
                    ia = u_in[e, a]
                    s = 0.0
                    for b in range(nr):
                        ib = u_in[e, b]
                        for d in range(3):
                            s += Gc[ia, d * w + ib] * Byp[d * w + ib]
                    rc[ia] = s
            if banded:
                band_lu_solve(E, w, kl, ku, bpiv, rc)
            else:
                _lu_solve(E, piv, rc)
            for i in range(w):
                f[i] = p0[i] + rc[i]
            if not has_law:
                settled = True
                break
            # the nonlinear contacts: the residual of each unit's law at this state, and
            # Newton's corrections with its rails free (track_law); the step is solved again
            # until every residual is within the tolerance, or the track's and the deck's
            # answer to the last changes would be (accept_law_change)
            settled = True
            res_pass, dc_pass = 0.0, 0.0
            _modal_product(V, v_lo, v_hi, union, nu, f, vf)
            for e in range(n_units):
                nw = l_nw[e]
                if nw == 0:
                    continue
                _law_state(e, w, c0, c1, c4, c5, u_nf[e], u_nr[e], u_dof[e], u_in, By, D, d_wlo,
                           d_whi, U, n_act, act, vf, f, r0, rd0, ra0, in_vx, hu, Sx, u, ud, ua,
                           l_oc, l_ou, l_ov, N_OBS * nw, l_rl, l_rdl, l_u1, l_ud1, l_obs0)
                if jac_done[e] == 0:
                    _law_jacobian(e, w, u_nr[e], N_OBS * nw, N_CORR * nw, u_in, D, U, n_act, act,
                                  V, Gc, l_E, l_Jo, l_K, l_Jt)
                    jac_done[e] = 1
                tol_e = law_tol * l_scale[e]
                res0, its = solve_unit(nw, e, l_obs0, l_Jt, l_par, l_tread, l_blk, l_nb[e],
                                       LC[e], l_dc, tol_e, np.int64(MAX_NEWTON), l_obs, l_phi,
                                       l_Jphi, l_A, l_R)
                if its >= MAX_NEWTON:
                    return LAW_FAILED, step
                res_pass = max(res_pass, res0 / l_scale[e])
                if res0 > tol_e:
                    settled = False
                    big = 0.0
                    for a in range(N_CORR * nw):
                        LC[e, a] += l_dc[a]
                        big = max(big, abs(l_dc[a]))
                    dc_pass = max(dc_pass, big / l_scale[e])
            if settled:
                break
            if accept_law_change(res_pass, dc_pass, dc_prev, tol, law_tol):
                # the changes kept with the rails held: their loads on the vehicles and the
                # rail forces, f = p0 + rc with rc as solved (the track and the deck answer
                # them in the final solve below)
                _corrected_loads(n_units, nd, w, l_nw, u_dof, u_nf, u_nr, u_in, l_D, l_E, LC,
                                 hul, p0l, hu, p0)
                for i in range(w):
                    f[i] = p0[i] + rc[i]
                settled = True
                break
            dc_prev = dc_pass
        if not settled:
            return LAW_FAILED, step
        # -- the new state: modes, then the track by the second banded solve
        for a in range(nu):
            mode = union[a]
            s = 0.0
            for i in range(w):
                s += U[0, i, mode] * f[i]
            tq[a] = s
        for j in range(m):
            s = yq[j]
            for a in range(nu):
                s -= Sinv[j, union[a]] * tq[a]
            z1[nt + j] = s
        for k in range(nt):  # (in the factor's order, as rhs)
            tmp[k] = rhs[k]
        for i in range(w):
            if in_line[i] >= 0:
                for k in range(4):
                    tmp[iperm[idx[i, k]]] += vals[0, i, k] * f[i]
        for j in range(m):  # - A_tq q (A_tq = A_qt^T)
            qj = z1[nt + j]
            for p in range(aq_ptr[j], aq_ptr[j + 1]):
                tmp[aq_pidx[p]] -= aq_val[p] * qj
        _band_solve(LR, inv_d, perm, blocks, tmp[:nt], z1[:nt], wp)
        for d in range(3):
            _apply_rows(z1, nt, in_line, idx, vals, direct, n_act, act, Tz[d], d)
        for e in range(n_units):  # (a unit's Gc rows reach its own inputs only)
            for a in range(u_nr[e]):
                ia = u_in[e, a]
                s = p0[ia]
                for b in range(u_nr[e]):
                    ib = u_in[e, b]
                    for d in range(3):
                        s += Gc[ia, d * w + ib] * Tz[d, ib]
                P[ia] = s
        for i in range(w):
            v = in_vx[i]
            r_t[i] = Tz[0, i] + r0[i]
            rd_t[i] = c1 * Tz[0, i] + v * Tz[1, i] + rd0[i]
            ra_t[i] = c0 * Tz[0, i] + 2.0 * c1 * v * Tz[1, i] + v * v * Tz[2, i] + ra0[i]
        for e in range(n_units):
            nf, nr, o = u_nf[e], u_nr[e], u_dof[e]
            for a in range(nf):
                s = hu[o + a]
                for b in range(nr):
                    ib = u_in[e, b]
                    s += Sx[0, e, a, b] * r_t[ib] + Sx[1, e, a, b] * rd_t[ib] + Sx[2, e, a, b] * ra_t[ib]
                u1[o + a] = s
        for k in range(nd):
            du = u1[k] - u[k]
            ud1[k] = c1 * du - c4 * ud[k] - c5 * ua[k]
            ua1[k] = c0 * du - c2 * ud[k] - c3 * ua[k]
        # -- one-sided contacts: open in tension, close when penetrating (contact_set.update_contacts)
        changed = False
        for j in range(len(k_unit)):
            e = k_unit[j]
            o = u_dof[e]
            gap = 0.0
            vel = 0.0
            for a in range(u_nf[e]):
                gap += k_wf[j, a] * u1[o + a]
                vel += k_wf[j, a] * ud1[o + a]
            for b in range(u_nr[e]):
                ib = u_in[e, b]
                gap += k_wr[j, b] * r_t[ib]
                vel += k_wr[j, b] * rd_t[ib]
            hgap[step, k_in[j]] = gap
            want_open[j] = k_open[j]
            hlift[step, k_in[j]] = k_open[j] != 0
            if k_one[j] == LIFTED_BY_LAW:  # (its contact stays closed in the unit's matrices)
                hlift[step, k_in[j]] = lifted_by_law(gap, vel, k_k[j], k_c[j], k_G[j])
            elif k_one[j]:
                force = contact_force(gap, vel, k_k[j], k_c[j], k_G[j])  # (engine's rule)
                if k_open[j]:
                    if gap < 0.0 and force > 0.0:
                        want_open[j] = 0
                else:
                    if force < 0.0:
                        want_open[j] = 1
            if want_open[j] != k_open[j]:
                changed = True
        if changed:
            return CONTACT_CHANGED, step
        # -- commit
        for k in range(nz):
            dz = z1[k] - z[k]
            zd1k = c1 * dz - c4 * zd[k] - c5 * za[k]
            za[k] = c0 * dz - c2 * zd[k] - c3 * za[k]
            zd[k] = zd1k
            z[k] = z1[k]
        for k in range(nd):
            u[k], ud[k], ua[k] = u1[k], ud1[k], ua1[k]
            hu_out[step, k] = u1[k]
            hua[step, k] = ua1[k]
        for j in range(m):
            hq[step, j] = z[nt + j]
            hqd[step, j] = zd[nt + j]
            hqa[step, j] = za[nt + j]
        for i in range(w):
            hP[step, i] = P[i]
            hrail[step, i] = r_t[i]
        hit[step] = passes
    return FINISHED, stop


# -- packing ---------------------------------------------------------------------------
def _csr_arrays(A):
    A = A.tocsr()
    A.sort_indices()
    return (A.indptr.astype(np.int64), A.indices.astype(np.int64),
            np.ascontiguousarray(A.data, dtype=float))


def _history_matrices(M, C, perm):
    """M_z and C_z in the loop's order (the track DOFs as ``perm`` orders them, then the
    modes), both symmetric: (band, ptr, idx, M values, C values). ``band`` (2, bw + 1, nt)
    holds the upper diagonals of the track blocks M_tt and C_tt, band[:, o, j] = X[j, j + o];
    the CSR the modes' rows, on the union of M's and C's patterns: their coupling to the track
    (whose transpose is the track rows' coupling to the modes) and the modal block."""
    M, C = sp.csr_matrix(M), sp.csr_matrix(C)
    nt, nz = len(perm), M.shape[0]
    order = np.concatenate([perm, np.arange(nt, nz)]).astype(np.int64)
    M, C = M[order][:, order].tocsr(), C[order][:, order].tocsr()
    for X, name in ((M, "M"), (C, "C")):
        if X.nnz and abs(X - X.T).max() > 1e-12 * abs(X).max():
            raise ValueError(f"the track's {name} is not symmetric")  # (assembled so)
    upper = [sp.triu(X[:nt, :nt]).tocoo() for X in (M, C)]
    bw = max([int((u.col - u.row).max(initial=0)) for u in upper])
    band = np.zeros((2, bw + 1, nt))
    for k, u in enumerate(upper):
        band[k, u.col - u.row, u.row] = u.data
    Mq, Cq = M[nt:].tocsr(), C[nt:].tocsr()
    union = (abs(Mq) + abs(Cq)).tocsr()
    union.eliminate_zeros()
    union.sort_indices()
    rows = np.repeat(np.arange(nz - nt), np.diff(union.indptr))
    return (band, union.indptr.astype(np.int64), union.indices.astype(np.int64),
            np.ascontiguousarray(np.asarray(Mq[rows, union.indices]).ravel(), dtype=float),
            np.ascontiguousarray(np.asarray(Cq[rows, union.indices]).ravel(), dtype=float))


def _active_lists(lists):
    """CSR (ptr, idx) of a list of integer arrays."""
    ptr = np.zeros(len(lists) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(a) for a in lists])
    idx = np.concatenate([np.asarray(a, dtype=np.int64) for a in lists]) if lists else \
        np.zeros(0, dtype=np.int64)
    return ptr, idx


def pack_track(system, solver) -> dict:
    """The layout, the factorised step and the inputs as flat arrays for :func:`_kernel`."""
    lay = system.structure
    nt, m = lay.n_track, lay.n_modes
    arr = {"nt": nt, "m": m}
    if nt:
        ab = solver._chol  # upper form: ab[bw + i - j, j] = U[i, j]
        Ut = np.ascontiguousarray(ab.T)
        perm = solver._perm.astype(np.int64)
    else:
        Ut, perm = np.ones((0, 1)), np.zeros(0, dtype=np.int64)
    iperm = np.empty_like(perm)
    iperm[perm] = np.arange(len(perm))
    arr["mc"] = _history_matrices(lay.M, lay.C, perm)
    arr.update(LR=sweep_rows(Ut), inv_d=1.0 / Ut[:, -1] if nt else np.zeros(0), perm=perm,
               iperm=iperm, blocks=solver.blocks)
    aq_ptr, aq_idx, aq_val = _csr_arrays(sp.csr_matrix(solver.A_tq.T))
    arr["aq"] = (aq_ptr, aq_idx, iperm[aq_idx], aq_val)
    arr["Sinv"] = np.ascontiguousarray(scipy.linalg.lu_solve(solver.S, np.eye(m)))
    W = np.ascontiguousarray(solver.W) if nt else np.zeros((0, m))
    arr["W"] = W

    # the rail lines (global numbering over the tracks' models)
    l_off, l_nn, l_x0, l_le, l_shear, l_reach, line_id = [], [], [], [], [], [], {}
    for k, tm in enumerate(lay.models):
        if tm is None:
            continue
        for j, ld in enumerate(tm.lines):
            line_id[(k, j)] = len(l_off)
            l_off.append(lay.offsets[k] + ld.offset)
            l_nn.append(ld.n_nodes)
            l_x0.append(tm.grid_origin)
            l_le.append(tm.le)
            l_shear.append(ld.phi)
            l_reach.append(solver.reach[k])
    w = system.n_inputs
    in_line = np.array([line_id.get((int(system.input_track[i]), int(lay.input_line[i])), -1)
                        if lay.input_line[i] >= 0 else -1 for i in range(w)], dtype=np.int64)
    arr.update(in_line=in_line, l_off=np.array(l_off, dtype=np.int64),
               l_nn=np.array(l_nn, dtype=np.int64), l_x0=np.array(l_x0, dtype=float),
               l_le=np.array(l_le, dtype=float), l_shear=np.array(l_shear, dtype=float),
               reach=np.array(l_reach, dtype=np.int64))

    # the band of A_tt^-1 covering every pair of rail DOFs within reach on one line
    width = 0
    for g in range(len(l_off)):
        nodes = np.arange(l_nn[g])
        ip = np.stack([iperm[l_off[g] + 2 * nodes], iperm[l_off[g] + 2 * nodes + 1]])
        for s in range(l_reach[g] + 2):
            a, b = ip[:, : len(nodes) - s], ip[:, s:]
            for r in range(2):
                for q in range(2):
                    width = max(width, int(np.max(np.abs(a[r] - b[q]), initial=0)))
    arr["Zb"] = inverse_band(Ut, width) if nt else np.zeros((0, 1))

    # the modes each rail element's rows of W reach
    lists = []
    colmax = np.max(np.abs(W), axis=0) if nt else np.zeros(m)
    nz_W = np.abs(W) > W_CUT * np.maximum(colmax, 1e-300)
    for g in range(len(l_off)):
        rows_nz = nz_W[l_off[g]: l_off[g] + 2 * l_nn[g]].reshape(l_nn[g], 2, m).any(axis=1)
        elem = rows_nz[:-1] | rows_nz[1:]
        lists += [np.flatnonzero(r) for r in elem]
    e_ptr = np.zeros(len(l_off) + 1, dtype=np.int64)
    e_ptr[1:] = np.cumsum(np.array(l_nn, dtype=np.int64) - 1)

    # inputs without a rail line: their shape s_i (z|y + weight rx) on the deck's segments
    classes, in_cls = {}, np.zeros(w, dtype=np.int64)
    for i in np.flatnonzero(in_line < 0):
        key = (int(system.input_track[i]), bool(system.input_vertical[i]),
               float(system.input_weight[i]), float(system.input_sign[i]))
        in_cls[i] = classes.setdefault(key, len(classes))
    n_cls = max(len(classes), 1)
    nseg = max([len(system.tracks[k].line.line.x0) for k, *_ in classes] or [1])
    c_x0 = np.zeros((n_cls, nseg))
    c_len = np.ones((n_cls, nseg))
    c_nseg = np.ones(n_cls, dtype=np.int64)
    c_coef = np.zeros((n_cls, nseg, m, 4))
    seg_lists = [np.zeros(0, dtype=np.int64)] * (n_cls * nseg)
    for (k, vertical, weight, sign), cl in classes.items():
        line = system.tracks[k].line.line
        ns = len(line.x0)
        coef = sign * (line.coef["z" if vertical else "y"] + weight * line.coef["rx"])
        c_x0[cl, :ns], c_len[cl, :ns], c_nseg[cl] = line.x0, line.length, ns
        c_coef[cl, :ns] = np.transpose(coef, (1, 0, 2))
        for s in range(ns):
            seg_lists[cl * nseg + s] = np.flatnonzero(np.any(coef[:, s] != 0.0, axis=1))
    s_ptr, s_act = _active_lists(lists + seg_lists)
    arr.update(e_ptr=e_ptr, s_ptr=s_ptr, s_act=s_act, in_cls=in_cls, c_x0=c_x0, c_len=c_len,
               c_nseg=c_nseg, c_coef=c_coef)
    arr["in_sign"] = np.ascontiguousarray(system.input_sign, dtype=float)
    arr["in_vx"] = np.ascontiguousarray(system.input_vx, dtype=float)
    arr["in_track"] = np.ascontiguousarray(system.input_track, dtype=np.int64)
    arr.update(_units(system))
    return arr


def _units(system) -> dict:
    """The units' condensed step matrices, padded, and their contacts."""
    units = system.units
    nfm = max([u.model.n_dofs for u in units] + [1])
    nrm = max([u.model.n_rail for u in units] + [1])
    K = len(units)
    out = {"u_nf": np.zeros(K, dtype=np.int64), "u_nr": np.zeros(K, dtype=np.int64),
           "u_dof": np.zeros(K, dtype=np.int64), "u_in": np.zeros((K, nrm), dtype=np.int64)}
    for name, shape in (("Kinv", (K, nfm, nfm)), ("Mff", (K, nfm, nfm)), ("Cff", (K, nfm, nfm)),
                        ("Mrf", (K, nrm, nfm)), ("Crf", (K, nrm, nfm)), ("Bm", (K, nrm, nfm)),
                        ("Sx", (3, K, nfm, nrm)), ("Hx", (3, K, nrm, nrm)),
                        ("g_f", (K, nfm)), ("g_r", (K, nrm)), ("u_const", (K, nfm))):
        out[name] = np.zeros(shape)
    for e, unit in enumerate(units):
        _unit_into(out, e, unit)
    owned = np.sort(np.concatenate([u.inputs for u in units] + [np.zeros(0, dtype=int)]))
    if not np.array_equal(owned, np.arange(system.n_inputs)):  # (D's columns found by unit)
        raise ValueError("the compiled track loop needs every rail input in exactly one unit")
    contact = system.analysis.interaction == "vbi"
    rows = [(e, j, c) for e, unit in enumerate(units) if contact
            for j, c in enumerate(unit.model.contacts)]
    nc = len(rows)
    out.update(k_unit=np.zeros(nc, dtype=np.int64), k_in=np.zeros(nc, dtype=np.int64),
               k_one=np.zeros(nc, dtype=np.int64), k_k=np.zeros(nc), k_c=np.zeros(nc),
               k_G=np.zeros(nc),
               k_wf=np.zeros((nc, nfm)), k_wr=np.zeros((nc, nrm)),
               k_open=np.zeros(nc, dtype=np.int64), k_index=[(e, j) for e, j, _ in rows])
    for q, (e, j, c) in enumerate(rows):
        unit = units[e]
        nf = unit.model.n_dofs
        wv = np.asarray(c.w, dtype=float).ravel()
        out["k_unit"][q] = e
        out["k_in"][q] = unit.inputs[unit.model.contact_inputs[j]]
        out["k_one"][q] = LIFTED_BY_LAW if j in separated(unit.model) else int(c.one_sided)
        out["k_k"][q], out["k_c"][q], out["k_G"][q] = c.k, c.c, c.hertz_G
        out["k_wf"][q, :nf] = wv[:nf]
        out["k_wr"][q, :len(wv) - nf] = wv[nf:]
        out["k_open"][q] = int(j in unit.open_mask)
    out.update(_law_arrays(system, nfm, nrm))
    return out


def _law_arrays(system, nfm: int, nrm: int) -> dict:
    """The units' nonlinear contacts (:mod:`vbi3d.solve.track_law`), padded: wheels, D, E, Jo,
    K, the sparse observation rows (columns of [free, rail]), constants, treads, wheel groups
    (blocks), the residual's
    force scale, the corrections LC (from the static start) and room for the Jacobians."""
    units = system.units
    vbi = system.analysis.interaction == "vbi"
    laws = [wheel_laws(u.model) if vbi else None for u in units]
    nwm = max([lw.n_wheels for lw in laws if lw is not None] + [1])
    K, nc, no = len(units), N_CORR * nwm, N_OBS * nwm
    ow = max([lw.obs_width for lw in laws if lw is not None] + [1])
    out = {"has_law": any(lw is not None for lw in laws),
           "tol": float(system.analysis.tolerance), "law_tol": law_tolerance(system.analysis),
           "l_nw": np.zeros(K, dtype=np.int64), "l_D": np.zeros((K, nfm, nc)),
           "l_E": np.zeros((K, nrm, nc)), "l_Jo": np.zeros((K, no, nc)),
           "l_K": np.zeros((K, no, 3 * nrm)), "l_oc": np.zeros((K, no, ow), dtype=np.int64),
           "l_ou": np.zeros((K, no, ow)), "l_ov": np.zeros((K, no, ow)),
           "l_par": np.zeros((K, nwm, N_PAR)),
           "l_tread": np.zeros((K, nwm), dtype=np.bool_),
           "l_blk": np.zeros((K, nwm + 1), dtype=np.int64), "l_nb": np.zeros(K, dtype=np.int64),
           "l_scale": np.ones(K),
           "LC": np.zeros((K, nc)), "l_Jt": np.zeros((K, no, nc))}
    for e, (unit, lw) in enumerate(zip(units, laws, strict=True)):
        if lw is None:
            continue
        nw = lw.n_wheels
        out["l_nw"][e] = nw
        kw = lw.obs_width
        out["l_oc"][e, :N_OBS * nw, :kw] = lw.obs_cols
        out["l_ou"][e, :N_OBS * nw, :kw] = lw.obs_u
        out["l_ov"][e, :N_OBS * nw, :kw] = lw.obs_v
        out["l_par"][e, :nw] = lw.par
        out["l_scale"][e] = lw.scale
        c0 = np.asarray(getattr(unit, "_law_c0", np.zeros(0)), dtype=float).ravel()
        if len(c0) == N_CORR * nw:
            out["LC"][e, :len(c0)] = c0
        _law_into(out, e, unit, system)
    return out


def _law_into(out, e, unit, system) -> None:
    """A unit's law matrices of its current contact set into the packed arrays."""
    lw = track_law(unit, system.newmark, system.input_vx[unit.inputs])
    if lw is None:
        return
    laws, D, E, Jo, tread, K, blocks = lw
    n, nr, nw = unit.model.n_dofs, unit.model.n_rail, laws.n_wheels
    nc, no = N_CORR * nw, N_OBS * nw
    for name in ("l_D", "l_E", "l_Jo", "l_K"):
        out[name][e] = 0.0
    out["l_D"][e, :n, :nc] = D
    out["l_E"][e, :nr, :nc] = _rows_cut(E)
    out["l_Jo"][e, :no, :nc] = Jo
    out["l_K"][e, :no, :3 * nr] = _rows_cut(K)
    out["l_tread"][e] = False
    out["l_tread"][e, :nw] = tread
    out["l_nb"][e] = len(blocks) - 1
    out["l_blk"][e, :len(blocks)] = blocks


def _unit_into(out, e, unit) -> None:
    nf, nr = unit.model.n_dofs, unit.model.n_rail
    out["u_nf"][e], out["u_nr"][e] = nf, nr
    out["u_dof"][e] = unit.dofs[0] if nf else 0
    out["u_in"][e, :nr] = unit.inputs
    for name, attr in (("Kinv", "Kinv"), ("Mff", "Mff"), ("Cff", "Cff"), ("Mrf", "Mrf"),
                       ("Crf", "Crf"), ("Bm", "B")):
        a = np.asarray(getattr(unit, attr), dtype=float)
        out[name][e] = 0.0
        out[name][e, :a.shape[0], :a.shape[1]] = a
    for d in range(3):
        out["Sx"][d, e] = 0.0
        out["Hx"][d, e] = 0.0
        out["Sx"][d, e, :nf, :nr] = unit.S[d]
        out["Hx"][d, e, :nr, :nr] = _rows_cut(unit.H[d])
    for name in ("g_f", "g_r", "u_const"):
        a = np.asarray(getattr(unit, name), dtype=float).ravel()
        out[name][e] = 0.0
        out[name][e, :len(a)] = a


def run_track_compiled(system, h, z, progress=None, chunk: int = 500):
    """Fill ``h`` from step 1 on with the compiled loop, from the track state z at step 0
    (:func:`~vbi3d.solve.track_loop.static_start`). Returns ``h``."""
    from vbi3d.solve.contact_set import law_failed
    from vbi3d.solve.divergence import mode_scales, stop_if_bad
    from vbi3d.solve.system import condense
    from vbi3d.solve.track_solver import StepSolver

    lay = system.structure
    nm = system.newmark
    solver = StepSolver(lay, nm)
    arr = pack_track(system, solver)
    nt, m = arr["nt"], arr["m"]
    z = np.ascontiguousarray(z, dtype=float).copy()
    zd = np.zeros(lay.n)
    za = np.zeros(lay.n)
    d = system.n_dofs
    u = h.u[0].copy()
    ud = np.zeros(d)
    ua = np.zeros(d)
    r_irr, rd_irr, ra_irr = system.irr
    want = np.zeros(len(arr["k_unit"]), dtype=np.int64)
    c = np.array(nm.c)
    step, n = 1, system.n_steps
    redo = {}
    scales = mode_scales(system.bridge)
    while step < n:
        stop = min(n, step + chunk)
        work = track_scratch(nt, m, len(arr["in_line"]), len(u), len(arr["u_nf"]), arr["LR"],
                             arr["Kinv"], arr["l_E"], arr["l_Jo"])
        code, at = _kernel(
            step, stop, c, nt, m, *arr["mc"], arr["LR"], arr["inv_d"], arr["perm"],
            arr["iperm"], arr["blocks"], arr["Zb"], *arr["aq"], arr["Sinv"], arr["W"],
            arr["in_line"], arr["in_track"], arr["in_sign"], arr["in_cls"], arr["in_vx"],
            arr["reach"], arr["l_off"], arr["l_nn"], arr["l_x0"], arr["l_le"], arr["l_shear"],
            arr["e_ptr"], arr["s_ptr"], arr["s_act"], arr["c_x0"], arr["c_len"],
            arr["c_nseg"], arr["c_coef"], system.x, r_irr, rd_irr, ra_irr,
            arr["u_nf"], arr["u_nr"], arr["u_dof"], arr["u_in"], arr["Kinv"], arr["Mff"],
            arr["Cff"], arr["Mrf"], arr["Crf"], arr["Bm"], arr["Sx"], arr["Hx"], arr["g_f"],
            arr["g_r"], arr["u_const"],
            arr["k_unit"], arr["k_in"], arr["k_one"], arr["k_k"], arr["k_c"], arr["k_G"],
            arr["k_wf"], arr["k_wr"], arr["k_open"], want,
            BANDED_BELOW, arr["has_law"], arr["tol"], arr["law_tol"], arr["l_nw"], arr["l_D"], arr["l_E"], arr["l_Jo"],
            arr["l_K"], arr["l_oc"], arr["l_ou"], arr["l_ov"], arr["l_par"], arr["l_tread"],
            arr["l_blk"], arr["l_nb"], arr["l_scale"],
            arr["LC"], arr["l_Jt"],
            z, zd, za, u, ud, ua,
            h.q, h.qd, h.qa, h.u, h.ua, h.P, h.iterations, h.lifted, h.gap, h.rail, work)
        if stop_if_bad(system, h, step, stop if code == FINISHED else at, scales):
            return h  # NaN or exploded: stopped at the first bad step
        if code == SINGULAR:
            h.steps_done = at
            h.status, h.message = "failed", (
                f"the wheel-rail forces' system is singular at step {at} "
                f"(t = {system.time[at]:.4f} s)")
            return h
        if code == LAW_FAILED:
            h.steps_done = at
            return law_failed(h, system, at)
        if code == CONTACT_CHANGED:
            redo[at] = redo.get(at, 0) + 1
            h.steps_done = at
            if progress is not None and at > step:  # (a run that lifts wheels often changes
                progress(at - 1)                    # contact every few steps: say so)
            if redo[at] >= 10:
                h.status, h.message = "failed", (
                    f"contact set did not settle at step {at} (t = {system.time[at]:.4f} s)")
                return h
            touched = {int(arr["k_unit"][q]) for q in np.flatnonzero(want != arr["k_open"])}
            arr["k_open"][:] = want
            for e in touched:
                unit = system.units[e]
                mask = tuple(j for q, (ee, j) in enumerate(arr["k_index"])
                             if ee == e and arr["k_open"][q])
                condense(unit, nm, system.analysis.interaction, mask)
                _unit_into(arr, e, unit)
                _law_into(arr, e, unit, system)
            step = at
            continue
        step = stop
        h.steps_done = stop
        if progress is not None:
            progress(step - 1)
    h.status = "finished"
    return h
