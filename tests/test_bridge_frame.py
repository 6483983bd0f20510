"""3D frame bridge: frequencies, orthogonality and statics against closed-form answers."""

import numpy as np
import pytest

from vbi3d.bridge.frame import FrameBridge, element_matrices
from vbi3d.bridge.modal import ModalBridge, rayleigh_coefficients, rayleigh_damping
from vbi3d.bridge.section import Section, Spring, Support

SEC = Section(E=3.5e10, G=1.5e10, A=8.0, Iy=8.0, Iz=30.0, J=10.0, mass=2.0e4, polar_mass=3.0e5)
L = 32.0


def bending_f(n, EI, m=SEC.mass, span=L):
    return n**2 * np.pi / (2 * span**2) * np.sqrt(EI / m)


def torsion_f(n, span=L):
    return n / (2 * span) * np.sqrt(SEC.G * SEC.J / SEC.polar_mass)


def first_of_type(modes, kind, count):
    f = np.asarray(modes.frequencies)[np.array(modes.types) == kind]
    return f[:count]


@pytest.fixture(scope="module")
def span_modes():
    return FrameBridge.from_spans([L], SEC, elements_per_span=20).modes(n_modes=16)


def test_simply_supported_bending_frequencies(span_modes):
    # Cubic Hermite elements converge as h^4: 20 elements are far inside 0.5 % for n <= 3.
    for kind, EI in (("vertical", SEC.E * SEC.Iy), ("lateral", SEC.E * SEC.Iz)):
        f = first_of_type(span_modes, kind, 3)
        exact = bending_f(np.arange(1, 4), EI)
        np.testing.assert_allclose(f, exact, rtol=5e-3)


def test_simply_supported_torsion_frequencies(span_modes):
    # Linear torsion elements with consistent mass overestimate f_n by (k h)^2 / 24,
    # k h = n pi / N: 0.10 %, 0.41 %, 0.93 % for n = 1, 2, 3 with N = 20.  Modes 1-2 must be
    # within 0.5 %; mode 3 within its predicted error + 0.05 %.
    f = first_of_type(span_modes, "torsional", 3)
    exact = torsion_f(np.arange(1, 4))
    predicted = (np.arange(1, 4) * np.pi / 20) ** 2 / 24
    np.testing.assert_allclose(f[:2], exact[:2], rtol=5e-3)
    assert np.all(np.abs(f / exact - 1 - predicted) < 5e-4)
    # ... and halving h divides the error by 4 (second-order convergence).
    fine = FrameBridge.from_spans([L], SEC, elements_per_span=40).modes(n_modes=30)
    e20 = first_of_type(span_modes, "torsional", 3) / exact - 1
    e40 = first_of_type(fine, "torsional", 3) / exact - 1
    np.testing.assert_allclose(e20 / e40, 4.0, rtol=0.02)


def test_lumped_mass_also_converges():
    modes = FrameBridge.from_spans([L], SEC, elements_per_span=40, lumped_mass=True).modes(
        n_modes=10
    )
    f = first_of_type(modes, "vertical", 2)
    np.testing.assert_allclose(f, bending_f(np.arange(1, 3), SEC.E * SEC.Iy), rtol=5e-3)


def test_two_span_continuous_ratio():
    # Equal two-span continuous beam: mode 1 = single span (antisymmetric, node at the pier),
    # mode 2 = clamped-pinned span: (3.9266 / pi)^2 = 1.5625 times mode 1.
    modes = FrameBridge.from_spans([L, L], SEC, continuous=True, elements_per_span=20).modes(
        n_modes=12
    )
    f = first_of_type(modes, "vertical", 2)
    assert f[0] == pytest.approx(bending_f(1, SEC.E * SEC.Iy), rel=5e-3)
    assert f[1] / f[0] == pytest.approx((3.92660231 / np.pi) ** 2, rel=5e-3)


def test_spans_in_series_are_independent():
    modes = FrameBridge.from_spans([L, 2 * L], SEC, elements_per_span=20).modes(n_modes=8)
    f = first_of_type(modes, "vertical", 2)
    np.testing.assert_allclose(f, [bending_f(1, SEC.E * SEC.Iy, span=2 * L),
                                   bending_f(1, SEC.E * SEC.Iy, span=L)], rtol=5e-3)


