"""Ride-comfort indices and weighting filters against hand-computed values.

Sources: Sperling formula and F(f) table, EN 12299 N_MV, ISO 2631-1 / BS 6841 filter constants:
shared/reference/standards.md sections 6.1-6.3 ([K]/[V] as tagged there).  ISO 2631-1:1997
Table 3 weighting factors (Wk, Wd) are recalled values [K], rounded to 3 digits in the standard.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import sosfreqz

from vbi3d.post import comfort as c


def _sine(f, amp, fs, duration):
    t = np.arange(int(round(duration * fs))) / fs
    return amp * np.sin(2 * np.pi * f * t)


@pytest.mark.parametrize(
    ("direction", "f", "F"),
    [("vertical", 2.0, 0.325 * 4.0), ("vertical", 10.0, 400.0 / 100.0), ("vertical", 25.0, 1.0),
     ("lateral", 3.0, 0.8 * 9.0), ("lateral", 10.0, 6.5), ("lateral", 30.0, 1.0)],
)
def test_sperling_pure_sine_matches_formula(direction, f, F):
    """A sine a sin(2 pi f t) with whole periods: W_z = 0.896 (a_cm^3 F(f)/f)^0.1.

    Tolerance 1e-9 relative: the DFT of a whole number of periods holds the amplitude in one bin.
    """
    fs, amp = 200.0, 0.25  # [Hz], [m/s^2] -> 25 cm/s^2
    hand = 0.896 * (25.0**3 * F / f) ** 0.1
    assert c.sperling(_sine(f, amp, fs, 10.0), fs, direction) == pytest.approx(hand, rel=1e-9)


def test_sperling_two_components_combine_by_tenth_power():
    """W = (W1^10 + W2^10)^(1/10) for two sines in separate bins (tolerance 1e-9 relative)."""
    fs = 200.0
    a = _sine(1.5, 0.3, fs, 20.0) + _sine(8.0, 0.1, fs, 20.0)
    w1 = 0.896 * (30.0**3 * 0.325 * 1.5**2 / 1.5) ** 0.1
    w2 = 0.896 * (10.0**3 * (400.0 / 64.0) / 8.0) ** 0.1
    assert c.sperling(a, fs) == pytest.approx((w1**10 + w2**10) ** 0.1, rel=1e-9)


def test_sperling_scales_with_amplitude_power_0_3():
    """W_z is proportional to a^0.3 (formula), a constant offset is ignored (mean removed)."""
    fs = 100.0
    a = _sine(3.0, 0.1, fs, 10.0)
    assert c.sperling(2.0 * a + 5.0, fs) == pytest.approx(2.0**0.3 * c.sperling(a, fs), rel=1e-9)


@pytest.mark.parametrize("direction", ["vertical", "lateral"])
@pytest.mark.parametrize("f", [0.5, 1.0, 4.0, 10.0])
def test_sperling_filter_gain_is_the_closed_form(direction, f):
    """Digital B_s / B_w at fs = 1 kHz vs the closed form |B_s(f)| of standards.md 6.1.

    Tolerance 0.1 %: bilinear frequency warping at <= 10 Hz and fs = 1 kHz is < 0.04 %.
    """
    bs = 0.588 * np.sqrt((1.911 * f**2 + (0.25 * f**2) ** 2)
                         / ((1 - 0.2777 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2))
    if direction == "lateral":
        bs *= 1.25
    _, h = sosfreqz(c.sperling_filter(1000.0, direction), worN=[f], fs=1000.0)
    assert abs(h[0]) == pytest.approx(bs, rel=1e-3)


@pytest.mark.parametrize("f", [1.0, 3.0, 8.0])
def test_sperling_filter_method_close_to_spectrum_method(f):
    """Both methods rate a sine alike; 6 % is the measured spread of the continuous B_s
    weighting around the piecewise F(f) table at 1-8 Hz (not a property of either formula)."""
    fs = 200.0
    a = _sine(f, 0.3, fs, 20.0)
    assert c.sperling(a, fs, method="filter") == pytest.approx(c.sperling(a, fs), rel=0.06)


@pytest.mark.parametrize(
    ("name", "table"),
    [("Wk", {0.5: 0.418, 1.0: 0.482, 2.0: 0.531, 4.0: 0.967, 5.0: 1.039, 8.0: 1.036, 16.0: 0.768}),
     ("Wd", {0.5: 0.853, 1.0: 1.011, 2.0: 0.890, 4.0: 0.512, 8.0: 0.253, 16.0: 0.125})],
)
def test_iso_weightings_match_iso_2631_table(name, table):
    """Digital Wk, Wd (fs = 1 kHz) vs ISO 2631-1 Table 3 factors [K].

    Tolerance 0.002 absolute + 0.3 % relative: the table's 3-digit rounding, plus bilinear warping.
    """
    f = np.array(list(table))
    _, h = sosfreqz(c.weighting_filter(name, 1000.0), worN=f, fs=1000.0)
    np.testing.assert_allclose(np.abs(h), list(table.values()), rtol=3e-3, atol=2e-3)


@pytest.mark.parametrize("name", ["Wb", "Wk", "Wd", "Wc"])
def test_digital_weighting_follows_analog_at_stated_frequencies(name):
    """Bilinear digital filter vs the analog transfer function (tolerance 0.5 % at <= 20 Hz,
    fs = 1 kHz; warping error tan(pi f/fs)/(pi f/fs) - 1 = 0.13 % at 20 Hz)."""
    f = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 20.0])
    _, h = sosfreqz(c.weighting_filter(name, 1000.0), worN=f, fs=1000.0)
    np.testing.assert_allclose(np.abs(h), np.abs(c.weighting_response(name, f)), rtol=5e-3)


def test_wb_low_frequency_gain_is_k_times_step_ratio():
    """Wb without band limits tends to K (f5/f6)^2 at low frequency (upward step from (f5/f6)^2
    to 1), K = 1.024 [K].  Tolerance 1e-3 relative: at 1 mHz the step is within 1e-6 of it."""
    low = abs(c.weighting_response("Wb", [1e-3], band_limit=False)[0])
    assert low == pytest.approx(1.024 * (2.5 / 4.0) ** 2, rel=1e-3)


def test_mean_comfort_pure_sine():
    """N_MV of a vertical sine A sin(2 pi f t), x = y = 0: 6 A |Wb(f)| / sqrt 2 (one steady block
    value in every 5 s block).  Tolerance 0.5 %: start transient of the 0.4 Hz high-pass in the
    first block, which the 95th percentile of 12 blocks does not pick."""
    fs, f, amp = 200.0, 4.0, 0.5
    m = c.mean_comfort(fs, az=_sine(f, amp, fs, 60.0))
    hand = 6.0 * amp * abs(c.weighting_response("Wb", [f])[0]) / np.sqrt(2.0)
    assert m.blocks == 12
    assert m.components == ("z",)
    assert m.n_mv == pytest.approx(hand, rel=5e-3)


def test_mean_comfort_three_axes_root_sum_square():
    """N_MV = 6 sqrt(ax^2 + ay^2 + az^2) of the three 95th percentiles (tolerance 0.5 %)."""
    fs = 200.0
    ax, ay, az = _sine(1.0, 0.2, fs, 30.0), _sine(2.0, 0.3, fs, 30.0), _sine(5.0, 0.4, fs, 30.0)
    rms = [0.2 * abs(c.weighting_response("Wd", [1.0])[0]),
           0.3 * abs(c.weighting_response("Wd", [2.0])[0]),
           0.4 * abs(c.weighting_response("Wb", [5.0])[0])]
    hand = 6.0 * np.sqrt(np.sum(np.square(rms)) / 2.0)
    m = c.mean_comfort(fs, ax=ax, ay=ay, az=az)
    assert m.n_mv == pytest.approx(hand, rel=5e-3)
    assert m.rating == c.comfort_class(m.n_mv)


def test_mean_comfort_needs_one_block():
    with pytest.raises(ValueError, match="5 s block"):
        c.mean_comfort(100.0, az=np.zeros(300))


def test_comfort_scale():
    """EN 12299 scale (standards.md 6.2 [K])."""
    assert [c.comfort_class(n) for n in (0.5, 1.0, 3.9, 4.5, 5.0)] == [
        "very comfortable", "comfortable", "medium", "uncomfortable", "very uncomfortable"]


def test_rms_blocks_drops_incomplete_block():
    x = np.r_[np.full(500, 2.0), np.full(500, 1.0), np.full(10, 9.0)]
    np.testing.assert_allclose(c.rms_blocks(x, 100.0, 5.0), [2.0, 1.0])


def test_unknown_names_are_refused():
    with pytest.raises(ValueError, match="known: Wk"):
        c.weighting_filter("Wz", 100.0)
    with pytest.raises(ValueError, match="vertical"):
        c.sperling(np.zeros(10), 10.0, "sideways")
