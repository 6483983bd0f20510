"""Deck checks (EN 1990 Annex A2, A2.4.4.2) against hand calculations on cases built for them.

Each case is a frame bridge's modes written into a Result with modal histories chosen for the
test (no time integration): quasi-static histories q_j = Q_j / omega_j^2 from all the modes of
the frame, which is then the frame's exact static solution (nodal torques and forces at nodes
are exact for frame elements), or one mode's acceleration at a time.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from vbi3d.bridge.frame import FrameBridge
from vbi3d.bridge.modal import ModalBridge
from vbi3d.bridge.section import Section
from vbi3d.post import deck as dk
from vbi3d.post.checks import check_result, deck_acceleration_fmax
from vbi3d.post.deck_model import deck_of
from vbi3d.post.verdict import NotEvaluated
from vbi3d.solve.result import Result

SECTION = Section(E=3.5e10, G=1.5e10, A=5.0, Iy=2.0, Iz=10.0, J=4.0, mass=15000.0,
                  polar_mass=1.0e5)
GAUGE = 1.435


def bridge(spans, *, elements=10, continuous=False, all_modes=True, n_modes=20):
    frame = FrameBridge.from_spans(spans, SECTION, elements_per_span=elements,
                                   continuous=continuous)
    if all_modes:
        return ModalBridge.from_frame(frame, max_frequency=1e7)
    return ModalBridge.from_frame(frame, n_modes=n_modes)


def make_result(b: ModalBridge, q, qa=None, *, spans, continuous=False, tracks=(("T1", 2.0),),
                speed_kmh=250.0, dt=0.01):
    """A Result holding b's shapes (as ``build_result`` writes them) and the histories q, qa."""
    q = np.atleast_2d(q)
    qa = np.zeros_like(q) if qa is None else np.atleast_2d(qa)
    line = b.lines["axis"]
    shapes = {"axis": {"x0_m": line.x0, "length_m": line.length,
                       **{f"coef_{k}": c for k, c in line.coef.items()}}}
    data = {
        "time": np.arange(q.shape[0]) * dt,
        "bridge": {"modal": {"q": q, "qd": np.zeros_like(q), "qa": qa,
                             "frequencies_hz": b.frequencies, "damping_ratio": b.damping,
                             "types": np.array(b.types)},
                   "shapes": shapes, "sections": {},
                   "tracks": {n: {"line": np.array("axis"), "eccentricity_m": np.float64(e),
                                  "height_m": np.float64(0.0)} for n, e in tracks}},
        "solver": {"iterations": np.ones(q.shape[0], int)},
    }
    scenario = {"bridge": {"beam": {"spans_m": list(spans), "continuous": continuous}},
                "train": [{"speed_kmh": speed_kmh}]}
    return Result(data, {}, {"status": "finished", "dt_s": dt, "scenario": json.dumps(scenario)})


def static_q(b, x, force, e):
    """Static modal coordinates of a downward force [N] at x on a track at eccentricity e."""
    tr = b.track(e)
    s = tr.shapes([x]).z[:, 0]
    return -force * s / b.omega**2


# -- f_max per member -------------------------------------------------------------------------
def beam_frequency(n, length):
    """Simply supported Euler-Bernoulli beam: f_n = n^2 pi / (2 L^2) sqrt(E I / m) [Hz]."""
    return n**2 * math.pi / (2 * length**2) * math.sqrt(SECTION.E * SECTION.Iy / SECTION.mass)


@pytest.mark.parametrize("spans", [[20.0, 30.0], [25.0, 25.0]])
def test_fmax_per_member_of_a_span_series(spans):
    """Each simply supported span its own member: its f0 and f3 are the span's own first and
    third bending frequencies (closed form, 0.2 % for 20 elements per span), also when two
    identical spans make every frequency appear twice (whose third entry would be the second
    mode).  f_max = max(30 Hz, 1.5 f0, f3): the member's f3 here."""
    b = bridge(spans, elements=20, all_modes=False, n_modes=40)
    deck = deck_of(make_result(b, np.zeros((2, b.n_modes)), spans=spans))
    assert len(deck.members) == 2
    for m, length in zip(deck.members, spans, strict=True):
        assert m.vertical_hz[0] == pytest.approx(beam_frequency(1, length), rel=2e-3)
        assert m.vertical_hz[2] == pytest.approx(beam_frequency(3, length), rel=2e-3)
        fmax, how = m.fmax()
        hand = max(30.0, 1.5 * beam_frequency(1, length), beam_frequency(3, length))
        assert fmax == pytest.approx(hand, rel=2e-3) and how.startswith("f3")


