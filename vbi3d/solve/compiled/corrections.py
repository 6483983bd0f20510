"""The nonlinear wheel-rail contacts' part of the step (docs/kernel.md, "Nonlinear contact
laws"): the corrections c of each unit's law enter the linear step as loads, h += D c and
P_h += E c (:func:`_add_correction`, :func:`_add_delta` for Newton's change of c), and the
law reads the wheels' observations O_u [u, r] + O_v [u', r'] (:func:`_observe`).  The law
itself (Hertz, creep saturation, flange: docs/theory.md, Sec. 7) is
:mod:`vbi3d.solve.contact_law`.
"""

from __future__ import annotations

from vbi3d.solve.compiled.jit import _njit


# The units' tables come whole with the unit's entry t, not as views D[t]: a view, and every
# array a compiled function is handed, is reference-counted (atomically) at each call.
@_njit
def _add_correction(D, E, t, LC, lo, nc, n, nr, o, orr, hu, Ph):
    """hu += D c and Ph += E c for one unit (table entry t) and its corrections
    c = LC[lo:lo + nc]."""
    for a in range(n):
        acc = 0.0
        for b in range(nc):
            acc += D[t, a, b] * LC[lo + b]
        hu[o + a] += acc
    for a in range(nr):
        acc = 0.0
        for b in range(nc):
            acc += E[t, a, b] * LC[lo + b]
        Ph[orr + a] += acc


@_njit
def _add_delta(D, E, t, dc, nc, n, nr, o, orr, hu, Ph, u1, Pc):
    """hu += D dc, Ph += E dc (a change dc of one unit's corrections; table entry t), and the
    same into the state u1, Pc it had with its rails held."""
    for a in range(n):
        acc = 0.0
        for b in range(nc):
            acc += D[t, a, b] * dc[b]
        hu[o + a] += acc
        u1[o + a] += acc
    for a in range(nr):
        acc = 0.0
        for b in range(nc):
            acc += E[t, a, b] * dc[b]
        Ph[orr + a] += acc
        Pc[orr + a] += acc


@_njit
def _observe(oc, ou, ov, t, no, n, o, orr, u1, ud1, r, rd, obs):
    """A unit's wheel observations O_u [u, r] + O_v [u', r'] (table entry t), from their
    sparse rows: the columns oc of [free DOFs (n), rail inputs] and the weights ou, ov (a
    wheel's observations read two or three of the unit's freedoms)."""
    for k in range(no):
        acc = 0.0
        for a in range(oc.shape[2]):
            col = oc[t, k, a]
            if col < n:
                acc += ou[t, k, a] * u1[o + col] + ov[t, k, a] * ud1[o + col]
            else:
                acc += ou[t, k, a] * r[orr + col - n] + ov[t, k, a] * rd[orr + col - n]
        obs[k] = acc
