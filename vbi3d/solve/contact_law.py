"""The nonlinear wheel-rail contact law of one wheel, as plain functions on floats and arrays.

The step loops (:mod:`vbi3d.solve.engine`, its compiled twin :mod:`vbi3d.solve.kernel`, and
the track-structure loop) keep each wheel's *linear* contact (the Hertz spring linearised at the
static load, Kalker's linear creep as dampers and stiffnesses) in the condensed step matrices;
the law here gives the force that the nonlinear contact adds to it, the **correction**, and its
derivatives, so the loops can solve for it by Newton's method within the step.  Every function
is numba-compatible (``numba.njit`` compiles them as they are; without numba they run as
Python).  SI units: m, N, rad.

Signatures
----------
``hertz(delta, G) -> (P, dP_ddelta)``
    One-sided Hertz force P = (delta / G)^(3/2) [N] of the compression ``delta`` [m] (0 when
    delta <= 0) and its tangent [N/m]; G [m/N^(2/3)] the Hertz constant (Johnson 1985, sec. 4.2).
``contact_force(gap, rate, k, c, G) -> force``
    The force [N] a vertical contact carries or would carry on its wheel (the loops' test of
    a contact that opens or closes).
``lifted_by_law(gap, rate, k, c, G) -> bool``
    Whether a wheel the law lifts itself is off the rail ("Lifting", below).
``she_scale(beta) -> (g, dg_dbeta)``
    Shen, Hedrick & Elkins (1983): the saturated resultant is mu N beta g(beta) for the linear
    resultant beta mu N; g = 1 - beta/3 + beta^2/27 below beta = 3, 1/beta beyond.
``saturate(fx, fy, limit, out)``
    The saturated pair (out[0], out[1]) of the linear creep forces fx, fy [N] at the bound
    ``limit`` = mu N [N], and the derivatives out[2:4] = d(out[0])/d(fx, fy), out[4:6] =
    d(out[1])/d(fx, fy), out[6:8] = d(out[0], out[1])/d limit.  ``limit`` <= 0: all zero.
``flange(gap_y, gap_z, clearance, angle, k, out)``
    The flange contact: out[0] its lateral force on the wheel [N], out[1] its vertical force
    on the wheel [N] (normal force only), out[2:4] d(out[0])/d(gap_y, gap_z), out[4:6]
    d(out[1])/d(gap_y, gap_z); out[6] the normal force N [N], out[7:9] dN/d(gap_y, gap_z),
    out[9] the side s = +1/-1 of the flange in contact (0: none).
``wheel_law(obs, par, tread, c, J)``
    The correction of one wheel.  ``obs`` (:data:`N_OBS`): the wheel's observations
    (:data:`OBS_GAP_Z` ...), ``par`` (:data:`N_PAR`): its constants (:data:`PAR_KZ` ...;
    :func:`flange_constants` fills the derived :data:`PAR_COT`),
    ``tread`` True while its tread contact is closed.  Writes ``c`` (:data:`N_CORR`, the
    correction forces on the wheel along its vertical, lateral and longitudinal contact rows)
    and ``J`` (N_CORR x N_OBS, dc/dobs).
``solve_unit(nw, t, obs0, Jo, par, tread, blocks, nb, c, dc, tol, max_it, obs, phi, Jphi, A, R)``
    Newton's method on the corrections of one vehicle unit (``nw`` wheels) with its rails held
    (see its docstring): returns (residual at the start [N], iterations).
``wheel_blocks(Jo, nw) -> blocks``
    The groups of strongly coupled wheels that ``solve_unit`` solves together (set-up).
``accept_law_change(res_pass, dc_pass, dc_prev, tol, law_tol) -> bool``
    Whether a step keeps a pass's corrections without coupling the bridge again.

The wheel's observations are linear in the vehicle's state (rows over [free DOFs, rail
inputs] of displacements and velocities): gap_z and gap_y the wheel - rail relative
displacements (negative gap_z: compression), the rate of gap_z, the *linear* creep forces
Fx, Fy that the condensed matrices apply to the wheel (Kalker's, of the current creepages),
and its linear spin creep moment as a force along the longitudinal row (the row's yaw of the
wheelset: the moment over the wheel's lateral lever), which only a lifted wheel corrects.

The law, per wheel:

* tread, normal: the linear spring k_z delta (delta = -gap_z) is replaced by Hertz's
  (delta / G)^(3/2): correction (delta/G)^(3/2) - k_z delta; none with G = 0 (the linear form);
* tread, tangential: Kalker's linear forces (Fx, Fy) are saturated at mu N with Shen,
  Hedrick & Elkins' cubic, N the tread's normal force (elastic plus contact damping, >= 0):
  correction (Fx, Fy) (g - 1); none with mu = 0;
* flange: past the flangeway clearance e_0, a flange face at the angle beta to the horizontal
  meets the wheel; with s = sign(gap_y) the side it is pushed to, the lateral penetration at the
  wheel's height is e = s gap_y - e_0 - gap_z / tan beta (a wheel that rises along the face
  keeps its penetration: it climbs), the face's lateral force is k_f e (a one-sided spring of
  lateral stiffness k_f), its normal force N_f = k_f e / sin beta, so the wheel gets
  (-s k_f e, k_f e / tan beta).  Along the face, upward, acts the tangential force T: the
  linear lateral creep force's component along the face's upward direction (s cos beta, sin
  beta), saturated at mu N_f; a flange wheel pressed by Y against the face with T = mu N_f
  at Y/Q = (tan beta - mu) / (1 + mu tan beta) (Nadal 1908) is the limit of its balance.

Lifting, two ways:

* a wheel whose linear contact forces are all observations (PAR_SEPARATES: the normal spring
  and damper, a lateral spring PAR_KY on gap_y, creep forces that are Fx, Fy and a spin moment
  along the longitudinal row) is lifted by the law itself: where the normal force
  N = (delta/G)^(3/2) - c_z delta' (k_z delta - c_z delta' for G = 0) is not positive, the
  correction is minus the linear contact's forces (k_z gap_z + c_z gap_z', k_y gap_y, -Fx,
  -Fy, the spin moment), so the wheel carries none: the step loops keep its contact closed in
  the condensed matrices, never condense it open, and the lift is solved within the step like
  any other state of the law;
* otherwise (a wheelset with a longitudinal freedom, the linear contact model) the loops
  condense the lifted wheel's contacts out of the matrices (``tread`` False): no tread
  correction.

The flange acts either way.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - numba is a dependency
    numba = None

__all__ = ["hertz", "contact_force", "lifted_by_law", "she_scale", "saturate", "flange", "flange_constants",
           "wheel_law", "solve_unit", "wheel_blocks", "accept_law_change", "N_OBS", "N_PAR",
           "N_CORR"]

# observations of one wheel (rows of the vehicle state)
OBS_GAP_Z, OBS_RATE_Z, OBS_GAP_Y, OBS_FX, OBS_FY, OBS_SPIN = 0, 1, 2, 3, 4, 5
N_OBS = 6
# constants of one wheel
PAR_KZ = 0  # linear vertical stiffness in the condensed matrices [N/m]
PAR_CZ = 1  # vertical contact damping [N s/m]
PAR_G = 2  # Hertz constant [m/N^(2/3)]; 0: linear normal contact
PAR_MU = 3  # friction coefficient [-]; 0: no saturation, no flange friction
PAR_KF = 4  # flange lateral stiffness [N/m]; 0: no flange
PAR_CLEARANCE = 5  # flangeway clearance [m]
PAR_ANGLE = 6  # flange angle beta [rad]
PAR_COT = 7  # 1 / tan beta (flange_constants: the law's test of flange contact needs no tan)
PAR_KY = 8  # linear lateral stiffness of the contact in the condensed matrices [N/m]
PAR_SEPARATES = 9  # 1: the law lifts the wheel itself (its tread is never condensed open)
N_PAR = 10
# corrections of one wheel: forces on the wheel along its contact rows
CORR_Z, CORR_Y, CORR_X = 0, 1, 2
N_CORR = 3


def _jit(fn=None, **options):
    if fn is None:
        return lambda f: _jit(f, **options)
    if numba is None:
        return fn
    return numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy",
                      **options)(fn)


@_jit
def hertz(delta, G):
    if delta <= 0.0:
        return 0.0, 0.0
    root = math.sqrt(delta / G)
    return delta / G * root, 1.5 / G * root


@_jit
def contact_force(gap, rate, k, c, G):
    """The force [N] a vertical contact carries, or would carry, on its wheel at ``gap`` [m]
    (wheel - rail, negative in compression) and its ``rate`` [m/s]: the elastic part Hertz's
    where the contact is nonlinear (G > 0) and pressed, else the linear spring's -k gap (a
    wheel above the rail pulls on it), minus the contact damper's c rate."""
    elastic = hertz(-gap, G)[0] if G > 0.0 and gap < 0.0 else -k * gap
    return elastic - c * rate