def test_fmax_of_a_continuous_girder_is_that_of_the_whole_girder():
    """Two equal continuous spans: the girder is one member whose modes are the bridge's."""
    b = bridge([25.0, 25.0], elements=20, continuous=True, all_modes=False, n_modes=40)
    deck = deck_of(make_result(b, np.zeros((2, b.n_modes)), spans=[25.0, 25.0],
                               continuous=True))
    (m,) = deck.members
    vert = np.sort(b.frequencies[np.array(b.types) == "vertical"])
    assert m.vertical_hz[:3] == pytest.approx(tuple(vert[:3]), rel=1e-12)


@pytest.mark.parametrize(("freqs", "fmax"), [([4.0, 16.0, 36.0], 36.0), ([3.0, 5.0, 9.0], 30.0),
                                              ([25.0, 31.0, 33.0], 37.5)])
def test_en1990_frequency_range_of_one_member(freqs, fmax):
    assert deck_acceleration_fmax(freqs)[0] == pytest.approx(fmax)


# -- acceleration -----------------------------------------------------------------------------
def test_deck_acceleration_along_the_track_and_the_modes_up_to_fmax():
    """Mode 1 of span 2 (30 m) accelerating at A: the peak along a track at e is A max|phi_z|
    (phi_z = sqrt(2/(m L)) sin(pi x/L), mass-normalised; 0.5 % for the FE shape and the
    0.25 m grid); a mode above its member's f_max adds nothing with method 'modes' and its
    low-passed share with 'lowpass'."""
    spans = [20.0, 30.0]
    b = bridge(spans, elements=20, all_modes=False, n_modes=40)
    r0 = make_result(b, np.zeros((2, b.n_modes)), spans=spans)
    deck = deck_of(r0)
    x_mid = 35.0
    phi = b.track(2.0).shapes([x_mid]).z[:, 0]
    j = int(np.argmax(np.where((b.frequencies < 5) & (np.array(b.types) == "vertical"),
                               np.abs(phi), 0)))
    t = np.arange(400) * 0.002
    qa = np.zeros((t.size, b.n_modes))
    qa[:, j] = 2.0 * np.sin(2 * np.pi * b.frequencies[j] * t)
    hi = int(np.argmax(b.frequencies > 1.2 * deck.members[1].fmax()[0]))
    qa[:, hi] = 50.0 * np.sin(2 * np.pi * b.frequencies[hi] * t)
    r = make_result(b, np.zeros_like(qa), qa, spans=spans, dt=0.002)
    row = dk.deck_acceleration(r, deck_of(r))
    hand = 2.0 * math.sqrt(2 / (SECTION.mass * 30.0))
    assert row.value == pytest.approx(hand, rel=5e-3)
    assert "track T1" in row.where and "span 2" in row.where
    assert row.passed and row.limit == 3.5
    assert dk.deck_acceleration(r, deck_of(r), track_type="direct").limit == 5.0


def test_deck_acceleration_counts_torsion_at_the_track():
    """A torsional mode seen at e = 2 m: u_z + e theta_x = e phi_rx (the axis does not move)."""
    spans = [30.0]
    b = bridge(spans, elements=20, all_modes=False, n_modes=12)
    j = list(b.types).index("torsional")
    qa = np.zeros((50, b.n_modes))
    qa[:, j] = np.linspace(0, 1, 50)
    r = make_result(b, np.zeros_like(qa), qa, spans=spans)
    row = dk.deck_acceleration(r, deck_of(r))
    x = np.linspace(0, 30, 1201)
    hand = 2.0 * np.max(np.abs(b.lines["axis"].evaluate(x, "rx")[j]))
    assert row.value == pytest.approx(hand, rel=1e-3)


