"""Random profiles by spectral representation against their target PSDs.

Spectra and band RMS values: ``shared/reference/irregularities.md`` Sections 1-3 and 5
(FRA A_v and German coefficients [V]; FRA A_a, Omega_s and the Chinese coefficients [K]).
"""

import math

import numpy as np
import pytest
from scipy import integrate, signal

from vbi3d.track import COMPONENTS, Irregularity, get_spectrum

CASES = [("fra-psd", {"fra_class": 6}), ("fra-psd", {"fra_class": 1}),
         ("german-low", {}), ("german-high", {}), ("chinese-ballastless", {})]


def band_variance(spectrum, component, lam_min, lam_max):
    lo, hi = 2 * math.pi / lam_max, 2 * math.pi / lam_min
    edges = np.geomspace(lo, hi, 40)  # piecewise quad: the PSDs span decades
    return sum(integrate.quad(lambda o: spectrum.psd(component, o), a, b)[0]
               for a, b in zip(edges[:-1], edges[1:], strict=True))


@pytest.mark.parametrize(("name", "kw"), CASES)
def test_rms_over_a_period_equals_psd_integral(name, kw):
    """Mean square over one period of the cosine sum = sum a_k^2/2 = midpoint rule of the PSD.

    Tolerance 0.5 %: the midpoint-rule error of the steepest spectrum (FRA, ~Omega^-4 near
    lambda_max) with ~2000 bins is 0.1 %, plus at most dOmega/2 shift of the upper band edge.
    """
    spectrum = get_spectrum(name, **kw)
    irr = Irregularity.from_psd(name, **kw, x_start=0.0, x_end=1000.0, seed=3, run_in=0.0)
    table = irr.sampled()
    for c in COMPONENTS:
        nodes = getattr(table, c).values  # one full period, exact at the nodes (FFT)
        target = band_variance(spectrum, c, *spectrum.band_m)
        assert np.mean(nodes**2) == pytest.approx(target, rel=5e-3), c


def test_band_rms_matches_reference_values():
    """Band RMS of the elevation spectra, reference [C] values (1 % is the quoted rounding)."""
    fra = {1: 37.6e-3, 4: 25.0e-3, 6: 6.29e-3}
    for cls, rms in fra.items():
        var = band_variance(get_spectrum("fra-psd", fra_class=cls), "elevation", 1.524, 304.8)
        assert math.sqrt(var) == pytest.approx(rms, rel=1e-2)
    for level, lam, rms in (("low", (3.0, 150.0), 2.86e-3), ("high", (1.0, 120.0), 4.21e-3),
                            ("low", (2.0, 80.0), 2.07e-3)):
        var = band_variance(get_spectrum(f"german-{level}"), "elevation", *lam)
        assert math.sqrt(var) == pytest.approx(rms, rel=1e-2)


@pytest.mark.parametrize(("name", "kw"), CASES[::2])
def test_welch_psd_matches_target(name, kw):
    """Welch PSD (Hann, 8 segments of one period, 50 % overlap) averaged over 8 seeds.

    Compared in third-octave bands from 2 Omega_min to Omega_max/1.5 (away from the band edges,
    where the window's leakage and resolution bias the estimate).  Tolerance 15 % per band:
    the scatter seen over seed sets is below 9 % (about 3 standard errors at the lowest,
    least averaged, band); a factor-2 error (one- vs two-sided) fails by far.
    """
    spectrum = get_spectrum(name, **kw)
    lam_min, lam_max = spectrum.band_m
    est = {c: [] for c in COMPONENTS}
    for seed in range(8):
        irr = Irregularity.from_psd(name, **kw, x_start=0.0, x_end=1000.0, seed=seed,
                                    run_in=0.0)
        table = irr.sampled(dx=lam_min / 8).stacked  # one period, exact at the nodes
        f, s = signal.welch(table.values, fs=1.0 / table.h, nperseg=table.values.shape[0] // 8,
                            axis=0)
        for i, c in enumerate(COMPONENTS):
            est[c].append(s[:, i])
    omega = 2 * math.pi * f[1:]
    band = (omega > 2 * (2 * math.pi / lam_max)) & (omega < 2 * math.pi / lam_min / 1.5)
    octave = np.floor(3 * np.log2(omega[band] / omega[band][0]))
    for c in COMPONENTS:
        g = np.mean(est[c], axis=0)[1:] / (2 * math.pi)  # per cycle/m -> per rad/m
        ratio = g[band] / spectrum.psd(c, omega[band])
        for b in np.unique(octave):
            assert ratio[octave == b].mean() == pytest.approx(1.0, abs=0.15), (c, b)


def test_wavelength_band_is_respected():
    irr = Irregularity.from_psd("german-high", x_start=0.0, x_end=500.0, seed=1,
                                wavelengths=(2.0, 80.0))
    k = irr.elevation.wavenumber
    dk = irr.elevation.d_omega
    assert k.min() - dk / 2 == pytest.approx(2 * math.pi / 80.0, rel=1e-12)
    assert abs(k.max() + dk / 2 - 2 * math.pi / 2.0) <= dk / 2 + 1e-12
    # the repeat length (half the period) covers the extent
    assert 2 * math.pi / dk >= 500.0


def test_psd_values_spot_checks():
    """Closed forms evaluated by hand at Omega = Omega_c (FRA class 6, German low)."""
    fra = get_spectrum("fra-psd", fra_class=6)
    oc = 0.8245
    assert fra.psd("elevation", oc) == pytest.approx(0.25 * 0.0339e-4 / (2 * oc**2))
    german = get_spectrum("german-low")
    o = 0.8246
    expect = 4.032e-7 * o**2 / ((o**2 + 0.0206**2) * 2 * o**2)
    assert german.psd("elevation", o) == pytest.approx(expect)
    with pytest.raises(KeyError, match="known"):
        get_spectrum("fra")
    with pytest.raises(ValueError, match="1 to 6"):
        get_spectrum("fra-psd", fra_class=7)
