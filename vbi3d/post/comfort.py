"""Ride comfort: frequency weightings (ISO 2631-1, BS 6841 / EN 12299), Sperling W_z, EN 12299 N_MV.

Every formula, constant and source is in ``docs/checks.md``, which also says which values were
not verified against the standards' text.

Weighting filters are analog transfer functions in s (ISO 2631-1 Annex A structure: band limit
high-pass and low-pass, acceleration-velocity transition, upward step), made digital with the
bilinear transform (:func:`scipy.signal.bilinear_zpk`) and run as second-order sections::

    >>> sos = weighting_filter("Wd", fs=500.0)                   # doctest: +SKIP
    >>> a_w = weight(a_y, fs=500.0, name="Wd")                   # doctest: +SKIP

All accelerations are in m/s^2 and frequencies in Hz (SI); Sperling's formula takes cm/s^2
internally and converts.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = [
    "WEIGHTINGS",
    "MeanComfort",
    "Weighting",
    "comfort_class",
    "mean_comfort",
    "rms_blocks",
    "sperling",
    "sperling_factor",
    "sperling_filter",
    "sperling_weighting",
    "weight",
    "weighting_analog",
    "weighting_filter",
    "weighting_response",
]

_Q_BAND = 1.0 / np.sqrt(2.0)  # Q1 = Q2 of the band-limiting filters (ISO 2631-1)


@dataclass(frozen=True)
class Weighting:
    """One ISO 2631-1 style frequency weighting (frequencies [Hz], quality factors [-]).

    ``None`` stands for a parameter given as "infinite" or "-" in the standard (the term is
    then absent).  The upward step is ``(s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2)``,
    whose gain rises from (f5/f6)^2 at low frequency to 1 above f6 (this form reproduces the
    ISO 2631-1 Table 3 values of Wk; see docs/checks.md).

    Attributes
    ----------
    name : str
    f1, f2 : float or None
        Band limits: high-pass and low-pass corner [Hz].
    f3, f4, Q4 : float or None
        Acceleration-velocity transition.
    f5, Q5, f6, Q6 : float or None
        Upward step.
    gain : float
        Overall factor K [-].
    source : str
    """

    name: str
    f1: float | None
    f2: float | None
    f3: float | None
    f4: float | None
    Q4: float | None
    f5: float | None = None
    Q5: float | None = None
    f6: float | None = None
    Q6: float | None = None
    gain: float = 1.0
    source: str = ""


WEIGHTINGS: dict[str, Weighting] = {
    w.name: w
    for w in (
        Weighting("Wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91,
                  source="ISO 2631-1:1997, Annex A"),
        Weighting("Wd", 0.4, 100.0, 2.0, 2.0, 0.63, source="ISO 2631-1:1997, Annex A"),
        Weighting("Wf", 0.08, 0.63, None, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80,
                  source="ISO 2631-1:1997, Annex A"),
        Weighting("Wc", 0.4, 100.0, 8.0, 8.0, 0.63, source="ISO 2631-1:1997, Annex A"),
        Weighting("We", 0.4, 100.0, 1.0, 1.0, 0.63, source="ISO 2631-1:1997, Annex A"),
        Weighting("Wj", 0.4, 100.0, None, None, None, 3.75, 0.91, 5.32, 0.91,
                  source="ISO 2631-1:1997, Annex A"),
        # BS 6841 constants; the EN 12299 / ISO 2631-4 overall gain 1.024 not verified
        Weighting("Wb", 0.4, 100.0, 16.0, 16.0, 0.55, 2.5, 0.90, 4.0, 0.95, gain=1.024,
                  source="BS 6841:1987; gain K = 1.024 of EN 12299 (not verified)"),
    )
}


def _get(name: str | Weighting) -> Weighting:
    if isinstance(name, Weighting):
        return name
    try:
        return WEIGHTINGS[name]
    except KeyError:
        raise ValueError(f"no weighting {name!r} (known: {', '.join(WEIGHTINGS)})") from None


def weighting_analog(name: str | Weighting, *, band_limit: bool = True,
                     fs: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Analog transfer function H(s) = b(s)/a(s) of a weighting (descending powers of s, s in rad/s).

    ``band_limit=False`` leaves out the band-limiting high- and low-pass.  With ``fs`` given,
    the 100 Hz-style low-pass band limit is left out when its corner lies above fs/4, where
    the bilinear transform would pull it far below its analog corner (the signal holds nothing
    there anyway).
    """
    w = _get(name)
    b, a = np.array([w.gain]), np.array([1.0])

    def om(f):
        return 2.0 * np.pi * f

    def mul(num, den):
        nonlocal b, a
        b, a = np.polymul(b, num), np.polymul(a, den)

    if band_limit and w.f1 is not None:
        mul([1.0, 0.0, 0.0], [1.0, om(w.f1) / _Q_BAND, om(w.f1) ** 2])
    if band_limit and w.f2 is not None and (fs is None or w.f2 <= 0.25 * fs):
        mul([om(w.f2) ** 2], [1.0, om(w.f2) / _Q_BAND, om(w.f2) ** 2])
    if w.f4 is not None:
        num = [1.0] if w.f3 is None else [1.0 / om(w.f3), 1.0]
        mul(num, [1.0 / om(w.f4) ** 2, 1.0 / (w.Q4 * om(w.f4)), 1.0])
    if w.f5 is not None:
        mul([1.0, om(w.f5) / w.Q5, om(w.f5) ** 2], [1.0, om(w.f6) / w.Q6, om(w.f6) ** 2])
    return b, a