def test_deck_acceleration_not_evaluated_when_the_modes_stop_below_fmax():
    b = bridge([30.0], elements=20, all_modes=False, n_modes=4)
    r = make_result(b, np.zeros((2, 4)), spans=[30.0])
    with pytest.raises(NotEvaluated, match="f3"):
        dk.deck_acceleration(r, deck_of(r))
    table = check_result(r)
    assert "deck vertical acceleration" in [n for n, _ in table.skipped]


# -- twist ------------------------------------------------------------------------------------
def test_twist_of_a_fork_supported_span_under_a_moving_eccentric_load():
    """Fork-supported span L = 30 m, a load P at e = 2 m moving quasi-statically: a point
    torque T = P e at a gives theta(x) = T x (L - a)/(G J L) for x < a, so the largest twist
    over 3 m, with the load at a = 3 m, is s 3 T (L - 3)/(G J L) (all modes of the frame: its
    exact static solution; 1e-6)."""
    L, P, e = 30.0, 200e3, 2.0
    b = bridge([L])
    xs = np.arange(0.0, L + 0.01, 0.5)
    q = np.array([static_q(b, x, P, e) for x in xs])
    r = make_result(b, q, spans=[L], speed_kmh=100.0)
    row = dk.deck_twist(r, deck_of(r))
    T = P * e
    hand = GAUGE * 3 * T * (L - 3) / (SECTION.G * SECTION.J * L)
    assert row.value == pytest.approx(hand, rel=1e-6)
    assert row.limit == 4.5e-3  # V <= 120 km/h
    assert "x = 0.00-3.00 m" in row.where or "x = 27.00-30.00 m" in row.where


def test_twist_windows_cross_the_joint_between_two_spans():
    """Two fork-supported spans in series: with a load on each span near the joint, a 3 m window
    across the joint sees both rotations, theta(32 - 1.5) - theta(32 + 1.5) (opposite torques
    give twists of the same sign), which the output sections alone never see."""
    L, P, e = 32.0, 100e3, 2.0
    b = bridge([L, L], elements=64, all_modes=False, n_modes=200)
    q = static_q(b, L - 1.5, P, e) + static_q(b, L + 1.5, -P, e)
    r = make_result(b, np.array([q]), spans=[L, L])
    row = dk.deck_twist(r, deck_of(r))
    # theta at 1.5 m from the fork under its own torque T at that point: T a (L - a)/(G J L)
    theta = P * e * 1.5 * (L - 1.5) / (SECTION.G * SECTION.J * L)
    assert row.value == pytest.approx(GAUGE * 2 * theta, rel=0.02)
    assert "30.50-33.50" in row.where


def test_lm71_extreme_on_influence_lines():
    """A triangle of height L/4 (mid-span moment of a simply supported span).  The axles'
    sum, 250 kN (L - 3.2), is the same for every position with two axles on each side of the
    peak, and the 80 kN/m left out under the group is least when the group is furthest off
    centre, i.e. with the second axle on the peak: 80 kN/m (L^2/8 - (2.4 L/4 - 2.4^2/4) -
    (4.0 L/4 - 4.0^2/4)).  Exact on a 0.1 m grid (1e-9); its opposite (a hogging line) gets
    the same with the sign -1, and nothing with the sign +1 only."""
    h, L = 0.1, 40.0
    x = np.arange(-7.0, L + 7.0 + 0.5 * h, h)
    on = (x >= -1e-9) & (x <= L + 1e-9)
    tri = np.where(on, np.minimum(x, L - x) / 2, 0.0)[None, :]
    hand = 250e3 * (L - 3.2) + 80e3 * (L**2 / 8 - (2.4 * L / 4 - 2.4**2 / 4)
                                       - (4.0 * L / 4 - 4.0**2 / 4))
    v, i, s = dk.lm71_extreme(np.vstack([tri, -tri]), h)
    assert v == pytest.approx([hand, hand], rel=1e-9)
    second_axle = x[i] + 0.8 + 1.6
    on_peak = (np.abs(second_axle - L / 2) < 1e-6) | (np.abs(second_axle + 1.6 - L / 2) < 1e-6)
    assert on_peak.all()  # the second axle, or by symmetry the third, on the peak
    assert list(s) == [1.0, -1.0]
    v, _, _ = dk.lm71_extreme(-tri, h, signs=(1.0,))
    assert v[0] == pytest.approx(0.0, abs=1e-3)  # [N m]; the effects are ~2e7


