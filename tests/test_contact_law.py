"""The nonlinear wheel-rail contact law (vbi3d.solve.contact_law) and its use in runs, against
independent answers.

* The law's functions: closed forms (Hertz's P = (delta/G)^(3/2), Shen, Hedrick & Elkins'
  cubic in Johnson & Vermeulen's form) and their derivatives against central differences;
  Newton's method on a unit (solve_unit) against the law evaluated afresh.
* Creep saturation: the force-creepage curve of a Hertz contact (Kalker's f22 of its ellipse)
  has Kalker's slope at zero creepage and saturates at mu Q (Shen, Hedrick & Elkins 1983).
* Flange climb: one wheel pressed against its flange by Y, loaded by Q, integrated in time on
  the law, climbs just above Nadal's (1908) Y/Q and stays down just below it.
* In runs on point contacts (no track structure): each wheel's compression is Hertz's
  G Q^(2/3) at rest and over a dip (the linearised contact's is 2/3 of it), and the energy of
  an undamped car set bouncing on its Hertz contacts does not grow.
* Rail-following wheelsets (no wheelset DOFs, 3D and 2D): a wheel load in tension is a lift,
  and the lift checks fail.
"""

import dataclasses
import math

import numpy as np
import pytest
from dips import CosineDip as Dip

import vbi3d
from vbi3d.config import load_toml
from vbi3d.scenario import Scenario
from vbi3d.solve import contact_law as law
from vbi3d.solve.engine import integrate
from vbi3d.solve.result import build_result
from vbi3d.solve.system import TrainRun, build_system
from vbi3d.vehicle import Train, build_vehicle, find_model
from vbi3d.vehicle.contact import creep_coefficients, hertz_ellipse, nadal_limit

Q0 = 80e3  # a wheel load [N]
G_HERTZ = 4.8e-8  # a Hertz constant [m/N^(2/3)] (a 0.46 m wheel on a 0.3 m rail head)


def central(f, x, h):
    """Central difference of f at x with step h (error h^2 f'''/6)."""
    return (f(x + h) - f(x - h)) / (2 * h)


# ----------------------------------------------------------------------------------------------
# the law's functions
# ----------------------------------------------------------------------------------------------
def test_hertz_force_and_tangent():
    """P = (delta/G)^(3/2) and dP/d delta = 3/(2 G) (delta/G)^(1/2) to round-off; the tangent
    against a central difference (relative step 1e-4: truncation 1e-9, round-off 1e-12);
    one-sided: no force and no stiffness for delta <= 0."""
    for delta in (1e-6, 5e-5, 1e-4):
        P, dP = law.hertz(delta, G_HERTZ)
        assert P == pytest.approx((delta / G_HERTZ) ** 1.5, rel=1e-13)
        assert dP == pytest.approx(1.5 / G_HERTZ * (delta / G_HERTZ) ** 0.5, rel=1e-13)
        fd = central(lambda d: law.hertz(d, G_HERTZ)[0], delta, 1e-4 * delta)
        assert dP == pytest.approx(fd, rel=1e-8)
        # delta = G P^(2/3) inverts it
        assert G_HERTZ * P ** (2 / 3) == pytest.approx(delta, rel=1e-13)
    assert law.hertz(0.0, G_HERTZ) == (0.0, 0.0)
    assert law.hertz(-1e-5, G_HERTZ) == (0.0, 0.0)


def test_she_scale_is_johnson_vermeulens_cubic():
    """beta g(beta) = 3 (1 - (1 - beta/3)^3) / 3 (Johnson & Vermeulen 1964, the form Shen,
    Hedrick & Elkins 1983 take) below beta = 3, and 1 beyond: slope 1 at 0, joined at beta = 3
    with value 1 and zero slope (g and beta g are C1 there); g' against central differences."""
    for beta in np.linspace(0.01, 6.0, 37):
        g, dg = law.she_scale(beta)
        u = min(beta / 3.0, 1.0)
        assert beta * g == pytest.approx(1.0 - (1.0 - u) ** 3, rel=1e-13)
        if abs(beta - 3.0) > 1e-3:
            assert dg == pytest.approx(central(lambda b: law.she_scale(b)[0], beta, 1e-5),
                                       rel=1e-7, abs=1e-12)
    below, above = law.she_scale(3.0 - 1e-12), law.she_scale(3.0)
    assert below[0] == pytest.approx(above[0], abs=1e-12)
    assert below[1] == pytest.approx(above[1], abs=1e-12)  # -1/9 on both sides
    # d(beta g)/d beta = g + beta g' -> 1 at 0 (Kalker's slope), 0 at 3 (saturation)
    g, dg = law.she_scale(1e-9)
    assert g + 1e-9 * dg == pytest.approx(1.0, abs=1e-8)
    g, dg = law.she_scale(3.0 - 1e-9)
    assert g + 3.0 * dg == pytest.approx(0.0, abs=1e-8)