@_jit
def lifted_by_law(gap, rate, k, c, G):
    """Whether a wheel that the law lifts (PAR_SEPARATES) is off the rail: no compression
    (``gap`` >= 0 [m]) or no pressing :func:`contact_force`."""
    return gap >= 0.0 or contact_force(gap, rate, k, c, G) <= 0.0


@_jit
def she_scale(beta):
    if beta < 3.0:
        return 1.0 - beta / 3.0 + beta * beta / 27.0, -1.0 / 3.0 + 2.0 * beta / 27.0
    return 1.0 / beta, -1.0 / (beta * beta)


# The law is written on scalars and returns tuples: an array handed to a compiled function,
# or to one inlined into its caller, is reference-counted (an atomic increment and decrement
# per array and call), which per wheel and Newton iteration had been a quarter of perf_ref's
# time loop.  The public functions write the tuples into their ``out`` arrays.
@_jit
def _saturated(fx, fy, limit):
    """:func:`saturate`'s eight values as a tuple."""
    if limit <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    f = math.sqrt(fx * fx + fy * fy)
    if f == 0.0:  # slope 1 at zero creepage
        return 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0
    beta = f / limit
    g, dg = she_scale(beta)
    # d(F_i g(|F|/L))/dF_j = g delta_ij + F_i g' F_j / (|F| L);  d/dL = -F_i g' |F| / L^2
    a = dg / (f * limit)
    b = -dg * f / (limit * limit)
    return (fx * g, fy * g, g + fx * fx * a, fx * fy * a, fy * fx * a, g + fy * fy * a,
            fx * b, fy * b)


