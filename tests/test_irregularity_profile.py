"""Evaluation of irregularities: rail values, analytic slopes, taper, tables, seeds."""

import math

import numpy as np
import pytest

from vbi3d.track import COMPONENTS, RAILS, CosineSum, Irregularity

X = np.linspace(-40.0, 160.0, 4001)


def semi(**kw):
    kw.setdefault("seed", 1)
    return Irregularity.fra_semi_periodic(6, x_start=-50.0, x_end=200.0, **kw)


def random(**kw):
    kw.setdefault("seed", 1)
    return Irregularity.from_psd("fra-psd", fra_class=5, x_start=-50.0, x_end=200.0, **kw)


def test_rail_values_from_components():
    values, slopes = random().at(X)
    for g in (values, slopes):
        np.testing.assert_allclose(g.z_left, g.elevation + g.cross_level / 2)
        np.testing.assert_allclose(g.z_right, g.elevation - g.cross_level / 2)
        np.testing.assert_allclose(g.y_left, g.alignment + g.gauge / 2)
        np.testing.assert_allclose(g.y_right, g.alignment - g.gauge / 2)
    r, dr = random().rails(X)
    assert r.shape == dr.shape == (4, X.size)
    np.testing.assert_array_equal(r[RAILS.index("y_right")], values.y_right)


@pytest.mark.parametrize("make", [random, semi])
def test_slopes_match_finite_differences(make):
    """Central difference, h = 1e-4 m: truncation (Omega h)^2/6 < 1e-5 for the random
    profile (lambda >= 1.5 m), 2e-4 for the semi-periodic one (lambda >= 0.1 m); tolerance 1e-3
    of the slope's range.  The run-in taper (x < -30 m) is included."""
    irr = make()
    h = 1e-4
    _, slopes = irr.at(X)
    plus, _ = irr.at(X + h)
    minus, _ = irr.at(X - h)
    for c in COMPONENTS:
        fd = (getattr(plus, c) - getattr(minus, c)) / (2 * h)
        s = getattr(slopes, c)
        np.testing.assert_allclose(s, fd, atol=1e-3 * np.abs(s).max(), err_msg=c)