@pytest.mark.parametrize("fx, fy", [(3e3, -4e3), (-2e4, 1e4), (1e4, 5e4), (0.0, 2e4)])
def test_saturate_against_closed_form_and_central_differences(fx, fy):
    """The pair keeps the linear force's direction and has the resultant mu N beta g(beta);
    the eight derivatives against central differences (step 1e-3 N on forces of 1e3-1e5 N:
    truncation below 1e-9 relative)."""
    limit = 0.36 * Q0
    out = np.zeros(8)
    law.saturate(fx, fy, limit, out)
    f = math.hypot(fx, fy)
    beta = f / limit
    resultant = limit * (beta - beta**2 / 3 + beta**3 / 27) if beta < 3 else limit
    assert math.hypot(out[0], out[1]) == pytest.approx(resultant, rel=1e-13)
    assert out[0] * fy - out[1] * fx == pytest.approx(0.0, abs=1e-12 * f * f)  # parallel
    assert out[0] * fx + out[1] * fy > 0

    def pair(a, b, lim):
        o = np.zeros(8)
        law.saturate(a, b, lim, o)
        return o[:2].copy()

    h = 1e-3
    d_fx = central(lambda v: pair(v, fy, limit), fx, h)
    d_fy = central(lambda v: pair(fx, v, limit), fy, h)
    d_lim = central(lambda v: pair(fx, fy, v), limit, h)
    np.testing.assert_allclose([out[2], out[4]], d_fx, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose([out[3], out[5]], d_fy, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(out[6:8], d_lim, rtol=1e-6, atol=1e-9)


def test_saturate_at_zero_force_and_without_normal_load():
    """At zero creep force the slope is 1 (Kalker's linear law); a wheel with no normal load
    (limit <= 0) transmits nothing."""
    out = np.zeros(8)
    law.saturate(0.0, 0.0, 1e4, out)
    np.testing.assert_array_equal(out, [0, 0, 1, 0, 0, 1, 0, 0])
    for limit in (0.0, -5.0):
        law.saturate(3e3, 1e3, limit, out)
        np.testing.assert_array_equal(out, np.zeros(8))


@pytest.mark.parametrize("gap_y, gap_z", [(7e-3, -8e-5), (-6.5e-3, 1e-4), (9e-3, 2e-3)])
def test_flange_geometry_and_derivatives(gap_y, gap_z):
    """Past the clearance e0 the face at beta meets the wheel with the lateral penetration
    e = |gap_y| - e0 - gap_z / tan beta: lateral force -s k e, normal force k e / sin beta
    (its vertical part N cos beta); derivatives against central differences (step 1e-8 m on
    penetrations of 1e-3 m: truncation 1e-10, round-off 1e-8 relative)."""
    e0, beta, k = 5e-3, math.radians(70.0), 1.5e7
    out = np.zeros(10)
    law.flange(gap_y, gap_z, e0, beta, k, out)
    s = math.copysign(1.0, gap_y)
    e = s * gap_y - e0 - gap_z / math.tan(beta)
    assert e > 0 and out[9] == s
    N = k * e / math.sin(beta)
    np.testing.assert_allclose(out[[0, 1, 6]], [-s * N * math.sin(beta), N * math.cos(beta), N],
                               rtol=1e-12)

    def f(gy, gz):
        o = np.zeros(10)
        law.flange(gy, gz, e0, beta, k, o)
        return o[[0, 1, 6]].copy()

    h = 1e-8
    d_gy = central(lambda v: f(v, gap_z), gap_y, h)
    d_gz = central(lambda v: f(gap_y, v), gap_z, h)
    np.testing.assert_allclose(out[[2, 4, 7]], d_gy, rtol=1e-6)
    np.testing.assert_allclose(out[[3, 5, 8]], d_gz, rtol=1e-6)


def test_flange_apart_within_the_clearance():
    """Within the clearance (or with no flange stiffness) the flange carries nothing; a wheel
    that rises by dz and moves out by dz / tan beta keeps its penetration (it climbs the face)."""
    e0, beta, k = 5e-3, math.radians(70.0), 1.5e7
    out = np.zeros(10)
    for gy in (0.0, 4.9e-3, -4.9e-3):
        law.flange(gy, 0.0, e0, beta, k, out)
        np.testing.assert_array_equal(out, np.zeros(10))
    law.flange(8e-3, 0.0, e0, beta, 0.0, out)
    np.testing.assert_array_equal(out, np.zeros(10))
    law.flange(8e-3, 0.0, e0, beta, k, out)
    first = out.copy()
    dz = 3e-3
    law.flange(8e-3 + dz / math.tan(beta), dz, e0, beta, k, out)
    np.testing.assert_allclose(out[[0, 1, 6]], first[[0, 1, 6]], rtol=1e-12)


def _par(*, G=G_HERTZ, mu=0.36, kf=1.5e7):
    p = np.zeros(law.N_PAR)
    p[law.PAR_KZ] = 1.5 / G_HERTZ * Q0 ** (1 / 3)  # the tangent at Q0
    p[law.PAR_CZ] = 2e4
    p[law.PAR_G] = G
    p[law.PAR_MU] = mu
    p[law.PAR_KF] = kf
    p[law.PAR_CLEARANCE] = 5e-3
    p[law.PAR_ANGLE] = math.radians(70.0)
    law.flange_constants(p)
    return p


DELTA0 = G_HERTZ * Q0 ** (2 / 3)  # the static compression at Q0 [m]
# (gap_z, rate_z, gap_y, Fx, Fy, spin): tread only, below and beyond saturation; on the flange
# (either side), pressed and climbing; the tread lifted with the flange on; above the rail and
# approaching it with the tread closed in the matrices (the law lifts it where it separates)
STATES = [
    ((2e-4, -0.01, 1e-3, 4e3, -6e3, 2e3), True),
    ((-DELTA0, 0.01, 1e-3, 4e3, -6e3, 2e3), True),
    ((-DELTA0, 0.01, 1e-3, 4e3, -6e3), True),
    ((-1.3 * DELTA0, -0.02, -2e-3, -3e4, 9e4), True),
    ((-0.5 * DELTA0, 0.0, 6.5e-3, 1e3, 2e4), True),
    ((-DELTA0, 0.05, -7e-3, 2e3, -1e5), True),
    ((-0.8 * DELTA0, 0.0, -6e-3, 5e3, 1e3), True),
    ((1e-3, 0.0, 8e-3, 1e3, 3e4), False),
    ((-DELTA0, 0.0, 1e-3, 4e3, -6e3), False),
]


def _law(obs, par, tread):
    """c, J of one wheel; ``obs`` without its spin moment (the last) read as 0."""
    c, J = np.zeros(law.N_CORR), np.zeros((law.N_CORR, law.N_OBS))
    full = np.zeros(law.N_OBS)
    full[:len(obs)] = obs
    law.wheel_law(full, par, tread, c, J)
    return c, J


def _rows(*wheels):
    """The observations of wheels, each given from its first (the rest 0), end to end."""
    out = np.zeros(law.N_OBS * len(wheels))
    for i, obs in enumerate(wheels):
        out[law.N_OBS * i:law.N_OBS * i + len(obs)] = obs
    return out


@pytest.mark.parametrize("separates", [0.0, 1.0])
@pytest.mark.parametrize("obs, tread", STATES)
def test_wheel_law_jacobian_against_central_differences(obs, tread, separates):
    """J = dc/dobs of wheel_law by central differences in each observation (steps 1e-6 of
    each one's scale: 1e-10 m on gaps, 1e-8 m/s on the rate, 1e-1 N on forces; truncation and
    round-off below 1e-6 relative; the tolerance 1e-5 entrywise), with the law lifting the
    wheel itself and not (contact_law, "Lifting")."""
    par = _par()
    par[law.PAR_KY] = 5e3
    par[law.PAR_CZ] = 1e4
    par[law.PAR_SEPARATES] = separates
    obs = list(obs) + [0.0] * (law.N_OBS - len(obs))
    c, J = _law(obs, par, tread)
    steps = [1e-10, 1e-8, 1e-10, 1e-1, 1e-1, 1e-1]
    fd = np.empty_like(J)
    for b, h in enumerate(steps):
        plus, minus = list(obs), list(obs)
        plus[b] += h
        minus[b] -= h
        fd[:, b] = (_law(plus, par, tread)[0] - _law(minus, par, tread)[0]) / (2 * h)
    np.testing.assert_allclose(J, fd, rtol=1e-5, atol=0)  # entrywise: zeros are exact


def test_wheel_law_is_the_full_hertz_and_saturated_creep_on_the_tread():
    """On the tread within the clearance, the linear force plus the correction is Hertz's
    (delta/G)^(3/2) vertically and the saturated creep pair along the rail; with G = 0 (the
    linear normal contact) and mu = 0 (linear creep) there is no correction."""
    par = _par()
    kz = par[law.PAR_KZ]
    delta, fx, fy = 1.2 * DELTA0, 2e4, -3e4
    c, _ = _law((-delta, 0.0, 0.0, fx, fy), par, True)
    P = (delta / G_HERTZ) ** 1.5
    assert kz * delta + c[law.CORR_Z] == pytest.approx(P, rel=1e-12)
    beta = math.hypot(fx, fy) / (0.36 * P)
    scale = 1 - beta / 3 + beta**2 / 27
    np.testing.assert_allclose([fx + c[law.CORR_X], fy + c[law.CORR_Y]],
                               [fx * scale, fy * scale], rtol=1e-12)
    c, J = _law((-delta, 0.0, 0.0, fx, fy), _par(G=0.0, mu=0.0), True)
    assert not c.any() and not J.any()


def test_solve_unit_finds_the_fixed_point_of_the_law():
    """Two wheels coupled through a unit's response Jo (observations move by Jo dc): Newton's
    method returns dc with c + dc = law(obs0 + Jo dc), checked here by evaluating the law
    afresh (1e-6 N on forces of 1e4-1e5 N: the tolerance asked), in a few iterations (Newton on
    a smooth law: quadratic)."""
    rng = np.random.default_rng(7)
    nw = 2
    par = np.array([_par(), _par()])
    obs0 = _rows([-1.1 * DELTA0, 0.01, 6.2e-3, 2e3, 1.5e4], [-0.9 * DELTA0, -0.01, -1e-3, -4e3, 3e4])
    # the wheel's own compliance dominates (a wheel on its Hertz spring), the rest couples
    Jo = np.zeros((law.N_OBS * nw, law.N_CORR * nw))
    for i in range(nw):
        o, c = law.N_OBS * i, law.N_CORR * i
        Jo[o + law.OBS_GAP_Z, c + law.CORR_Z] = 0.3 / par[i, law.PAR_KZ]
        Jo[o + law.OBS_GAP_Y, c + law.CORR_Y] = 2e-8
        Jo[o + law.OBS_FY, c + law.CORR_Y] = -0.2
    Jo += 1e-10 * rng.standard_normal(Jo.shape) * (np.abs(Jo).max(axis=1, keepdims=True) > 0)
    c0 = np.zeros(law.N_CORR * nw)
    tread = np.ones(nw, dtype=np.bool_)
    nc, no = law.N_CORR * nw, law.N_OBS * nw
    dc, obs, phi = np.zeros(nc), np.zeros(no), np.zeros(nc)
    blocks = law.wheel_blocks(Jo, nw)
    assert blocks.tolist() == [0, 1, 2]  # (coupled by 1e-10: each wheel its own group)
    resid0, its = law.solve_unit(nw, 0, obs0, Jo[None], par[None], tread[None], blocks[None],
                                 len(blocks) - 1, c0, dc, 1e-6, 30, obs,
                                 phi, np.zeros((nc, law.N_OBS)), np.zeros((nc, nc)),
                                 np.zeros(nc))
    assert resid0 > 1e3 and 1 <= its <= 8
    after = obs0 + Jo @ dc
    for i in range(nw):
        c, _ = _law(after[law.N_OBS * i:law.N_OBS * (i + 1)], par[i], True)
        np.testing.assert_allclose(c0[law.N_CORR * i:law.N_CORR * (i + 1)]
                                   + dc[law.N_CORR * i:law.N_CORR * (i + 1)], c, atol=1e-6)


@pytest.mark.parametrize("grouped", [False, True])
def test_solve_unit_with_strongly_coupled_wheels_takes_the_whole_matrix(grouped):
    """Wheels whose corrections move each other's creep forces four times as much as their own,
    with the creep saturating.  Solved wheel by wheel (grouped=False), Newton stalls (the
    residual falls by less than 4 in an iteration) and the iteration goes on with the whole
    matrix; wheel_blocks puts the two wheels in one group (grouped=True).  Either way the
    fixed point c + dc = law(obs0 + Jo dc) is reached, checked afresh to the tolerance asked
    (1e-6 N)."""
    nw = 2
    par = np.array([_par(), _par()])
    obs0 = _rows([-1.1 * DELTA0, 0.0, 1e-3, 0.0, 3e4], [-0.9 * DELTA0, 0.0, -1e-3, 0.0, -3e4])
    Jo = np.zeros((law.N_OBS * nw, law.N_CORR * nw))
    for i in range(nw):
        o, c, other = law.N_OBS * i, law.N_CORR * i, law.N_CORR * (1 - i)
        Jo[o + law.OBS_GAP_Z, c + law.CORR_Z] = 0.3 / par[i, law.PAR_KZ]
        Jo[o + law.OBS_FY, c + law.CORR_Y] = -0.2
        Jo[o + law.OBS_FY, other + law.CORR_Y] = -0.8
    nc, no = law.N_CORR * nw, law.N_OBS * nw
    dc = np.zeros(nc)
    blocks = law.wheel_blocks(Jo, nw) if grouped else np.arange(nw + 1)
    assert blocks.tolist() == ([0, 2] if grouped else [0, 1, 2])
    _, its = law.solve_unit(nw, 0, obs0, Jo[None], par[None], np.ones((1, nw), dtype=np.bool_),
                            blocks[None], len(blocks) - 1, np.zeros(nc), dc, 1e-6, 30,
                            np.zeros(no), np.zeros(nc),
                            np.zeros((nc, law.N_OBS)), np.zeros((nc, nc)),
                            np.zeros(nc))
    assert 1 <= its < 30
    after = obs0 + Jo @ dc
    for i in range(nw):
        c, _ = _law(after[law.N_OBS * i:law.N_OBS * (i + 1)], par[i], True)
        np.testing.assert_allclose(dc[law.N_CORR * i:law.N_CORR * (i + 1)], c, atol=1e-6)


# ----------------------------------------------------------------------------------------------
# creep saturation on a Hertz contact
# ----------------------------------------------------------------------------------------------
def test_creep_curve_of_a_hertz_contact():
    """A 0.46 m wheel on a UIC 60 head (0.3 m) under 80 kN: the law's lateral force of the
    creepage xi, Kalker's -f22 xi saturated, follows Shen, Hedrick & Elkins' curve

        F / (mu Q) = beta - beta^2/3 + beta^3/27 (beta < 3), 1 beyond, beta = f22 |xi| / (mu Q):

    its slope at zero creepage is Kalker's f22 (within 1e-4 at beta = 3e-4: the curve's
    -2 beta/3 bend), it reaches mu Q exactly at beta = 3 and stays there, is odd in xi and rises
    monotonically (to round-off, 1e-9 mu Q, on the plateau).  The law works on the tread's normal force: Hertz's at the compression
    G Q^(2/3), so the bound is mu Q to the law's round-off."""
    mu = 0.36
    ell = hertz_ellipse(Q0, 0.46, 0.3)
    f22 = creep_coefficients(ell)["f22"]
    assert 5e6 < f22 < 2e7  # Kalker's coefficient of a real wheel (about 10 MN)
    par = _par(G=ell.G, mu=mu, kf=0.0)
    par[law.PAR_CZ] = 0.0
    delta = ell.G * Q0 ** (2 / 3)

    def lateral(xi):
        fy = -f22 * xi
        c, _ = _law((-delta, 0.0, 0.0, 0.0, fy), par, True)
        return fy + c[law.CORR_Y]

    xi_sat = 3 * mu * Q0 / f22  # beta = 3
    xis = np.linspace(0.0, 2 * xi_sat, 201)
    force = np.array([lateral(x) for x in xis])
    beta = f22 * xis / (mu * Q0)
    she = -mu * Q0 * np.where(beta < 3, beta - beta**2 / 3 + beta**3 / 27, 1.0)
    np.testing.assert_allclose(force, she, rtol=1e-11, atol=1e-9 * mu * Q0)
    small = 1e-4 * xi_sat
    assert -lateral(small) / small == pytest.approx(f22, rel=1e-4)
    assert lateral(xi_sat) == pytest.approx(-mu * Q0, rel=1e-12)
    assert lateral(10 * xi_sat) == pytest.approx(-mu * Q0, rel=1e-12)
    assert lateral(-0.5 * xi_sat) == pytest.approx(-lateral(0.5 * xi_sat), rel=1e-13)
    rise = np.diff(-force)
    assert rise.min() >= -1e-9 * mu * Q0 and np.all(rise[beta[1:] < 2.9] > 0)


# ----------------------------------------------------------------------------------------------
# flange climb
# ----------------------------------------------------------------------------------------------
def _pressed_wheel(yq: float, creep: float, t_ramp=0.5, t_hold=0.2, dt=4e-5):
    """One wheel (lateral y, vertical z; mass 1000 kg) loaded by Q = 80 kN and pressed
    towards its flange (+y) by Y = yq Q, ramped up over ``t_ramp`` and held, on the law's
    contact: the tread's linear spring and damper plus the correction (Hertz), its creep force
    ``creep`` [N] (the linear one of a fixed angle of attack, saturated by the law) and the
    flange.  A lateral damper (7e4 N s/m to ground, 0.3 of critical on the flange) settles
    the sway; the slow ramp keeps the wheel from being thrown up the face.  Integrated by
    semi-implicit Euler (omega dt = 0.05 on the Hertz spring).  Returns the final
    (gap_z, gap_y) and the tread's normal force."""
    par = _par()
    par[law.PAR_CZ] = 2e5
    kz, cz = par[law.PAR_KZ], par[law.PAR_CZ]
    m, cy = 1000.0, 7e4
    gz, gy, vz, vy = -DELTA0, 0.0, 0.0, 0.0
    c, J = np.zeros(law.N_CORR), np.zeros((law.N_CORR, law.N_OBS))
    obs = np.zeros(law.N_OBS)
    normal = Q0
    for k in range(int(round((t_ramp + t_hold) / dt))):
        Y = yq * Q0 * min(k * dt / t_ramp, 1.0)
        tread = gz < 0.0
        obs[:5] = (gz, vz, gy, 0.0, creep)
        law.wheel_law(obs, par, tread, c, J)
        fz, fy = -Q0 + c[law.CORR_Z], Y - cy * vy + c[law.CORR_Y]
        if tread:  # the linear tread contact (the condensed matrices' part)
            fz += -kz * gz - cz * vz
            fy += creep
            normal = max(law.hertz(-gz, par[law.PAR_G])[0] - cz * vz, 0.0)
        else:
            normal = 0.0
        vz += fz / m * dt
        vy += fy / m * dt
        gz += vz * dt
        gy += vy * dt
    return gz, gy, normal


@pytest.mark.parametrize("creep, limit", [
    (100 * Q0, "nadal"),   # angle of attack: the flange's friction saturated upwards, mu N
    (0.0, "frictionless"),  # no creep: no tangential force on the face
])
def test_flange_climb_threshold_is_nadals(creep, limit):
    """Quasi-static balance of a wheel on its flange (face at beta = 70 deg, mu = 0.36) with
    the tangential force T = t N upwards along the face: the tread unloads, and the wheel
    climbs, at Y/Q = (tan beta - t) / (1 + t tan beta): Nadal's (1908) 1.20 with t = mu (a
    positive angle of attack saturating the creep), tan beta = 2.75 with t = 0.  At 2 % below
    the wheel stays on its tread, whose load is what the balance leaves it (Nadal's case:
    N_tread (1 + mu / nadal) = Q - Y / nadal, the tread's own saturated creep mu N_tread
    pushing too), within 1 % (the sway's residue, 0.1 % seen); at 2 % above it climbs: more
    than 5 mm up the face, still on it (its penetration unchanged)."""
    beta, mu = math.radians(70.0), 0.36
    threshold = nadal_limit(beta, mu) if limit == "nadal" else math.tan(beta)
    assert threshold == pytest.approx(1.2 if limit == "nadal" else 2.747, abs=5e-3)
    Y = 0.98 * threshold * Q0
    gz, gy, normal = _pressed_wheel(Y / Q0, creep)
    assert gz < 0.0
    t = mu if limit == "nadal" else 0.0
    expected = (Q0 - Y / threshold) / (1 + t / threshold)
    assert normal == pytest.approx(expected, rel=1e-2)
    gz, gy, normal = _pressed_wheel(1.02 * threshold, creep)
    assert gz > 5e-3 and normal == 0.0
    e = gy - 5e-3 - gz / math.tan(beta)  # the penetration: the wheel is still on the face
    assert 0.0 < e < 2e-2


# ----------------------------------------------------------------------------------------------
# in runs: point contacts on the deck
# ----------------------------------------------------------------------------------------------
BOX = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 4.0, "Iz_m4": 30.0, "J_m4": 10.0,
       "mass_kg_per_m": 2.0e4, "polar_mass_kgm2_per_m": 3.0e5}


def _ice3_27(contact_model: str, **overrides):
    params = dict(load_toml(find_model("ice3-trailer-car"))["parameters"],
                  contact_model=contact_model, **overrides)
    return build_vehicle("car27", params, dimension="3d", name=f"ice3-27-{contact_model}")


def _run(car, speed: float, *, dip=None, dt=1e-3, approach=2.0, damping=0.02, E=3.5e10,
         compiled=True):
    """The car over a 15 m span on point contacts (no track structure), at ``speed`` [m/s],
    over ``dip`` (or smooth rails)."""
    sc = Scenario.from_dict({
        "bridge": {"max_frequency_hz": 40.0, "damping_ratio": damping, "beam": {
            "spans_m": [15.0], "elements_per_span": 8, "section": dict(BOX, E_Pa=E)}},
        "track": [{"name": "T1", "structure": "none"}],
        "train": [{"speed_kmh": 100.0, "axle_positions_m": [0.0], "axle_loads_N": [1.0],
                   "track": "T1"}],
        "analysis": {"interaction": "vbi", "dimension": "3d", "dt_s": dt,
                     "free_vibration_s": 0.0, "approach_m": approach},
        "output": {"sections_m": [7.5], "section_names": ["mid"]},
    })
    track = sc.tracks[0] if dip is None else dataclasses.replace(sc.tracks[0], irregularity=dip)
    run = TrainRun(train=Train("car27", (car,)), track=track.name, speed=speed, name="t")
    sc = dataclasses.replace(sc, tracks=(track,), runs=(run,))
    if compiled:
        res = vbi3d.run(sc)
    else:  # the reference NumPy loop of engine.py
        system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
        res = build_result(system, integrate(system, compiled=False), sc)
    assert res.success, res.message
    return res


def _hertz_G(car) -> float:
    """Hertz's constant of the car's wheel (0.46 m, conical tread) on a UIC 60 head (0.3 m)
    under its static load, from the contact ellipse (vbi3d.vehicle.contact, tested against
    Johnson 1985 in test_contact_mechanics.py)."""
    q0 = car.static_axle_loads()[0] / 2
    return hertz_ellipse(q0, 0.46, 0.3).G


@pytest.mark.parametrize("compiled", [True, False])
def test_static_compression_is_hertzs(compiled):
    """At a crawl (10 m/s) over smooth rails every wheel carries its share of the car's weight
    (m g over its wheels; the bridge's deflection moves it by 0.3 %) with the compression
    delta = -gap = G Q^(2/3), from the first step on, within 1e-9 (7e-11 seen: the law's
    tolerance is 1e-10 of the wheel load); on the linearised contact (the tangent at Q0 of
    Hertz's law with the template's G) it is Q / k, 2/3 of Hertz's for the same G: more than
    20 % less here, so the test tells the two apart."""
    out = {}
    for model in ("nonlinear", "linear"):
        car = _ice3_27(model)
        res = _run(car, 10.0, compiled=compiled)
        q, gap = res["contact/vertical"], res["contact/gap"]
        mass = car.M.diagonal()[[car.index(n) for n in car.dof_names if n.endswith(".z")]]
        assert q[0].sum() == pytest.approx(9.81 * mass.sum(), rel=1e-9)
        assert q.min() > 0.99 * q.max()
        out[model] = (-gap, _hertz_G(car) * q ** (2 / 3))
    delta, hertz = out["nonlinear"]
    np.testing.assert_allclose(delta, hertz, rtol=1e-9)
    delta, hertz = out["linear"]
    assert np.all(np.abs(delta / hertz - 1) > 0.2)


@pytest.mark.parametrize("compiled", [True, False])
def test_compression_follows_hertz_over_a_dip(compiled):
    """At 200 km/h over a 2 mm dip 2 m long (the rail's acceleration jumps to
    V^2 (D/2) (2 pi/lam)^2 = 30 m/s2 at its start and rings the wheelsets on their Hertz
    contacts) the wheel loads swing from 0.2 to 2 times the static load without lifting;
    with no contact damping the load on the rail and the compression stay on Hertz's law
    Q = (delta/G)^(3/2) at every step, within 1e-8 of the static load (1e-10 seen: the
    law's tolerance), while the linearised contact strays from it by more than 10 % of the
    static load (42 %)."""
    err = {}
    for model in ("nonlinear", "linear"):
        car = _ice3_27(model)
        res = _run(car, 200 / 3.6, dip=Dip(5.0, 2.0, 0.002), dt=2e-4, compiled=compiled)
        q, gap, q0 = (res["contact/vertical"], res["contact/gap"],
                      res["contact/static_vertical"])
        assert not res["contact/lifted"].any()
        assert q.min() < 0.5 * q0.min() and q.max() > 1.5 * q0.max()
        hertz = (np.maximum(-gap, 0.0) / _hertz_G(car)) ** 1.5
        err[model] = np.abs(q - hertz).max() / q0.max()
    assert err["nonlinear"] < 1e-8
    assert err["linear"] > 0.1


UNDAMPED = {"c1z_Ns_m": 0.0, "c2z_Ns_m": 0.0, "c1y_Ns_m": 0.0, "c2y_Ns_m": 0.0,
            "c1x_Ns_m": 0.0, "contact_c_Ns_m": 0.0}


def _energy(res, car, hertz: bool):
    """Kinetic + elastic + gravitational energy of the car [J] on rigid smooth rails (r = 0):
    1/2 v M v + 1/2 u K u - g u over its free DOFs (K holds the linear contact springs), plus,
    on the nonlinear contact, Hertz's potential 2/5 delta^(5/2) / G^(3/2) in place of each
    wheel's 1/2 k delta^2.  Velocities by the trapezoidal rule of the accelerations from rest
    (Newmark's average acceleration: the loop's own)."""
    n, dt = car.n_dofs, float(res.time[1] - res.time[0])
    v = next(iter(res.vehicles.values()))
    u = np.stack([v["displacement"][k] for k in car.dof_names], axis=1)
    a = np.stack([v["acceleration"][k] for k in car.dof_names], axis=1)
    vel = np.concatenate([np.zeros((1, n)), np.cumsum(0.5 * dt * (a[1:] + a[:-1]), axis=0)])
    M, K = car.M.toarray()[:n, :n], car.K.toarray()[:n, :n]
    E = (0.5 * np.einsum("ti,ij,tj->t", vel, M, vel) + 0.5 * np.einsum("ti,ij,tj->t", u, K, u)
         - u @ np.asarray(car.gravity)[:n])
    if hertz:
        delta = np.maximum(-res["contact/gap"], 0.0)
        k = np.array([c.k for c in car.contacts if c.direction == "z"])
        E += (0.4 * delta**2.5 / _hertz_G(car) ** 1.5 - 0.5 * k * delta**2).sum(axis=1)
    return E


def test_contact_creates_no_energy():
    """An undamped car (no suspension or contact damping) set bouncing by a 2 mm dip 1 m long
    on the rigid approach (20 m/s; wheel loads down to 0.3 Q0, no lift), then running on
    smooth rigid rails: its energy stays constant until it reaches the deck.  On the
    linearised contact to 1e-7 of the energy the dip gave (Newmark's average acceleration
    conserves a linear system's energy exactly: this checks the bookkeeping); on the Hertz
    contact within 1e-3 (4e-5 seen: the trapezoidal rule on a stiffening spring errs by
    O((omega dt)^2) within each cycle, and does not accumulate), with no growth from the
    first to the last tenth of the window beyond that."""
    for model in ("linear", "nonlinear"):
        car = _ice3_27(model, **UNDAMPED)
        assert not car.C.toarray().any()
        res = _run(car, 20.0, dip=Dip(-58.0, 1.0, 0.002), dt=2e-4, approach=60.0)
        assert not res["contact/lifted"].any()
        E = _energy(res, car, hertz=model == "nonlinear")
        x = res["contact/x"]
        window = (x[:, -1] > -56.5) & (x[:, 0] < -0.5)  # all axles past the dip, off the deck
        assert window.sum() > 5000
        gained = E[window] - E[0]
        assert gained.mean() > 1.0  # J: the dip set the car bouncing
        tol = 1e-7 if model == "linear" else 1e-3
        assert np.ptp(gained) <= tol * gained.mean()
        tenth = len(gained) // 10
        assert gained[-tenth:].mean() <= gained[:tenth].mean() * (1 + tol)


# ----------------------------------------------------------------------------------------------
# rail-following wheelsets: a load in tension is a lift (the rest in test_contact_rail_following)
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("dimension", ["3d", "2d"])
def test_rail_following_tension_fails_the_lift_checks(dimension):
    """The ICE-3 trailer with wheelsets that follow the rail (``wheelsets = "rail"`` on the
    27-DOF template: the 15-DOF car; and the 2D car) over a 10 mm dip 2 m long at 200 km/h:
    the rail falls at up to 152 m/s2 and the wheel loads go into tension (Q0 - m_w a / 2 < 0,
    held to the closed form in test_contact_rail_following.py).  Each such sample is flagged
    lifted, and both the wheel-lift and the wheel-load check fail."""
    from vbi3d.post.checks import check_result

    params = dict(load_toml(find_model("ice3-trailer-car"))["parameters"], wheelsets="rail")
    car = build_vehicle("car27", params, dimension=dimension, name="ice3-rail")
    assert car.template == "car15" and not any(c.nonlinear for c in car.contacts)
    assert not any(n.startswith("ws") for n in car.dof_names)  # no wheelset DOFs
    sc = Scenario.from_dict({
        "bridge": {"max_frequency_hz": 40.0, "damping_ratio": 0.02, "beam": {
            "spans_m": [15.0], "elements_per_span": 8, "section": BOX}},
        "track": [{"name": "T1", "structure": "none"}],
        "train": [{"speed_kmh": 200.0, "axle_positions_m": [0.0], "axle_loads_N": [1.0],
                   "track": "T1"}],
        "analysis": {"interaction": "vbi", "dimension": dimension, "dt_s": 2e-4,
                     "free_vibration_s": 0.0, "approach_m": 2.0},
        "output": {"sections_m": [7.5], "section_names": ["mid"]},
    })
    track = dataclasses.replace(sc.tracks[0], irregularity=Dip(5.0, 2.0, 0.010))
    run = TrainRun(train=Train("car", (car,)), track=track.name, speed=200 / 3.6, name="t")
    res = vbi3d.run(dataclasses.replace(sc, tracks=(track,), runs=(run,)))
    assert res.success, res.message
    q = res["contact/vertical"]
    assert q.min() < -0.5 * res["contact/static_vertical"].max()
    np.testing.assert_array_equal(res["contact/lifted"], q < 0)
    rows = {r.name: r for r in check_result(res).rows}
    assert not rows["wheel lift"].passed
    tension = rows["wheel load in tension (lift)"]
    assert not tension.passed and tension.value == pytest.approx(q.min(), rel=1e-12)


def test_solve_unit_reports_a_singular_newton_matrix_as_not_converged():
    """A unit whose Newton matrix I - J_law Jo is singular (here Jo = J_law^-1 on the vertical
    row of one wheel) returns max_it, which the loops report as a law that did not converge,
    rather than raising or returning NaN."""
    par = np.array([_par(mu=0.0, kf=0.0)])
    delta = 1.5 * DELTA0
    _, J = _law((-delta, 0.0, 0.0, 0.0, 0.0), par[0], True)
    Jo = np.zeros((law.N_OBS, law.N_CORR))
    Jo[law.OBS_GAP_Z, law.CORR_Z] = 1.0 / J[law.CORR_Z, law.OBS_GAP_Z]
    obs0 = _rows([-delta])
    dc = np.zeros(law.N_CORR)
    _, its = law.solve_unit(1, 0, obs0, Jo[None], par[None], np.ones((1, 1), dtype=np.bool_),
                            np.arange(2)[None], 1, np.zeros(3), dc, 1e-6, 30,
                            np.zeros(law.N_OBS), np.zeros(3),
                            np.zeros((3, law.N_OBS)), np.zeros((3, 3)), np.zeros(3))
    assert its == 30 and np.all(np.isfinite(dc))


def test_wheel_blocks_are_the_wheelsets_of_a_car():
    """The groups Newton's method solves together on a real car (ICE 3 power car, 8 wheels):
    the two wheels of a wheelset couple fully through its lateral, yaw and spin freedoms (the
    creep forces of one respond to the other's corrections as to its own), wheelsets of a
    bogie by about 1e-5, so each wheelset is one group; and a stricter threshold than that
    coupling merges the bogie's wheelsets."""
    from vbi3d.solve.wheels import unit_law

    sc = Scenario.from_dict({
        "bridge": {"n_modes": 4, "beam": {"spans_m": [30.0], "elements_per_span": 8,
                                          "section": {"E_Pa": 3e10, "G_Pa": 1.2e10, "A_m2": 7.0,
                                                      "Iy_m4": 8.0, "Iz_m4": 30.0, "J_m4": 10.0,
                                                      "mass_kg_per_m": 2e4,
                                                      "polar_mass_kgm2_per_m": 3e5}}},
        "track": [{"name": "T1", "structure": "none"}],
        "train": [{"model": "ktx-power-car", "track": "T1", "speed_kmh": 200.0}],
        "analysis": {"dt_s": 1e-3, "free_vibration_s": 0.0},
    })
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    unit = system.units[0]
    laws, _, _, Jo, _, blocks = unit_law(unit, system.newmark.c[1])
    assert laws.n_wheels == 8
    assert blocks.tolist() == [0, 2, 4, 6, 8]
    assert law.wheel_blocks(Jo, 8, coupling=1e-7).tolist() == [0, 4, 8]