def test_lm71_twist_of_a_fork_supported_span():
    """The twist over the end 3 m of a fork span is e s / (G J L) times the influence line
    I(a) = a (L - 3) (a < 3), 3 (L - a) (a >= 3).  LM71's worst: the first axle at 3 m, the
    80 kN/m on [0, 2.2] and [8.6, L]:  250 kN x 3 (4 L - 21.6) + 80 kN/m (2.42 (L - 3) +
    1.5 (L - 8.6)^2), times Phi_3 = 2.16/(sqrt L - 0.2) + 0.73 (1e-6)."""
    L, e = 30.0, 2.0
    b = bridge([L])
    r = make_result(b, np.zeros((1, b.n_modes)), spans=[L], speed_kmh=250.0)
    row = dk.lm71_twist(r, deck_of(r))
    k = e * GAUGE / (SECTION.G * SECTION.J * L)
    lm = 250e3 * 3 * (4 * L - 21.6) + 80e3 * (2.42 * (L - 3) + 1.5 * (L - 8.6) ** 2)
    phi3 = 2.16 / (math.sqrt(L) - 0.2) + 0.73
    assert row.value == pytest.approx(k * lm * phi3, rel=1e-6)
    assert row.limit == 1.5e-3 and "Phi_3" in row.source


def test_lm71_vertical_deflection_of_a_simply_supported_span():
    """Mid-span deflection of a simply supported beam under LM71 centred (axles at L/2 +- 0.8,
    +- 2.4; the 80 kN/m on [0, c] and [L - c, L], c = L/2 - 3.2): sum P a (3 L^2 - 4 a^2)/(48 EI)
    + 2 w (3 L^2 c^2/2 - c^4)/(48 EI), times Phi_3 (0.1 %: the UDL is integrated on a 0.1 m
    grid, the deflection read on a 0.25 m grid); a track on the axis, so that the deck does
    not twist under it; the limit is L/600."""
    L = 30.0
    b = bridge([L], elements=20, all_modes=False, n_modes=60)
    r = make_result(b, np.zeros((1, b.n_modes)), spans=[L], tracks=(("T1", 0.0),))
    row = dk.vertical_deflection(r, deck_of(r))
    EI = SECTION.E * SECTION.Iy
    axles = [L / 2 - 2.4, L / 2 - 0.8, L / 2 - 0.8, L / 2 - 2.4]  # distance to nearest support
    d = sum(250e3 * a * (3 * L**2 - 4 * a**2) / (48 * EI) for a in axles)
    c = L / 2 - 3.2
    d += 2 * 80e3 * (1.5 * L**2 * c**2 - c**4) / (48 * EI)
    phi3 = 2.16 / (math.sqrt(L) - 0.2) + 0.73
    assert row.value == pytest.approx(d * phi3, rel=1e-3)
    assert row.limit == pytest.approx(L / 600)


def test_comfort_deflection_needs_the_figure_value_and_end_rotation_its_limit():
    b = bridge([30.0], elements=20, all_modes=False, n_modes=30)
    r = make_result(b, np.zeros((1, b.n_modes)), spans=[30.0])
    deck = deck_of(r)
    with pytest.raises(NotEvaluated, match="Figure A2.3"):
        dk.passenger_comfort_deflection(r, deck)
    row = dk.passenger_comfort_deflection(r, deck, l_over_delta=2000.0)
    assert row.limit == pytest.approx(30.0 / 2000.0)
    with pytest.raises(NotEvaluated, match="6.5.4"):
        dk.end_rotation(r, deck)
    assert dk.end_rotation(r, deck, limit=1e-3).unit == "rad"


