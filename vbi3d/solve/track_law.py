"""The nonlinear wheel-rail contact on track structures: the law's Jacobian with the rails free.

On point contacts (:mod:`vbi3d.solve.engine`) Newton's method on a unit's corrections c
(:mod:`vbi3d.solve.wheels`) holds the rails still: the deck under a wheel is two or three orders
stiffer than the wheel's Hertz spring.  A rail on its pads is not: within one step its dynamic
stiffness under a wheel (its mass over a few tenths of a metre times c0, plus the pads) is of
the order of the Hertz spring's, so with the rails held Newton's steps miss by a factor of
order one and the law's passes around the step converge slowly: measured on a car over a
10 mm dip that lifts its wheels (dt = 0.2 ms), 3 to 15 passes per step with the rails held,
against 2 at every step with the Jacobian here, which adds the rails' response within the step
from the unit's own block of the step's receptance:

    d P_I = (I - G_II D_II)^-1 E dc,    d(B z)_I = D_II d P_I,

(I the unit's inputs, G_II the block of P = p0 + G B z, D_II of B z = B y + D P), and the
observations follow the rail motion directly and through the vehicle's condensed step,

    d obs = Jo dc + K_0 d(T z)_I + K_1 d(T' z)_I + K_2 d(T'' z)_I,

    K_0 = J_r + c1 J_v + c0 J_a,  K_1 = (J_v + 2 c1 J_a) V,  K_2 = J_a V^2,
    J_r = Q S_r + O_u,r,  J_v = Q S_v + O_v,r,  J_a = Q S_a,  Q = (O_u + c1 O_v)_f

(V the inputs' speeds: the convective terms of the rail's velocity and acceleration).  The
other units' wheels are left out of the Jacobian: they are metres away along the rail, where a
step's response of the rail has decayed, and meet the unit only through the deck's modes; the
law's residual, tested on the full step, takes care of what is left.
"""

from __future__ import annotations

import numpy as np

from vbi3d.solve.wheels import unit_law

__all__ = ["track_law", "track_jacobian"]


def track_law(unit, newmark, vx: np.ndarray):
    """(laws, D, E, Jo, tread, K, blocks) of a unit's current contact set, K = [K_0 K_1 K_2]
    (N_OBS n_wheels x 3 n_rail), or None without nonlinear contacts; ``vx`` [m/s] its inputs'
    speeds.  Cached on the unit per contact set."""
    c0, c1, *_ = newmark.c
    base = unit_law(unit, c1)
    if base is None:
        return None
    cache = unit.__dict__.setdefault("_track_law_cache", {})
    key = tuple(unit.open_mask)
    if key not in cache:
        laws, D, E, Jo, tread, blocks = base
        n = unit.model.n_dofs
        Q = laws.Ou[:, :n] + c1 * laws.Ov[:, :n]
        Sr, Sv, Sa = unit.S
        Jr = Q @ Sr + laws.Ou[:, n:]
        Jv = Q @ Sv + laws.Ov[:, n:]
        Ja = Q @ Sa
        K = np.hstack([Jr + c1 * Jv + c0 * Ja, (Jv + 2.0 * c1 * Ja) * vx, Ja * vx**2])
        if len(cache) > 64:
            cache.clear()
        cache[key] = (laws, D, E, Jo, tread, np.ascontiguousarray(K), blocks)
    return cache[key]


def track_jacobian(Jo, K, E, Dl, Gl) -> np.ndarray:
    """The observations' response to the unit's corrections with its rails free (module
    docstring): ``Dl`` (3 nr x nr) and ``Gl`` (nr x 3 nr) the unit's blocks of the step's
    receptance D and of G."""
    nr = Gl.shape[0]
    dP = np.linalg.solve(np.eye(nr) - Gl @ Dl, E)
    return Jo + K @ (Dl @ dP)