def test_modes_are_mass_orthonormal():
    frame = FrameBridge.from_spans([L, L], SEC, continuous=True, elements_per_span=10)
    modes = frame.modes(n_modes=20)
    _, M = frame.assemble()
    K, _ = frame.assemble()
    P = modes.shapes
    np.testing.assert_allclose(P.T @ (M @ P), np.eye(20), atol=1e-9)
    np.testing.assert_allclose(P.T @ (K @ P), np.diag((2 * np.pi * modes.frequencies) ** 2),
                               rtol=1e-7, atol=1e-6)


def test_energy_shares_sum_to_one(span_modes):
    total = sum(span_modes.energy.values())
    np.testing.assert_allclose(total, 1.0, atol=1e-9)


def test_static_point_load_matches_beam_theory():
    frame = FrameBridge.from_spans([L], SEC, elements_per_span=20)
    P, a = 1.0e5, 0.3 * L
    u = frame.static(frame.point_load(a, Fz=-P))
    line = frame.mode_line(u[:, None])
    b = L - a
    x = np.array([0.2 * L, 0.5 * L, 0.8 * L])
    EI = SEC.E * SEC.Iy
    # Simply supported beam, point load P at a (b = L - a): closed-form deflection.
    exact = np.where(
        x <= a,
        -P * b * x * (L**2 - b**2 - x**2) / (6 * EI * L),
        -P * a * (L - x) * (L**2 - a**2 - (L - x) ** 2) / (6 * EI * L),
    )
    # Hermite elements are exact for a point load at a node; between nodes the cubic is exact
    # too (the deflection is cubic in each element), so 1e-9 relative.
    np.testing.assert_allclose(line.evaluate(x, "z")[0], exact, rtol=1e-9)


def test_static_from_modal_superposition():
    # Static deflection = sum_j phi_j(x) phi_j(a) F / omega_j^2 converges to the direct solve;
    # within 1 % with the vertical modes below 200 Hz.
    frame = FrameBridge.from_spans([L, L], SEC, continuous=True, elements_per_span=20)
    bridge = ModalBridge.from_frame(frame, max_frequency=200.0)
    track = bridge.track()
    a, F = 0.4 * L, -2.0e5
    q = track.modal_forces([a], Fz=F) / bridge.omega**2
    x = np.linspace(0, 2 * L, 9)[1:-1]
    modal = track.displacement(q, x)["z"]
    direct = frame.mode_line(frame.static(frame.point_load(a, Fz=F))[:, None]).evaluate(x, "z")[0]
    big = np.abs(direct) > 0.1 * np.abs(direct).max()
    np.testing.assert_allclose(modal[big], direct[big], rtol=1e-2)


def test_eccentric_load_twists_the_deck():
    # Torque T = F e at mid-span of a fork-supported span: twist T L / (4 G J) at mid-span;
    # the eccentric track sees z = u_z + e * theta.
    frame = FrameBridge.from_spans([L], SEC, elements_per_span=20)
    F, e = -1.0e5, 2.5
    u = frame.static(frame.point_load(L / 2, Fz=F, Mx=F * e))
    line = frame.mode_line(u[:, None])
    from vbi3d.bridge.track import TrackLine

    track = TrackLine(line, eccentricity=e, height=1.0)
    theta = F * e * L / (4 * SEC.G * SEC.J)
    w = F * L**3 / (48 * SEC.E * SEC.Iy)
    d = track.displacement([1.0], [L / 2])
    assert d["rx"][0] == pytest.approx(theta, rel=1e-9)
    assert d["z"][0] == pytest.approx(w + e * theta, rel=1e-9)
    assert d["y"][0] == pytest.approx(-1.0 * theta, rel=1e-9)