@_jit
def saturate(fx, fy, limit, out):
    v = _saturated(fx, fy, limit)
    for k in range(8):
        out[k] = v[k]


@_jit
def _flange_force(gap_y, gap_z, clearance, angle, cot, k):
    """:func:`flange`'s ten values as a tuple; ``cot`` = 1 / tan(angle), given: most calls
    find the flange off its rail, and tan was a sixth of a wheel's law."""
    if k <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    s = 1.0 if gap_y >= 0.0 else -1.0
    e = s * gap_y - clearance - gap_z * cot
    if e <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    sb = math.sin(angle)
    # de/d(gap_y, gap_z) = (s, -1/tan beta)
    return (-s * k * e, k * e * cot, -k, s * k * cot, s * k * cot, -k * cot * cot, k * e / sb,
            s * k / sb, -k * cot / sb, s)


@_jit
def flange(gap_y, gap_z, clearance, angle, k, out):
    v = _flange_force(gap_y, gap_z, clearance, angle, 1.0 / math.tan(angle), k)
    for j in range(10):
        out[j] = v[j]


def flange_constants(par) -> None:
    """Fill the derived constants of every row of ``par`` (n, N_PAR) from the others:
    PAR_COT = 1 / tan PAR_ANGLE (0 where the angle is not positive: no flange)."""
    angle = par[..., PAR_ANGLE]
    safe = np.where(angle > 0.0, angle, 1.0)
    par[..., PAR_COT] = np.where(angle > 0.0, 1.0 / np.tan(safe), 0.0)


