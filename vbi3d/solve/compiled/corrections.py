"""The nonlinear wheel-rail contacts' part of the step (docs/kernel.md, "Nonlinear contact
laws"): the corrections c of each unit's law enter the linear step as loads, h += D c and
P_h += E c (:func:`_add_correction`, :func:`_add_delta` for Newton's change of c), and the
law reads the wheels' observations O_u [u, r] + O_v [u', r'] (:func:`_observe`).  The law
itself (Hertz, creep saturation, flange: docs/theory.md, Sec. 7) is
:mod:`vbi3d.solve.contact_law`.
"""

from __future__ import annotations

from vbi3d.solve.compiled.jit import _njit


@_njit
def _add_correction(D, E, LC, lo, nc, n, nr, o, orr, hu, Ph):
    """hu += D c and Ph += E c for one unit's corrections c = LC[lo:lo + nc]."""
    for a in range(n):
        acc = 0.0
        for b in range(nc):
            acc += D[a, b] * LC[lo + b]
        hu[o + a] += acc
    for a in range(nr):
        acc = 0.0
        for b in range(nc):
            acc += E[a, b] * LC[lo + b]
        Ph[orr + a] += acc


@_njit
def _add_delta(D, E, dc, nc, n, nr, o, orr, hu, Ph):
    """hu += D dc and Ph += E dc (a change of one unit's corrections)."""
    for a in range(n):
        acc = 0.0
        for b in range(nc):
            acc += D[a, b] * dc[b]
        hu[o + a] += acc
    for a in range(nr):
        acc = 0.0
        for b in range(nc):
            acc += E[a, b] * dc[b]
        Ph[orr + a] += acc


@_njit
def _observe(Ou, Ov, no, nmax, n, nr, o, orr, u1, ud1, r, rd, obs):
    """A unit's wheel observations O_u [u, r] + O_v [u', r'] (rows over its free DOFs, padded
    to nmax, then its rail inputs)."""
    for k in range(no):
        acc = 0.0
        for a in range(n):
            acc += Ou[k, a] * u1[o + a] + Ov[k, a] * ud1[o + a]
        for a in range(nr):
            acc += Ou[k, nmax + a] * r[orr + a] + Ov[k, nmax + a] * rd[orr + a]
        obs[k] = acc

