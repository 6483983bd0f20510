"""The compiled loop's arguments, grouped: named tuples of the packed arrays (numba passes a
named tuple of arrays as it passes the arrays themselves, and :func:`~vbi3d.solve.compiled.
loop._kernel` unpacks them into locals before its loop).  docs/kernel.md gives each field's
shape, its symbol of docs/theory.md and the line of the NumPy loop it stands for; the fields
keep the names of :func:`~vbi3d.solve.compiled.pack.pack`'s dict.

Sizes: n steps, m modes, w rail inputs, d free vehicle DOFs, nU units, nT table entries,
nP points (nW = 4 nP rows), nC contacts.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Scheme(NamedTuple):
    """Newmark's constants and the coupling's settings (theory.md Secs. 4 and 6)."""

    c: np.ndarray  # (6,) c0 ... c5
    direct: bool  # coupling = "direct": (6.1) instead of the iteration
    tol: float  # the iteration's tolerance on its error estimate
    max_iter: int  # evaluations of the coupling per step at most
    feedback: bool  # some unit's rail forces depend on q (a non-zero H): iterate
    derivatives: int  # 0-2: the highest rail rate a unit feels (r', r'')


class Bridge(NamedTuple):
    """The modes' step constants, (4.1)."""

    kb: np.ndarray  # (m,) k_hat_j = omega_j^2 + c1 2 zeta_j omega_j + c0
    two_zw: np.ndarray  # (m,) 2 zeta_j omega_j


class Tracks(NamedTuple):
    """The track lines' segments and the modes active on each (Sec. 2)."""

    t_x0: np.ndarray  # (T, S) start x of each segment [m] (padding +inf)
    t_len: np.ndarray  # (T, S) segment length [m] (padding 1)
    t_nseg: np.ndarray  # (T,) segments per track line
    t_act: np.ndarray  # (T, S, amax) the modes not zero on the segment, ascending
    t_nact: np.ndarray  # (T, S) how many


class Points(NamedTuple):
    """The points (an axle's inputs) and their rows: the sparse Psi, Psi', Psi'' of (3.4)."""

    p_col: np.ndarray  # (nP,) an input of the point: its column of Inputs.X
    p_track: np.ndarray  # (nP,) the point's track line
    p_group: np.ndarray  # (nP,) the point's group (the kinds of its four rows)
    g_coef: np.ndarray  # (groups, S, amax, 4, 4) the groups' cubics per segment, mode, row
    in_row: np.ndarray  # (w,) input i's row of Psi
    in_drow: np.ndarray  # (w,) its row of Psi' (4 nP: an entry kept at zero)
    in_ddrow: np.ndarray  # (w,) its row of Psi''
    is_r: np.ndarray  # (nW + sw,) 1 on the rows whose change is a change of r


class Inputs(NamedTuple):
    """The rail inputs' positions and irregularity at every step (Sec. 3)."""

    X: np.ndarray  # (n, w) x_i [m]
    R_irr: np.ndarray  # (n, w) r^irr [m]
    RD_irr: np.ndarray  # (n, w) its rate [m/s]
    RA_irr: np.ndarray  # (n, w) its second rate [m/s^2]
    in_vx: np.ndarray  # (w,) v_x,i [m/s]


class Units(NamedTuple):
    """The vehicle units and their condensed step matrices, per table entry ((5.1), (5.2))."""

    u_tab: np.ndarray  # (nU,) the unit's table entry
    u_n: np.ndarray  # (nU,) free DOFs
    u_nr: np.ndarray  # (nU,) rail inputs
    u_off: np.ndarray  # (nU,) first free DOF
    r_off: np.ndarray  # (nU,) first rail input
    Uc: np.ndarray  # (nT, nmax) K_hat^-1 g_f + u_const
    KMC: np.ndarray  # (nT, nmax, 2 nmax) [K_hat^-1 M_ff  K_hat^-1 C_ff]
    Gr: np.ndarray  # (nT, rmax) g_r
    ph_nnz: np.ndarray  # (nT, rmax) padded CSR rows of [M_rf C_rf -B] over [m_f, c_f, h]
    ph_col: np.ndarray  # (nT, rmax, width)
    ph_val: np.ndarray  # (nT, rmax, width)
    x_n: np.ndarray  # (nT,) size of the unit's rail state x
    x_idx: np.ndarray  # (nT, xw) its entries of [r, r', r''] (k w + i)
    Hx: np.ndarray  # (nT, rmax, xw) H_r, H_v, H_a over x: P = P_h + Hx x
    Sx: np.ndarray  # (nT, nmax, xw) S_r, S_v, S_a over x: u_f = h + Sx x
    Hm: np.ndarray  # (nT, 3, rmax, rmax) H_r, H_v, H_a dense (direct coupling only)


