"""FRA semi-periodic profiles (seed 004, Section 3.3, Eqs 22-27 as reconstructed in
``shared/reference/seeds-extract.md`` 4.3; amplitudes from its Table 1 [S])."""

import numpy as np
import pytest

from vbi3d.track import COMPONENTS, FRA_MAX_DEVIATION, Irregularity

X = np.linspace(0.0, 400.0, 40001)  # the seed's Fig. 9 section, dx = 1 cm


def profile(cls, seed=1, **kw):
    return Irregularity.fra_semi_periodic(cls, x_start=0.0, x_end=400.0, seed=seed,
                                          run_in=0.0, **kw)


@pytest.mark.parametrize("cls", [4, 5, 6])
@pytest.mark.parametrize("harmonics", ["multiples", "sub-multiples"])
def test_within_class_amplitude(cls, harmonics):
    """|component| <= A (Table 1): each of the N1 + N2 + 2 terms is bounded by A/(N1 + N2 + 2).
    The bound is exact, so the check is tight (1e-15 m slack for rounding)."""
    values, _ = profile(cls, harmonics=harmonics).at(X)
    for c, amp in zip(COMPONENTS, FRA_MAX_DEVIATION[cls], strict=True):
        v = np.abs(getattr(values, c))
        assert v.max() <= amp + 1e-15, c
        assert v.max() > 0.5 * amp, c  # and actually uses a good part of it


def test_class_4_rougher_than_class_6():
    """Same seed (same phases): every component scales with the class amplitude."""
    v4, s4 = profile(4).at(X)
    v5, _ = profile(5).at(X)
    v6, s6 = profile(6).at(X)
    for c in COMPONENTS:
        rms = [np.sqrt(np.mean(getattr(v, c) ** 2)) for v in (v4, v5, v6)]
        assert rms[0] > rms[1] > rms[2], c
        assert np.abs(getattr(s4, c)).max() > np.abs(getattr(s6, c)).max()


def test_printed_form_without_phases():
    """random_phases=False: the printed sines, zero at x = 0, and the gauge is
    (A_g/A_h) times the alignment (Eq 26)."""
    v, _ = profile(6, random_phases=False).at(np.array([0.0, 3.7]))
    assert np.allclose([v.elevation[0], v.alignment[0], v.cross_level[0], v.gauge[0]], 0.0)
    a_h, a_g = FRA_MAX_DEVIATION[6][1], FRA_MAX_DEVIATION[6][3]
    assert v.gauge[1] == pytest.approx(a_g / a_h * v.alignment[1])
    # Eq 22 by hand at x = 3.7 m, L_T 80, L_R 10, L_S 0.5, D_v 0.1, N_v1 = N_v2 = 2
    x = 3.7
    terms = [np.sin(np.pi * x / 80), np.sin(np.pi * x / 10)]
    terms += [np.sin(n * np.pi * x / 0.5) for n in (1, 2)]
    terms += [np.sin(n * np.pi * x / 0.1) for n in (1, 2)]
    assert v.elevation[1] == pytest.approx(2.70e-3 / 6 * sum(terms))


def test_seed_constraints_are_enforced():
    with pytest.raises(ValueError, match="n_micro"):
        profile(6, n_micro=5)  # must be < L_S/D_v = 5
    with pytest.raises(ValueError, match="classes 4, 5, 6"):
        profile(3)
    per_direction = profile(6, n_sleeper=(1, 2, 3), n_micro=(0, 1, 2))
    assert per_direction.elevation.wavenumber.size == 2 + 1 + 0
    assert per_direction.cross_level.wavenumber.size == 2 + 3 + 2