def test_lateral_frequency_is_a_lower_bound_check():
    """First lateral mode of each span, pinned-pinned: f = pi/(2 L^2) sqrt(E Iz / m) (0.2 %)."""
    b = bridge([30.0], elements=20, all_modes=False, n_modes=10)
    r = make_result(b, np.zeros((1, b.n_modes)), spans=[30.0])
    row = dk.lateral_frequency(r, deck_of(r))
    hand = math.pi / (2 * 30.0**2) * math.sqrt(SECTION.E * SECTION.Iz / SECTION.mass)
    assert row.value == pytest.approx(hand, rel=2e-3)
    assert row.passed and row.bound == "lower" and row.utilisation < 1
    assert not dk.lateral_frequency(r, deck_of(r), limit=1.1 * hand).passed


# -- dynamic factor ---------------------------------------------------------------------------
def test_annex_c_phi_prime():
    """EN 1991-2 Annex C: K = v/(2 L n0) = 2.778/(2 25 3.554) = 0.01563, phi' = K/(1 - K + K^4)
    = 0.0159; phi'' at v >= 22 m/s for L = 10 m, n0 = 10 Hz: 0.56 e^-1 + 0.5 (1.25 - 1) e^-0.25
    (1e-3 absolute, 1e-9 relative)."""
    p1, _ = dk.annex_c_factors(10 / 3.6, 25.0, 3.554)
    assert p1 == pytest.approx(0.0159, abs=1e-4)
    _, p2 = dk.annex_c_factors(30.0, 10.0, 10.0)
    assert p2 == pytest.approx(0.56 * math.exp(-1) + 0.5 * 0.25 * math.exp(-0.25), rel=1e-9)


def test_dynamic_factor_of_a_quasi_static_crossing():
    """One load P crossing a simply supported span quasi-statically (q = the static solution at
    every position): phi'_dyn = 0, so the value is (1 + phi''/2) P L^3/(48 E I) (a smooth
    track) and the limit Phi_3 times LM71's mid-span deflection (0.5 %: the loads are sampled
    at 0.1 m steps)."""
    L, P = 30.0, 150e3
    b = bridge([L], elements=20, all_modes=False, n_modes=60)
    xs = np.arange(-5.0, L + 5.0, 0.05)
    q = np.array([static_q(b, x, P, 0.0) for x in xs])
    r = make_result(b, q, spans=[L], tracks=(("T1", 0.0),), speed_kmh=180.0,
                    dt=0.05 / (180 / 3.6))
    r.data["contact"] = {"x": xs[:, None], "static_vertical": np.array([P]),
                         "vertical": np.full((xs.size, 1), P),
                         "wheel_names": np.array(["train1/car01/axle1.z"])}
    row = dk.dynamic_factor(r, deck_of(r))
    m = deck_of(r).members[0]
    _, p2 = dk.annex_c_factors(50.0, L, m.vertical_hz[0])
    static = P * L**3 / (48 * SECTION.E * SECTION.Iy)
    assert row.value == pytest.approx((1 + p2 / 2) * static, rel=5e-3)
    lm71 = dk.vertical_deflection(r, deck_of(r)).value  # Phi_3 x LM71 (alpha 1) at mid-span
    assert row.limit == pytest.approx(lm71, rel=5e-3)
    assert "phi'_dyn = 0.000" in row.note or "phi'_dyn = -0.000" in row.note