class RowTables(NamedTuple):
    """The units' forces over their points' rows, for the iteration's later passes."""

    Hs: np.ndarray  # (entries, rmax, sw) H_s = H_x X: change of P per change of the rows
    u_hs: np.ndarray  # (nU,) the unit's entry of Hs
    p_first: np.ndarray  # (nU,) the unit's first point
    u_np: np.ndarray  # (nU,) its number of points


class Lanes(NamedTuple):
    """Table entries with many units, their products done side by side."""

    u_lane: np.ndarray  # (nU,) the unit's lane group, -1: on its own
    g_tab: np.ndarray  # (groups,) each group's table entry
    g_start: np.ndarray  # (groups + 1,) group g: g_units[g_start[g]:g_start[g + 1]]
    g_units: np.ndarray  # (grouped units,) units, group by group


class Contacts(NamedTuple):
    """The wheel-rail contacts: gap delta = w . [u, r], and whether one opens (Sec. 7)."""

    c_fi: np.ndarray  # (nC, wf) w over the free DOFs: absolute indices into u
    c_fv: np.ndarray  # (nC, wf) and weights (padding 0)
    c_ri: np.ndarray  # (nC, wr) w over the rail inputs: indices into r
    c_rv: np.ndarray  # (nC, wr) and weights
    c_k: np.ndarray  # (nC,) linear stiffness k [N/m]
    c_c: np.ndarray  # (nC,) damping c [N s/m]
    c_G: np.ndarray  # (nC,) Hertz constant G (0: linear)
    c_one: np.ndarray  # (nC,) one-sided: may open
    c_law: np.ndarray  # (nC,) lifted by the nonlinear law instead (contact_law, "Lifting")
    c_open: np.ndarray  # (nC,) 1 while open (the contact set of the tables)
    c_input: np.ndarray  # (nC,) the input whose columns of GAP and LIFT record it


class Laws(NamedTuple):
    """The nonlinear contact laws' corrections c: u += D c, P += E c (Sec. 7)."""

    has_law: bool  # some unit has a nonlinear contact
    law_tol: float  # the residual's tolerance relative to l_scale
    l_nw: np.ndarray  # (nT,) wheels with a law
    l_D: np.ndarray  # (nT, nmax, 3 wm) D = K_hat^-1 W_f^T
    l_E: np.ndarray  # (nT, rmax, 3 wm) E = W_r^T - B D
    l_Jo: np.ndarray  # (nT, 5 wm, 3 wm) the observations' change per correction
    l_oc: np.ndarray  # (nT, 5 wm, ow) observation rows, sparse: columns of [u_f, r]
    l_ou: np.ndarray  # (nT, 5 wm, ow) their weights over [u_f, r]
    l_ov: np.ndarray  # (nT, 5 wm, ow) and over [u_f', r']
    l_par: np.ndarray  # (nT, wm, 8) the wheels' constants
    l_tread: np.ndarray  # (nT, wm) tread contact closed
    l_blk: np.ndarray  # (nT, wm + 1) the groups of wheels Newton solves together
    l_nb: np.ndarray  # (nT,) how many groups
    l_off: np.ndarray  # (nU,) the unit's first correction in LC
    l_scale: np.ndarray  # (nU,) largest static wheel load [N]: the residual's scale
    LC: np.ndarray  # (sum 3 n_wheels,) the corrections, carried from step to step


class History(NamedTuple):
    """What the loop fills, row by step (row ``step`` is also the step's working array)."""

    Q: np.ndarray  # (n, m) q
    QD: np.ndarray  # (n, m) q'
    QA: np.ndarray  # (n, m) q''
    U: np.ndarray  # (n, d) u_f
    UD: np.ndarray  # (2, d) u_f' in a two-row ring: row step & 1 is the step's
    UA: np.ndarray  # (n, d) u_f''
    P: np.ndarray  # (n, w) rail forces [N]
    ITER: np.ndarray  # (n,) evaluations of the coupling in the step's last law pass
    LIFT: np.ndarray  # (n, w) contact open
    GAP: np.ndarray  # (n, w) gap delta at the contact's input [m]
    want_open: np.ndarray  # (nC,) the contact set wanted, written when a contact flips