def weighting_response(name: str | Weighting, f, *, band_limit: bool = True) -> np.ndarray:
    """Complex analog frequency response H(j 2 pi f) at frequencies f [Hz]."""
    from scipy.signal import freqs

    b, a = weighting_analog(name, band_limit=band_limit)
    _, h = freqs(b, a, worN=2.0 * np.pi * np.atleast_1d(np.asarray(f, dtype=float)))
    return h


def _digital(b, a, fs: float) -> np.ndarray:
    from scipy.signal import bilinear_zpk, tf2zpk, zpk2sos

    z, p, k = tf2zpk(b, a)
    zd, pd, kd = bilinear_zpk(z, p, k, fs)
    return zpk2sos(zd, pd, kd)


def weighting_filter(name: str | Weighting, fs: float, *, band_limit: bool = True) -> np.ndarray:
    """Digital weighting filter (second-order sections) at sampling rate fs [Hz], by bilinear transform."""
    return _weighting_filter(_get(name), float(fs), bool(band_limit)).copy()


@lru_cache(maxsize=64)
def _weighting_filter(w: Weighting, fs: float, band_limit: bool) -> np.ndarray:
    """:func:`weighting_filter`, designed once per weighting, rate and band limit (the same
    filter for every signal of a run and every run of a sweep); not to be written to."""
    b, a = weighting_analog(w, band_limit=band_limit, fs=fs)
    return _digital(b, a, fs)


def weight(signal, fs: float, name: str | Weighting, *, band_limit: bool = True) -> np.ndarray:
    """Frequency-weighted acceleration (causal filter, zero initial state) [same unit as signal]."""
    from scipy.signal import sosfilt

    return sosfilt(_weighting_filter(_get(name), float(fs), bool(band_limit)),
                   np.asarray(signal, float))


# -- Sperling ---------------------------------------------------------------------------------
_SPERLING_F = {
    # direction: (f_a, c_low, f_b) with F = c_low f^2 below f_a, c_high/f^2 up to f_b, 1 above
    "vertical": (5.9, 0.325, 400.0, 20.0),
    "lateral": (5.4, 0.8, 650.0, 26.0),
}


def sperling_factor(f, direction: str = "vertical") -> np.ndarray:
    """Sperling's frequency correction factor F(f).

    The table starts at 0.5 Hz; below it the first branch (c f^2) is continued down to 0, so
    slow components count little instead of being cut off (an assumption, docs/checks.md).
    """
    try:
        fa, c_low, c_high, fb = _SPERLING_F[direction]
    except KeyError:
        raise ValueError(f"direction must be 'vertical' or 'lateral', got {direction!r}") from None
    f = np.asarray(f, dtype=float)
    with np.errstate(divide="ignore"):
        return np.where(f < fa, c_low * f**2, np.where(f <= fb, c_high / np.maximum(f, 1e-300) ** 2,
                                                       1.0))


def sperling(a, fs: float, direction: str = "vertical", *, method: str = "spectrum") -> float:
    """Sperling ride index W_z of a car-body acceleration record a [m/s^2] sampled at fs [Hz].

    ``method="spectrum"`` (default): W_z = 0.896 (sum_i a_i^3 F(f_i) / f_i)^(1/10) over the
    discrete Fourier components (amplitudes a_i in cm/s^2, mean removed, rectangular window),
    which is (sum_i W_zi^10)^(1/10) of the per-component indices.  A sine with a whole number
    of periods in the record gives its index exactly; otherwise leakage spreads it over bins.

    ``method="filter"``: W_z = 4.42 a_w,rms^0.3 with a_w weighted by Sperling's continuous
    weighting B_s (vertical) or B_w = 1.25 B_s (lateral), see :func:`sperling_weighting`.
    """
    a = np.asarray(a, dtype=float)
    if a.size < 4:
        raise ValueError("Sperling index needs at least 4 samples")
    if method == "spectrum":
        n = a.size
        spec = np.fft.rfft(a - a.mean())
        amp = 2.0 * np.abs(spec) / n * 100.0  # one-sided amplitude [cm/s^2]
        if n % 2 == 0:
            amp[-1] *= 0.5  # the Nyquist bin is not doubled
        f = np.fft.rfftfreq(n, 1.0 / fs)
        f, amp = f[1:], amp[1:]
        total = np.sum(amp**3 * sperling_factor(f, direction) / f)
        return float(0.896 * total**0.1)
    if method == "filter":
        from scipy.signal import sosfilt

        aw = sosfilt(_sperling_filter(float(fs), direction), a - a.mean())
        return float(4.42 * np.sqrt(np.mean(aw**2)) ** 0.3)
    raise ValueError(f"method must be 'spectrum' or 'filter', got {method!r}")