@_jit
def _wheel_correction(gz, rz, gy, fx, fy, spin, p, tread):
    """:func:`wheel_law` at the observations gap_z, its rate, gap_y, Fx, Fy and the spin
    moment of a wheel of constants ``p`` (its row of ``par`` as a tuple: a tuple is a value,
    where an array argument would be reference-counted at every evaluation):
    the correction (z, y, x) and J's rows z, y, x (each over the observations, in their order),
    as a tuple (cz, cy, cx, Jz, Jy, Jx)."""
    cz_, cy_, cx_ = 0.0, 0.0, 0.0
    # J's entries (row: correction z, y, x; column: the observation)
    zgz = zrz = zgy = zfy = 0.0
    ygz = yrz = ygy = yfx = yfy = 0.0
    xgz = xrz = xfx = xfy = xsp = 0.0
    kz, cz, G, mu = p[PAR_KZ], p[PAR_CZ], p[PAR_G], p[PAR_MU]
    if tread:
        delta = -gz
        # normal force of the tread and its derivatives by gap_z and its rate
        if G > 0.0:
            P, dP = hertz(delta, G)
            cz_ = P - kz * delta
            zgz = kz - dP
            normal, dn_dgz = P, -dP
        else:
            normal, dn_dgz = kz * delta, -kz
        normal -= cz * rz
        dn_drz = -cz
        if normal < 0.0:
            normal, dn_dgz, dn_drz = 0.0, 0.0, 0.0
        if mu > 0.0:
            # the saturated pair and its derivatives; correction F_sat - F_lin along the
            # longitudinal and lateral rows
            sx, sy, dxx, dxy, dyx, dyy, dxl, dyl = _saturated(fx, fy, mu * normal)
            cx_ = sx - fx
            cy_ = sy - fy
            xfx = dxx - 1.0
            xfy = dxy
            yfx = dyx
            yfy = dyy - 1.0
            xgz = dxl * mu * dn_dgz
            xrz = dxl * mu * dn_drz
            ygz = dyl * mu * dn_dgz
            yrz = dyl * mu * dn_drz
        if (normal <= 0.0 or delta <= 0.0) and p[PAR_SEPARATES] != 0.0:
            # lifted (lifted_by_law's test): the correction takes away every force of its
            # linear contact, normal spring and damper, lateral spring, creep forces and spin
            # moment, so the wheel carries none
            ky = p[PAR_KY]
            zgz = zrz = zgy = zfy = 0.0
            ygz = yrz = ygy = yfx = yfy = 0.0
            xgz = xrz = xfx = xfy = xsp = 0.0
            cz_ = kz * gz + cz * rz
            zgz, zrz = kz, cz
            cy_ = ky * gy - fy
            ygy, yfy = ky, -1.0
            cx_ = -fx - spin
            xfx, xsp = -1.0, -1.0
    kf = p[PAR_KF]
    if kf > 0.0:
        beta = p[PAR_ANGLE]
        (fy_f, fz_f, dy_gy, dy_gz, dz_gy, dz_gz, nf, dnf_dgy, dnf_dgz,
         s) = _flange_force(gy, gz, p[PAR_CLEARANCE], beta, p[PAR_COT], kf)
        if s != 0.0:
            cy_ += fy_f
            cz_ += fz_f
            ygy += dy_gy
            ygz += dy_gz
            zgy += dz_gy
            zgz += dz_gz
            if mu > 0.0:
                # the linear lateral creep force along the face, upward: T_lin = Fy s cos beta,
                # saturated at mu N_f, acting along (s cos beta, sin beta)
                cb, sn = math.cos(beta), math.sin(beta)
                t_lin = fy * s * cb
                limit = mu * nf
                t_abs = abs(t_lin)
                if t_abs > 0.0:
                    g, dg = she_scale(t_abs / limit)
                    T = t_lin * g
                    dT_dt = g + t_abs / limit * dg
                    dT_dl = -t_lin * dg * t_abs / (limit * limit)
                else:
                    T, dT_dt, dT_dl = 0.0, 1.0, 0.0
                dT_dfy = dT_dt * s * cb
                dT_dgy = dT_dl * mu * dnf_dgy
                dT_dgz = dT_dl * mu * dnf_dgz
                cy_ += s * cb * T
                cz_ += sn * T
                yfy += s * cb * dT_dfy
                ygy += s * cb * dT_dgy
                ygz += s * cb * dT_dgz
                zfy += sn * dT_dfy
                zgy += sn * dT_dgy
                zgz += sn * dT_dgz
    return (cz_, cy_, cx_, (zgz, zrz, zgy, 0.0, zfy, 0.0), (ygz, yrz, ygy, yfx, yfy, 0.0),
            (xgz, xrz, 0.0, xfx, xfy, xsp))


@_jit
def wheel_law(obs, par, tread, c, J):
    out = _wheel_correction(obs[OBS_GAP_Z], obs[OBS_RATE_Z], obs[OBS_GAP_Y], obs[OBS_FX],
                            obs[OBS_FY], obs[OBS_SPIN],
                            (par[0], par[1], par[2], par[3], par[4], par[5], par[6], par[7],
                             par[8], par[9]), tread)
    c[CORR_Z], c[CORR_Y], c[CORR_X] = out[0], out[1], out[2]
    for b in range(N_OBS):
        J[CORR_Z, b] = out[3][b]
        J[CORR_Y, b] = out[4][b]
        J[CORR_X, b] = out[5][b]