def test_static_lm71_cases_are_kept_per_deck_content():
    """The LM71 cases, static, are computed once per deck: a second results file of the same
    bridge (a new Deck object) gets the same values from the store, and a deck that differs
    (another eccentricity) gets its own."""
    b = bridge([20.0], n_modes=12, all_modes=False)
    dk._STATIC.clear()
    first = dk.lm71_twist(None, deck_of(make_result(b, np.zeros((2, b.n_modes)), spans=[20.0])),
                          speed_kmh=250.0)
    stored = len(dk._STATIC)
    again = dk.lm71_twist(None, deck_of(make_result(b, np.zeros((2, b.n_modes)), spans=[20.0])),
                          speed_kmh=250.0)
    assert stored > 0 and len(dk._STATIC) == stored and again.value == first.value
    other = dk.lm71_twist(None, deck_of(make_result(b, np.zeros((2, b.n_modes)), spans=[20.0],
                                                    tracks=(("T1", 1.0),))), speed_kmh=250.0)
    assert len(dk._STATIC) > stored and other.value != first.value
    dk._STATIC.clear()
    assert dk.lm71_twist(None, deck_of(make_result(b, np.zeros((2, b.n_modes)),
                                                   spans=[20.0])), speed_kmh=250.0).value \
        == first.value  # (computed afresh: the same)


# -- the modes seen where the points are ------------------------------------------------------
def test_modes_on_a_span_are_those_of_its_span():
    """On simply supported spans every mode lives on one span: the modes ModeLine.modes_on
    gives for a span evaluate to the full shapes there, and every other mode to exact 0."""
    b = bridge([20.0, 30.0], elements=6)
    deck = deck_of(make_result(b, np.zeros((3, b.frequencies.size)), spans=[20.0, 30.0]))
    tr = deck.tracks["T1"]
    x = np.linspace(0.0, 19.99, 57)
    modes = tr.modes_on(float(x[0]), float(x[-1]), "z")
    assert 0 < modes.size < b.frequencies.size
    full = tr.shapes(x, "z")
    np.testing.assert_array_equal(tr.shapes(x, "z", modes=modes), full[modes])
    others = np.setdiff1d(np.arange(b.frequencies.size), modes)
    assert not np.any(full[others])
    lo, hi = tr.line.extent(modes, ("z", "rx"))
    assert lo < 1e-6 and 20.0 - 1e-6 < hi < 20.0 + 1e-6


def test_peak_over_blocks_is_the_peak_of_the_whole_product():
    """_peak (blocks of points, steps ruled out by a bound) finds the value and place that
    np.argmax of |q @ S| over every step and point gives, ties included."""
    rng = np.random.default_rng(7)
    n, m, p = 600, 12, 40
    q = rng.normal(size=(n, m)) * np.exp(-((np.arange(n)[:, None] - 300) / 60.0) ** 2)
    shapes = np.zeros((m, p))
    shapes[:6, :20] = rng.normal(size=(6, 20))  # modes 0-5 on the first 20 points
    shapes[6:, 20:] = rng.normal(size=(6, 20))
    q[450] = q[int(np.argmax(np.abs(q @ shapes).max(axis=1)))]  # the peak twice: a tie
    full = np.abs(q @ shapes)
    k, i = np.unravel_index(int(np.argmax(full)), full.shape)
    blocks = [(slice(0, 20), np.arange(6)), (slice(20, 40), np.arange(6, 12))]
    val, kk, ii = dk._peak(q, blocks, lambda sl, modes: shapes[modes][:, sl], chunk=64)
    assert (kk, ii) == (k, i)
    assert val == pytest.approx(full[k, i], rel=1e-14)


def test_wheel_paths_sum_the_static_line_as_interp_does():
    rng = np.random.default_rng(3)
    t = np.arange(800) * 0.01
    x = np.stack([-5.0 + 20.0 * t, 60.0 - 15.0 * t, 10.0 + 4.0 * np.sin(7.0 * t),
                  3.0 + 0.0 * t], axis=1)
    xg = np.linspace(-2.0, 52.0, 541)
    line = np.where((xg > 12.0) & (xg < 30.0), np.sin(xg), 0.0)
    q0 = rng.normal(size=4)
    for cols in ([0, 1, 2, 3], [1, 3]):
        ref = np.interp(x[:, cols], xg, line, left=0.0, right=0.0) @ q0[cols]
        np.testing.assert_allclose(dk._WheelPaths(x, cols).static(xg, line, q0), ref,
                                   rtol=0, atol=1e-14)