@pytest.mark.parametrize("make", [random, semi])
def test_table_matches_exact(make):
    """Hermite tables at dx = lambda_min/20: value error < 1e-4 and slope error < 2e-3 of the
    component's range (cubic Hermite: (Omega h)^4/384 and ~(Omega h)^3/200 at the shortest
    wave, which carries a small part of the amplitude)."""
    irr = make()
    fast = irr.sampled()
    x = np.concatenate([X, [-60.0, 250.0, 1e4]])  # before the start, beyond the end, far away
    v0, s0 = irr.at(x)
    v1, s1 = fast.at(x)
    for c in COMPONENTS:
        a, b = getattr(v0, c), getattr(v1, c)
        np.testing.assert_allclose(b, a, atol=1e-4 * np.abs(a).max(), err_msg=c)
        a, b = getattr(s0, c), getattr(s1, c)
        np.testing.assert_allclose(b, a, atol=2e-3 * np.abs(a).max(), err_msg=c)
    # the fused four-column table and the per-component tables agree
    x = X[X > -20.0]  # past the run-in: no taper
    for i, c in enumerate(COMPONENTS):
        single = getattr(fast, c)(x)
        fused = fast.stacked(x)
        np.testing.assert_allclose(fused[0][:, i], single[0], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(fused[1][:, i], single[1], rtol=1e-12, atol=1e-15)


def test_horner_path_equals_cosine_sum():
    p = random().elevation
    direct = CosineSum(p.amplitude, p.wavenumber, p.phase)  # no d_omega: plain cosines
    x = np.linspace(-50.0, 200.0, 301)
    for a, b in zip(p(x), direct(x), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12 * np.abs(b).max())


def test_random_profile_is_periodic():
    p = random().elevation
    period = 4 * math.pi / p.d_omega
    x = np.linspace(0.0, 50.0, 101)
    np.testing.assert_allclose(p(x + period)[0], p(x)[0], atol=1e-9 * np.abs(p(x)[0]).max())


def test_taper():
    """Zero before x_start, rises smoothly over run_in (value and slope continuous), full after."""
    irr = random(run_in=30.0, run_out=10.0)
    base = random(run_in=0.0)
    v, s = irr.at(np.array([-60.0, -50.0, 190.0, 200.0, 210.0]))
    for c in COMPONENTS:
        np.testing.assert_array_equal(getattr(v, c)[[0, 1, 3, 4]], 0.0)
        np.testing.assert_array_equal(getattr(s, c)[[0, 1, 3, 4]], 0.0)
    x = np.linspace(-20.0, 180.0, 11)
    np.testing.assert_allclose(irr.at(x)[0].elevation, base.at(x)[0].elevation)
    w, dw = irr.taper(np.linspace(-50.0, -20.0, 7))
    assert np.all(np.diff(w) > 0) and w[0] == 0 and w[-1] == 1 and dw[0] == dw[-1] == 0


def test_same_seed_same_profile_different_seed_different():
    for make in (random, semi):
        a = make(seed=7).at(X)[0]
        b = make(seed=7).at(X)[0]
        c = make(seed=8).at(X)[0]
        for comp in COMPONENTS:
            np.testing.assert_array_equal(getattr(a, comp), getattr(b, comp))
            assert not np.allclose(getattr(a, comp), getattr(c, comp))


def test_components_independent_and_selectable():
    v = random().at(X)[0]
    assert abs(np.corrcoef(v.elevation, v.alignment)[0, 1]) < 0.5
    only = random(components=("elevation",)).at(X)[0]
    np.testing.assert_array_equal(only.elevation, v.elevation)
    for c in ("alignment", "cross_level", "gauge"):
        np.testing.assert_array_equal(getattr(only, c), 0.0)
    doubled = random(scale=2.0).at(X)[0]
    np.testing.assert_allclose(doubled.gauge, 2 * v.gauge)


def test_none_is_zero_and_keeps_shape():
    x = np.zeros((3, 5))
    values, slopes = Irregularity.none().at(x)
    assert values.z_left.shape == (3, 5)
    assert not values.rails().any() and not slopes.rails().any()
    assert Irregularity.none().is_zero


def test_vectorised_over_steps_and_wheels():
    """x of shape (steps, wheels), as the engine pre-evaluates x0 + v t."""
    irr = random().sampled()
    t = np.linspace(0.0, 2.0, 201)
    x = np.array([0.0, -2.5, -17.5, -20.0])[None, :] + 80.0 * t[:, None]
    r, dr = irr.rails(x)
    assert r.shape == (4, 201, 4)
    r0, _ = irr.rails(x[:, 2])
    np.testing.assert_array_equal(r[:, :, 2], r0)


def test_rails_stacked_are_the_rails_on_the_last_axis():
    for irr in (random(), random().sampled(), semi().sampled()):
        x = np.linspace(-60.0, 220.0, 3 * 7001).reshape(7001, 3)
        r, dr = irr.rails(x)
        rs, drs = irr.rails_stacked(x)
        assert rs.shape == x.shape + (4,)
        np.testing.assert_array_equal(np.moveaxis(rs, -1, 0), r)
        np.testing.assert_array_equal(np.moveaxis(drs, -1, 0), dr)


def test_sampled_tables_are_kept_for_the_same_profile():
    a, b = random().sampled(), random().sampled()
    assert a.stacked is b.stacked  # the same profile: the tables of the first
    c = Irregularity.from_psd("fra-psd", fra_class=5, x_start=-40.0, x_end=200.0,
                              seed=1).sampled()
    assert c.stacked is not a.stacked  # another grid origin
    np.testing.assert_array_equal(a.rails(X)[0], b.rails(X)[0])