_NEGLIGIBLE = 1e-10  # multipliers of Newton's matrix (dimensionless) treated as zero


@_jit
def _solve_in_place(A, b, bounds, nb, scale, merged):
    """Solve the diagonal blocks of A x = b by Gaussian elimination with partial pivoting,
    overwriting them and leaving x in b (no allocation: in the step loop).  Block k spans the
    rows and columns scale * bounds[k] to scale * bounds[k + 1], k < nb; with ``merged`` one
    block spans scale * bounds[0] to scale * bounds[nb].  One call for all blocks: each call
    counts a reference to A and b atomically.  Returns False for a singular block (a zero
    pivot).

    Multipliers below :data:`_NEGLIGIBLE` are skipped: Newton's matrix I - J_law J_o of a
    unit couples the wheels of one bogie by 1e-7 and those of different bogies by 1e-12, and
    dropping those changes the Newton step by less than they are (the iteration still stops
    on the exact residual); the elimination then works bogie by bogie."""
    for g in range(1 if merged else nb):
        r0 = scale * bounds[0 if merged else g]
        r1 = scale * bounds[nb if merged else g + 1]
        for k in range(r0, r1):
            p, big = k, abs(A[k, k])
            for i in range(k + 1, r1):
                if abs(A[i, k]) > big:
                    p, big = i, abs(A[i, k])
            if not big > 0.0:
                return False
            if p != k:
                for j in range(k, r1):
                    A[k, j], A[p, j] = A[p, j], A[k, j]
                b[k], b[p] = b[p], b[k]
            inv = 1.0 / A[k, k]
            for i in range(k + 1, r1):
                f = A[i, k] * inv
                if abs(f) > _NEGLIGIBLE:
                    for j in range(k + 1, r1):
                        A[i, j] -= f * A[k, j]
                    b[i] -= f * b[k]
        for k in range(r1 - 1, r0 - 1, -1):
            acc = b[k]
            for j in range(k + 1, r1):
                acc -= A[k, j] * b[j]
            b[k] = acc / A[k, k]
    return True


@_jit
def solve_unit(nw, t, obs0, Jo, par, tread, blocks, nb, c, dc, tol, max_it, obs, phi, Jphi,
               A, R):
    """Newton's method on the corrections of one vehicle unit with its rails held: the
    corrections ``c + dc`` that equal the law of the observations they produce,
    ``obs = obs0 + Jo[t] dc`` (``obs0``: the observations at ``c``; ``Jo[t]``: their response
    to the corrections through the unit's condensed step).  ``nw`` wheels; the unit's tables
    are row ``t`` of ``Jo``, ``par`` (., nw, N_PAR), ``tread`` (., nw) its treads' contact and
    ``blocks``: the wheels' ``nb`` groups (wheel indices blocks[t, k]:blocks[t, k + 1], from 0
    to nw; :func:`wheel_blocks`), whole with the row rather than as views, which numba would
    count at each call.  ``tol`` [N] on the residual.
    Writes dc, returns the residual max|c - law(obs0)| at the start [N] and the Newton
    iterations done (``max_it``: not converged).  obs, phi, Jphi (N_CORR nw, N_OBS), A, R:
    scratch.

    Each iteration solves first group by group, with Newton's matrix I - J_law J_o reduced to
    its blocks: the wheels of a wheelset couple fully through its lateral, yaw and spin
    freedoms, those of a bogie's two wheelsets by 1e-5, of different bogies by 1e-11, so the
    blocks converge as fast as the whole matrix at a fraction of its cost; the residual is
    always that of the whole unit (every wheel's law at the observations of all the
    corrections).  Should the residual not fall to a quarter in an iteration, the remaining
    ones take the whole matrix.  Newton's matrix is formed only when the residual is above
    the tolerance (the last pass of a step only evaluates the law)."""
    nc = N_CORR * nw
    no = N_OBS * nw
    for a in range(nc):
        dc[a] = 0.0
    resid0 = 0.0
    whole = False
    previous = 0.0
    for it in range(max_it):
        for k in range(no):
            acc = obs0[k]
            if it > 0:
                for b in range(nc):
                    acc += Jo[t, k, b] * dc[b]
            obs[k] = acc
        res = 0.0
        for i in range(nw):
            r0 = N_CORR * i
            o = N_OBS * i
            cz, cy, cx, jz, jy, jx = _wheel_correction(
                obs[o + OBS_GAP_Z], obs[o + OBS_RATE_Z], obs[o + OBS_GAP_Y], obs[o + OBS_FX],
                obs[o + OBS_FY], obs[o + OBS_SPIN],
                (par[t, i, 0], par[t, i, 1], par[t, i, 2], par[t, i, 3], par[t, i, 4],
                 par[t, i, 5], par[t, i, 6], par[t, i, 7], par[t, i, 8], par[t, i, 9]),
                tread[t, i])
            phi[r0 + CORR_Z], phi[r0 + CORR_Y], phi[r0 + CORR_X] = cz, cy, cx
            for b in range(N_OBS):
                Jphi[r0 + CORR_Z, b] = jz[b]
                Jphi[r0 + CORR_Y, b] = jy[b]
                Jphi[r0 + CORR_X, b] = jx[b]
            for row in range(r0, r0 + N_CORR):
                R[row] = c[row] + dc[row] - phi[row]
                res = max(res, abs(R[row]))
        if it == 0:
            resid0 = res
        if res <= tol:
            return resid0, it
        if not whole and it > 0 and res > 0.25 * previous:
            whole = True  # the wheels couple more than the blocks allow: the whole matrix
        previous = res
        for k in range(1 if whole else nb):
            w0, w1 = (0, nw) if whole else (blocks[t, k], blocks[t, k + 1])
            b0, b1 = N_CORR * w0, N_CORR * w1
            # d R / d dc = I - Jphi Jo over the group's columns (most of Jphi is zero)
            for i in range(w0, w1):
                for row in range(N_CORR * i, N_CORR * i + N_CORR):
                    for b in range(b0, b1):
                        A[row, b] = 0.0
                    for o in range(N_OBS):
                        j = Jphi[row, o]
                        if j != 0.0:
                            ko = N_OBS * i + o
                            for b in range(b0, b1):
                                A[row, b] -= j * Jo[t, ko, b]
                    A[row, row] += 1.0
        if not _solve_in_place(A, R, blocks[t], nb, N_CORR, whole):
            return resid0, max_it  # a singular Newton matrix: not converged
        for a in range(nc):
            dc[a] -= R[a]
    return resid0, max_it


