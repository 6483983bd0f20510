"""The rails: the rail motion under the wheels and the rail forces it makes (docs/kernel.md,
"Units and their step matrices").

* :func:`_rail_motion`: r = Psi q + r^irr and its rates r', r'' with the convective terms,
  (3.1)-(3.3) of docs/theory.md, from the rows of :mod:`vbi3d.solve.compiled.rows`;
* :func:`_rail_forces`: the wheel-rail forces P = P_h + H_r r + H_v r' + H_a r'' of (5.2),
  as H_x x over each unit's rail state x;
* :func:`_rail_state`: x, the entries of [r, r', r''] that a unit's H or S multiplies.
"""

from __future__ import annotations

from vbi3d.solve.compiled.jit import _njit


@_njit
def _rail_motion(s0, in_row, in_drow, in_ddrow, in_vx, c0, c1, r0, rd0, ra0, rall, derivatives,
                 au, n_au, u_nr, r_off):
    """The rail displacement (and with derivatives >= 1 velocity, with 2 acceleration) under
    the inputs of the units au[:n_au] (eq. 3 of system.py and its time derivatives, convective
    terms included), from the rows s0 of their points: input i's shape is row in_row[i], its
    first and second x-derivatives rows in_drow[i] and in_ddrow[i] (the always-zero entry
    s0[4 nP] for an input whose rates nothing reads).  Returns the largest |r| (the scale of
    the convergence test's changes of r, from the step's first iterate)."""
    w = r0.shape[0]
    rmax = 0.0
    for k in range(n_au):
        e = au[k]
        o = r_off[e]
        for i in range(o, o + u_nr[e]):
            sv = s0[in_row[i]]
            v = sv + r0[i]
            rmax = max(rmax, abs(v))
            rall[i] = v
            if derivatives >= 1:
                vx = in_vx[i]
                sd = s0[in_drow[i]]
                rall[w + i] = c1 * sv + vx * sd + rd0[i]
                if derivatives >= 2:
                    rall[2 * w + i] = (c0 * sv + 2.0 * c1 * vx * sd + vx * vx * s0[in_ddrow[i]]
                                       + ra0[i])
    return rmax



@_njit
def _rail_forces(u_tab, u_nr, r_off, x_n, x_idx, Hx, Ph, rall, xb, Pc, au, n_au):
    """P = P_h + H_x x for the units au[:n_au] at the rail motion in rall, one product per
    unit over its rail state x (see :func:`_rail_state`), into Pc; returns the largest |P|
    (for the units off the bridge, their share of the convergence test's scale)."""
    Pmax = 0.0
    for k in range(n_au):
        e = au[k]
        t, o, nr = u_tab[e], r_off[e], u_nr[e]
        _rail_state(rall, x_idx[t], x_n[t], o, xb)
        He = Hx[t]
        for a in range(nr):
            # over the padded width (zero columns; stale xb entries there meet zeros)
            acc = 0.0
            for b in range(xb.shape[0]):
                acc += He[a, b] * xb[b]
            v = Ph[o + a] + acc
            Pmax = max(Pmax, abs(v))
            Pc[o + a] = v
    return Pmax


@_njit
def _rail_state(rall, ix, nx, o, xb):
    """xb[:nx] = a unit's rail state: the entries of [r, r', r''] (rall) that a column of its
    H or S multiplies (ix: their place in rall less the unit's first input o)."""
    for b in range(nx):
        xb[b] = rall[ix[b] + o]