def sperling_weighting(direction: str = "vertical") -> tuple[np.ndarray, np.ndarray]:
    """Analog B_s / B_w weighting as H(s) = b/a (s in rad/s).

    |B_s(f)| = 0.588 sqrt[(1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.2777 f^2)^2 + (1.563 f - 0.0368 f^3)^2)]
    is the modulus of 0.588 (0.25 p^2 + 1.3824 p) / (0.0368 p^3 + 0.2777 p^2 + 1.563 p + 1) with
    p = j f = s / (2 pi) (1.3824^2 = 1.911), a stable filter; B_w = 1.25 B_s.
    """
    if direction not in _SPERLING_F:
        raise ValueError(f"direction must be 'vertical' or 'lateral', got {direction!r}")
    k = 0.588 * (1.25 if direction == "lateral" else 1.0)
    c = 1.0 / (2.0 * np.pi)  # p = c s
    b = k * np.array([0.25 * c**2, np.sqrt(1.911) * c, 0.0])
    a = np.array([0.0368 * c**3, 0.2777 * c**2, 1.563 * c, 1.0])
    return b, a


def sperling_filter(fs: float, direction: str = "vertical") -> np.ndarray:
    """Digital B_s / B_w weighting (second-order sections), bilinear transform at fs [Hz]."""
    return _sperling_filter(float(fs), direction).copy()


@lru_cache(maxsize=64)
def _sperling_filter(fs: float, direction: str) -> np.ndarray:
    b, a = sperling_weighting(direction)
    return _digital(b, a, fs)


# -- EN 12299 mean comfort --------------------------------------------------------------------
def rms_blocks(x, fs: float, block_s: float = 5.0) -> np.ndarray:
    """r.m.s. of x over consecutive blocks of block_s seconds (an incomplete last block is dropped)."""
    x = np.asarray(x, dtype=float)
    n = int(round(block_s * fs))
    k = x.size // n if n > 0 else 0
    if k == 0:
        return np.empty(0)
    return np.sqrt(np.mean(x[: k * n].reshape(k, n) ** 2, axis=1))


@dataclass(frozen=True)
class MeanComfort:
    """EN 12299 mean comfort, standard method.

    Attributes
    ----------
    n_mv : float
        N_MV = 6 sqrt(a_xp95^2 + a_yp95^2 + a_zp95^2) [-].
    a_xp95, a_yp95, a_zp95 : float
        95th percentiles of the 5 s r.m.s. of the Wd (x, y) and Wb (z) weighted floor
        accelerations [m/s^2].
    blocks : int
        Number of 5 s blocks used (EN 12299 asks for 60, i.e. 5 min).
    components : tuple of str
        Axes that had data ("x" absent means a_xp95 was taken as 0).
    """

    n_mv: float
    a_xp95: float
    a_yp95: float
    a_zp95: float
    blocks: int
    components: tuple

    @property
    def rating(self) -> str:
        return comfort_class(self.n_mv)


def mean_comfort(fs: float, *, ax=None, ay=None, az=None, block_s: float = 5.0,
                 percentile: float = 95.0) -> MeanComfort:
    """EN 12299 N_MV from floor accelerations [m/s^2] sampled at fs [Hz] (EN 12299, standard method).

    Each given axis is weighted (Wd for x and y, Wb for z), its r.m.s. taken over consecutive
    ``block_s`` blocks and the ``percentile`` of those taken; a missing axis counts as 0.
    Raises ValueError when the record is shorter than one block.
    """
    p95 = {}
    blocks = None
    for axis, sig, wname in (("x", ax, "Wd"), ("y", ay, "Wd"), ("z", az, "Wb")):
        if sig is None:
            continue
        r = rms_blocks(weight(sig, fs, wname), fs, block_s)
        if r.size == 0:
            raise ValueError(f"N_MV needs at least one {block_s:g} s block; the record is "
                             f"{np.asarray(sig).size / fs:.3g} s long")
        p95[axis] = float(np.percentile(r, percentile))
        blocks = r.size
    if not p95:
        raise ValueError("N_MV needs at least one of ax, ay, az")
    x, y, z = (p95.get(k, 0.0) for k in "xyz")
    return MeanComfort(6.0 * float(np.sqrt(x * x + y * y + z * z)), x, y, z, int(blocks),
                       tuple(p95))


_CLASSES = ((1.0, "very comfortable"), (2.0, "comfortable"), (4.0, "medium"),
            (5.0, "uncomfortable"))


def comfort_class(n_mv: float) -> str:
    """EN 12299 comfort scale for N_MV."""
    for upper, label in _CLASSES:
        if n_mv < upper:
            return label
    return "very uncomfortable"