@_jit
def accept_law_change(res_pass, dc_pass, dc_prev, tol, law_tol):
    """Whether a step may keep a pass's corrections without coupling the bridge again.

    After a pass, each unit's corrections moved by dc (Newton's method with its rails held);
    the bridge's answer to them would move the rails and leave a law residual of about
    rho |dc|, rho = this pass's residual / the previous pass's change (the bridge's compliance
    against the wheels', 1e-4 to 1e-3).  The changes are kept as they are when both
    tolerances hold without that answer: the rail forces move by at most ``tol`` (the
    wheel-rail loop's tolerance) of the wheel load, and rho |dc| is a tenth of ``law_tol``.
    All arguments relative to a unit's largest static wheel load; ``dc_prev`` 0 (the first
    pass): never."""
    if dc_prev <= 0.0:
        return False
    return dc_pass <= tol and res_pass / dc_prev * dc_pass <= 0.1 * law_tol


def wheel_blocks(Jo, nw: int, coupling: float = 1e-3):
    """The groups of wheels whose corrections :func:`solve_unit` solves together: contiguous
    index ranges, as boundaries [0, ..., nw] (int64), such that two wheels in different
    groups couple through ``Jo`` (N_OBS nw, N_CORR nw) by less than ``coupling`` times each
    wheel's response to its own corrections (the wheels of a wheelset fall into one group).
    Plain NumPy (set-up, not the step loop)."""
    if nw == 0:
        return np.zeros(1, dtype=np.int64)
    J = np.abs(np.asarray(Jo, dtype=float)[:N_OBS * nw, :N_CORR * nw])
    S = J.reshape(nw, N_OBS, nw, N_CORR).max(axis=(1, 3))  # S[i, j]: obs of i, corr of j
    own = np.maximum(np.diag(S), np.finfo(float).tiny)
    strong = (S > coupling * own[:, None]) | (S.T > coupling * own[None, :])
    bounds, i = [0], 0
    while i < nw:
        end = i
        k = i
        while k <= end:  # (a group grows to the last wheel any of its wheels couples to)
            end = max(end, int(np.flatnonzero(strong[k]).max(initial=k)))
            k += 1
        bounds.append(end + 1)
        i = end + 1
    return np.array(bounds, dtype=np.int64)