def test_modal_force_equals_virtual_work_of_eccentric_moment():
    bridge = ModalBridge.from_frame(FrameBridge.from_spans([L], SEC, elements_per_span=10),
                                    n_modes=8)
    e, h = -2.2, 1.1
    track = bridge.track(e, h)
    axis = bridge.track()
    x, Fz, Fy = [7.3], -1.5e5, 2.0e4
    s = axis.shapes(x)
    expected = Fz * s.z[:, 0] + Fy * s.y[:, 0] + (e * Fz - h * Fy) * s.rx[:, 0]
    np.testing.assert_allclose(track.modal_forces(x, Fz, Fy), expected, rtol=1e-12)


def test_shapes_use_hermite_interpolation():
    # Mode 1 of a simply supported beam is sin(pi x / L) scaled to unit modal mass
    # sqrt(2 / (m L)); between nodes the Hermite cubic is within 1e-4 of it (relative to the
    # peak), where linear interpolation of 20 nodal values would be off by ~3e-3.
    bridge = ModalBridge.from_frame(FrameBridge.from_spans([L], SEC, elements_per_span=20),
                                    n_modes=1)
    track = bridge.track()
    x = (np.arange(20) + 0.5) * L / 20
    amp = np.sqrt(2 / (SEC.mass * L))
    s = track.shapes(x)
    np.testing.assert_allclose(s.z[0], amp * np.sin(np.pi * x / L), atol=1e-4 * amp)
    np.testing.assert_allclose(s.dz[0], amp * np.pi / L * np.cos(np.pi * x / L),
                               atol=1e-3 * amp * np.pi / L)
    # off the deck nothing moves
    assert np.all(track.shapes([-5.0, L + 5.0]).z == 0.0)


def test_support_spring_converges_to_fixed():
    # A continuous two-span girder whose middle support is a vertical spring: a stiff spring
    # gives the fixed support's modes; a soft one the single 2L span.
    def f1(k):
        sup = [Support.pinned(0.0), Support.pinned(2 * L, restrain_ux=False),
               Support(L, uz=Spring(k), uy="fixed", rx="fixed")]
        fr = FrameBridge.from_spans([L, L], SEC, continuous=True, elements_per_span=10,
                                    supports=sup)
        return first_of_type(fr.modes(n_modes=8), "vertical", 2)

    fixed = first_of_type(
        FrameBridge.from_spans([L, L], SEC, continuous=True, elements_per_span=10).modes(
            n_modes=8), "vertical", 2)
    errors = [np.max(np.abs(f1(k) / fixed - 1)) for k in (1e9, 1e11, 1e13)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-4
    soft = f1(1.0)
    assert soft[0] == pytest.approx(bending_f(1, SEC.E * SEC.Iy, span=2 * L), rel=5e-3)


def test_element_matrices_rigid_modes():
    k, m = element_matrices(SEC, 2.0)
    np.testing.assert_allclose(k, k.T, atol=1e-6)
    eig = np.linalg.eigvalsh(k)
    assert np.sum(np.abs(eig) < 1e-6 * eig.max()) == 6  # six rigid-body motions
    assert np.all(np.linalg.eigvalsh(m) > 0)
    # translating the element along z: total mass m L in z
    r = np.zeros(12)
    r[[2, 8]] = 1.0
    assert r @ m @ r == pytest.approx(SEC.mass * 2.0)


def test_rayleigh_matches_seed_004():
    # Seed 004 (XFINAS): T1 = 0.65403 s, T2 = 0.16469 s, xi = 0.05 ->
    # a0 = 0.76744 1/s, a1 = 0.0020939 s (reference/benchmarks.md section 5).
    a0, a1 = rayleigh_coefficients(1 / 0.65403, 1 / 0.16469, 0.05)
    assert a0 == pytest.approx(0.76744, abs=5e-5)
    assert a1 == pytest.approx(0.0020939, abs=5e-8)
    np.testing.assert_allclose(rayleigh_damping([1 / 0.65403, 1 / 0.16469], 1 / 0.65403,
                                                1 / 0.16469, 0.05), 0.05)


def test_max_frequency_selection():
    frame = FrameBridge.from_spans([L] * 3, SEC, elements_per_span=20)
    modes = frame.modes(max_frequency=30.0)
    assert modes.frequencies.max() <= 30.0
    assert len(modes.frequencies) == 15  # per span: 2 vertical, 2 torsional, 1 lateral < 30 Hz