class Scratch(NamedTuple):
    """The loop's working arrays, made for each call by :func:`scratch` (numba compiles each
    kind, shape and type of allocation the loop would make itself, with the messages of its
    checks: a sixth of the loop's compile time).  Zeros unless said; the tails and padding the
    comments name must stay zero."""

    p_seg: np.ndarray  # (nP,) int64 the point's segment at the previous step (-1: none yet)
    p_idx: np.ndarray  # (nP, amax) int64 the point's active modes
    p_n: np.ndarray  # (nP,) int64 how many
    psi: np.ndarray  # (nP, amax, 4) their shape values on the point's rows
    s0: np.ndarray  # (nW + sw,) row values (entry nW and the tail stay zero)
    ds: np.ndarray  # (nW + sw,) their change (the tail: _row_forces' padded columns)
    s_new: np.ndarray  # (nW,) a later pass's rows, before their change is taken
    s1: np.ndarray  # (nW + 1,)
    Prow: np.ndarray  # (nW,) forces per row
    au: np.ndarray  # (nU,) int64 the units with an input on the bridge first, then the others
    bm: np.ndarray  # (m,)
    bc: np.ndarray  # (m,)
    hist_b: np.ndarray  # (m,)
    q1: np.ndarray  # (m,)
    res: np.ndarray  # (m,)
    res_prev: np.ndarray  # (m,)
    Qf: np.ndarray  # (m,)
    rd0: np.ndarray  # (w,)
    ra0: np.ndarray  # (w,)
    rall: np.ndarray  # (3 w,) [r, r', r''] under every input
    xb: np.ndarray  # (sx,) one unit's rail state (its padding is read)
    Ph: np.ndarray  # (w,)
    hu: np.ndarray  # (d,)
    vm: np.ndarray  # (d,)
    vc: np.ndarray  # (d,)
    z: np.ndarray  # (2 nmax,) one unit's [vm, vc] (its padding is read)
    zbuf: np.ndarray  # (2 nmax lanes,) the lane groups' (padding read)
    hbuf: np.ndarray  # (nmax lanes,)
    xbuf: np.ndarray  # (sx lanes,)
    ubuf: np.ndarray  # (nmax lanes,)
    A: np.ndarray  # (m, m) direct coupling
    G: np.ndarray  # (w, m)
    Psi: np.ndarray  # (w, m)
    R1: np.ndarray  # (w, m)
    R2: np.ndarray  # (w, m)
    rhs: np.ndarray  # (m,)
    p0: np.ndarray  # (w,)
    one_block: np.ndarray  # (2,) int64 [0, 1]: A as one block of _solve_in_place
    changes: np.ndarray  # (2,) the last contraction ratio and change
    obs0: np.ndarray  # (5 wm,) a unit's observations (the nonlinear contacts)
    l_dc: np.ndarray  # (3 wm,) Newton's correction
    l_c: np.ndarray  # (3 wm,) a unit's corrections, contiguous
    l_obs: np.ndarray  # (5 wm,)
    l_phi: np.ndarray  # (3 wm,)
    l_Jphi: np.ndarray  # (3 wm, N_OBS)
    l_A: np.ndarray  # (3 wm, 3 wm)
    l_R: np.ndarray  # (3 wm,)


def scratch(bridge: Bridge, inputs: Inputs, tracks: Tracks, points: Points, units: Units,
            row_tables: RowTables, lanes: Lanes, laws: Laws, hist: History) -> Scratch:
    """Fresh working arrays for a call of the loop on these structures."""
    from vbi3d.solve.contact_law import N_OBS

    m, w = bridge.kb.shape[0], inputs.X.shape[1]
    nP = points.p_col.shape[0]
    nW = 4 * nP
    nU = units.u_tab.shape[0]
    amax = tracks.t_act.shape[2]
    sw = row_tables.Hs.shape[2]
    nmax = units.KMC.shape[1]
    d = hist.U.shape[1]
    sx = units.Hx.shape[2]
    lanes_n = max(lanes.g_units.shape[0], 1)
    ncw, now = laws.l_D.shape[2], laws.l_Jo.shape[1]
    z = np.zeros
    return Scratch(
        np.full(nP, -1, dtype=np.int64), z((nP, amax), dtype=np.int64), z(nP, dtype=np.int64),
        z((nP, amax, 4)), z(nW + sw), z(nW + sw), z(nW), z(nW + 1), z(nW),
        np.arange(nU, dtype=np.int64),
        z(m), z(m), z(m), z(m), z(m), z(m), z(m), z(w), z(w), z(3 * w), z(sx), z(w),
        z(d), z(d), z(d), z(2 * nmax), z(2 * nmax * lanes_n), z(nmax * lanes_n),
        z(units.Sx.shape[2] * lanes_n), z(nmax * lanes_n),
        z((m, m)), z((w, m)), z((w, m)), z((w, m)), z((w, m)), z(m), z(w),
        np.array([0, 1], dtype=np.int64), z(2),
        z(now), z(ncw), z(ncw), z(now), z(ncw), z((ncw, N_OBS)), z((ncw, ncw)), z(ncw))
