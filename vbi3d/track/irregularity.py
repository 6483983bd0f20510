"""Track irregularities as functions of the track position x.

An :class:`Irregularity` holds four component profiles (elevation v, alignment a, cross level c,
gauge g) and a taper.  Evaluated at any array of positions x [m] it gives the components and the
rail values

    z_L = v + c/2,   z_R = v - c/2,   y_L = a + g/2,   y_R = a - g/2      [m]

(left = +y for a train running towards +x), with their slopes d/dx [-].  A wheel at x(t) running
at speed V sees the rail velocity V dr/dx.

Profiles are sums of cosines r(x) = sum_k a_k cos(Omega_k x + phi_k), so slopes are analytic.
Two evaluation paths, same interface (:meth:`Irregularity.at`, :meth:`Irregularity.rails`):

* exact: the cosine sums themselves (vectorised, chunked; a spectral sum of ~2000 terms is
  evaluated by Horner's rule in z = exp(i dOmega x)).  For checks and short arrays.
* tabulated, **the engine's fast path**: :meth:`Irregularity.sampled` returns an
  :class:`Irregularity` whose profiles are tables on a fine uniform grid (default step: shortest
  wavelength / 20), interpolated by cubic Hermite polynomials built from the analytic slopes
  (value error ~ (Omega h)^4/384, below 1e-4 of the amplitude).  The four components share one
  fused table, so one call gives all rails of all wheels.  Random profiles are tabulated over
  their full period by FFT (exact at the nodes, valid for every x); semi-periodic ones over
  [x_start, x_end], with exact evaluation outside.  Evaluate per time step (all wheels), or
  pre-evaluate every step before the loop: x = x0 + V t is known in advance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Protocol

import numpy as np

from vbi3d.track import semi_periodic
from vbi3d.track.psd import COMPONENTS, Spectrum, get_spectrum

__all__ = [
    "RAILS",
    "CosineSum",
    "HermiteTable",
    "Irregularity",
    "RailGeometry",
    "Taper",
    "Zero",
]

RAILS = ("z_left", "z_right", "y_left", "y_right")
"""Order of the rail values returned by :meth:`Irregularity.rails`."""

_CHUNK = 2_000_000  # max size of one (points x terms) block in the cosine sums

# The tables of Irregularity.sampled() for spectral profiles, by what they depend on: a sweep
# over speeds samples the same profile for every case.  One set is 34 MB for perf_ref: one is kept.
_TABLES: dict = {}
_TABLES_KEPT = 1


# -- component profiles ----------------------------------------------------------------------
class Profile(Protocol):
    """One scalar profile r(x) [m]."""

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Value r(x) [m] and slope dr/dx [-] at the positions x [m]."""
        ...


@dataclass(frozen=True, eq=False)
class Zero:
    """A profile that is zero everywhere."""

    def __call__(self, x):
        z = np.zeros(np.shape(x))
        return z, z.copy()

    @property
    def max_wavenumber(self) -> float:
        return 0.0


@dataclass(frozen=True, eq=False)
class CosineSum:
    """r(x) = sum_k a_k cos(Omega_k x + phi_k), slope -sum_k a_k Omega_k sin(Omega_k x + phi_k).

    Attributes
    ----------
    amplitude : ndarray
        a_k [m].
    wavenumber : ndarray
        Omega_k [rad/m] (wavelength 2 pi / Omega_k).
    phase : ndarray
        phi_k [rad].
    d_omega : float or None
        For a spectral profile, the spacing of the frequency grid Omega_k = (m + k + 1/2) dOmega
        (m integer); it makes the profile periodic with period 4 pi/dOmega and enables the FFT
        table of :meth:`Irregularity.sampled`.  ``None`` for other sums.
    """

    amplitude: np.ndarray
    wavenumber: np.ndarray
    phase: np.ndarray
    d_omega: float | None = None

    def __post_init__(self):
        a, w, p = (np.asarray(v, dtype=float).ravel() for v in
                   (self.amplitude, self.wavenumber, self.phase))
        if not (a.shape == w.shape == p.shape):
            raise ValueError(
                f"amplitude, wavenumber and phase differ in length: {a.size}, {w.size}, {p.size}"
            )
        object.__setattr__(self, "amplitude", a)
        object.__setattr__(self, "wavenumber", w)
        object.__setattr__(self, "phase", p)

    @property
    def max_wavenumber(self) -> float:
        return float(self.wavenumber.max()) if self.wavenumber.size else 0.0

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        if self.d_omega is not None and self.amplitude.size > 64:
            return self._horner(x)
        flat = x.ravel()
        val = np.zeros(flat.size)
        slope = np.zeros(flat.size)
        n = max(self.amplitude.size, 1)
        step = max(1, _CHUNK // n)
        a, w, p = self.amplitude, self.wavenumber, self.phase
        aw = a * w
        for i in range(0, flat.size, step):
            arg = np.multiply.outer(flat[i:i + step], w)
            arg += p
            val[i:i + step] = np.cos(arg) @ a
            slope[i:i + step] = -(np.sin(arg) @ aw)
        return val.reshape(x.shape), slope.reshape(x.shape)

    def _horner(self, x):
        """Uniform grid Omega_k = Omega_0 + k dOmega: the sum is a polynomial in
        z = exp(i dOmega x), evaluated by Horner's rule (N complex multiply-adds per point
        instead of N cosines and N sines)."""
        flat = x.ravel()
        b = self.amplitude * np.exp(1j * self.phase)
        bd = 1j * self.wavenumber * b
        o0 = self.wavenumber[0]
        val = np.empty(flat.size)
        slope = np.empty(flat.size)
        step = 1 << 15
        for i in range(0, flat.size, step):
            xs = flat[i:i + step]
            z = np.exp(1j * self.d_omega * xs)
            acc = np.full(xs.size, b[-1])
            dacc = np.full(xs.size, bd[-1])
            for k in range(b.size - 2, -1, -1):
                acc *= z
                acc += b[k]
                dacc *= z
                dacc += bd[k]
            e0 = np.exp(1j * o0 * xs)
            val[i:i + step] = (acc * e0).real
            slope[i:i + step] = (dacc * e0).real
        return val.reshape(x.shape), slope.reshape(x.shape)


@dataclass(frozen=True, eq=False)
class HermiteTable:
    """A profile tabulated on x_j = x0 + j h with values and slopes; cubic Hermite in between.

    Attributes
    ----------
    x0, h : float
        First node and step [m].
    values, slopes : ndarray
        r and dr/dx at the nodes, shape (M,) or (M, k) for k profiles on one grid (then the
        results have shape x.shape + (k,)).
    period : bool
        If true the table holds one period (node M is node 0 again) and is valid for every x.
    outside : Profile or None
        Exact profile used where a non-periodic table does not reach.
    """

    x0: float
    h: float
    values: np.ndarray
    slopes: np.ndarray
    period: bool = False
    outside: Profile | None = None

    def __post_init__(self):
        y = np.asarray(self.values, dtype=float)
        d = np.asarray(self.slopes, dtype=float)
        if y.shape != d.shape or y.shape[0] < 2:
            raise ValueError(f"values and slopes need one shape with >= 2 nodes: "
                             f"{y.shape}, {d.shape}")
        object.__setattr__(self, "values", y)
        object.__setattr__(self, "slopes", d)

    @cached_property
    def _coef(self) -> np.ndarray:
        """Cubic coefficients per interval in t = (x - x_j)/h, built on first use: c_k (first
        axis) of every interval, so that each is gathered from one contiguous array."""
        y, d = self.values, self.slopes
        if self.period:  # node M is node 0 again
            y1, d1 = np.roll(y, -1, axis=0), np.roll(d, -1, axis=0)
            y0, d0 = y, d
        else:
            y0, y1, d0, d1 = y[:-1], y[1:], d[:-1], d[1:]
        m0, m1 = self.h * d0, self.h * d1
        return np.stack([y0, m0, 3 * (y1 - y0) - 2 * m0 - m1, 2 * (y0 - y1) + m0 + m1])

    @property
    def max_wavenumber(self) -> float:
        return math.pi / self.h  # what the grid can represent; used only to pick plot steps

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        coef = self._coef
        n = coef.shape[1]  # number of intervals
        s = (x - self.x0) / self.h
        j = np.floor(s)
        t = s - j
        j = j.astype(np.int64)
        inside = None
        if self.period:
            j %= n
        else:
            inside = (j >= 0) & (j < n) | (s == n)
            j = np.clip(j, 0, n - 1)
            t = s - j  # t = 1 at the last node
        if coef.ndim > 2:  # stacked columns
            t = t[..., None]
        c0, c1, c2, c3 = (np.take(coef[k], j, axis=0) for k in range(4))
        # val = c0 + t (c1 + t (c2 + t c3)), dval = (c1 + t (2 c2 + 3 t c3)) / h, in place
        val = t * c3
        val += c2
        val *= t
        val += c1
        val *= t
        val += c0
        dval = 3.0 * t * c3
        dval += 2.0 * c2
        dval *= t
        dval += c1
        dval /= self.h
        if inside is not None and not inside.all():
            if self.outside is None:
                raise ValueError(
                    f"x outside the tabulated range [{self.x0}, {self.x0 + n * self.h}] m"
                )
            out = ~inside
            val[out], dval[out] = self.outside(x[out])
        return val, dval


# -- taper -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Taper:
    """Smooth weight w(x) in [0, 1] applied to every component.

    w = 0 before ``x_start``; it rises over ``run_in`` with the quintic smoothstep
    w = s^3 (10 - 15 s + 6 s^2), s = (x - x_start)/run_in (continuous value, slope and
    curvature); w = 1 afterwards.  With ``run_out > 0`` it falls likewise over the last
    ``run_out`` before ``x_end`` and is 0 beyond; with ``run_out = 0`` the profile continues past
    ``x_end``.
    """

    x_start: float
    x_end: float
    run_in: float = 0.0
    run_out: float = 0.0

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        f_in, df_in = _ramp(x, self.x_start, self.run_in, 1.0)
        f_out, df_out = _ramp(x, self.x_end, self.run_out, -1.0)
        return f_in * f_out, df_in * f_out + f_in * df_out


def _ramp(x, edge, length, sign):
    """One taper edge: quintic smoothstep from 0 at ``edge`` to 1 at ``edge + sign*length``."""
    if length <= 0.0:
        if sign > 0:
            return np.where(x >= edge, 1.0, 0.0), np.zeros(x.shape)
        return np.ones(x.shape), np.zeros(x.shape)
    s = np.clip(sign * (x - edge) / length, 0.0, 1.0)
    f = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    df = 30.0 * s * s * (1.0 - s) ** 2 * sign / length
    return f, df


# -- results ---------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class RailGeometry:
    """Components and rail values at some positions (all arrays of the shape of x) [m or -].

    :meth:`Irregularity.at` returns two of these: the values [m] and the slopes d/dx [-].
    """

    elevation: np.ndarray
    alignment: np.ndarray
    cross_level: np.ndarray
    gauge: np.ndarray

    @property
    def z_left(self) -> np.ndarray:
        return self.elevation + 0.5 * self.cross_level

    @property
    def z_right(self) -> np.ndarray:
        return self.elevation - 0.5 * self.cross_level

    @property
    def y_left(self) -> np.ndarray:
        return self.alignment + 0.5 * self.gauge

    @property
    def y_right(self) -> np.ndarray:
        return self.alignment - 0.5 * self.gauge

    def rails(self) -> np.ndarray:
        """Array of shape (4, *x.shape): z_left, z_right, y_left, y_right (see :data:`RAILS`)."""
        return np.stack([self.z_left, self.z_right, self.y_left, self.y_right])


# -- the irregularity ------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Irregularity:
    """Irregular track: four component profiles and a taper, evaluated at any x [m].

    Build one with :meth:`none`, :meth:`from_psd`, :meth:`fra_semi_periodic` or
    :func:`vbi3d.track.irregularity_from_table`.

    Attributes
    ----------
    elevation, alignment, cross_level, gauge : Profile
        Untapered component profiles: callables x -> (r, dr/dx).  Cross level is the elevation
        difference z_L - z_R [m]; gauge the deviation y_L - y_R from the nominal gauge [m].
    taper : Taper
        Extent (x_start, x_end) [m] and run-in/run-out lengths [m].
    label : str
        What it is, for plots and logs.

    Examples
    --------
    >>> irr = Irregularity.from_psd("fra-psd", fra_class=6, x_start=-100.0, x_end=200.0, seed=1)
    >>> values, slopes = irr.at(np.linspace(0.0, 100.0, 5))
    >>> values.z_left.shape
    (5,)
    """

    elevation: Profile = field(default_factory=Zero)
    alignment: Profile = field(default_factory=Zero)
    cross_level: Profile = field(default_factory=Zero)
    gauge: Profile = field(default_factory=Zero)
    taper: Taper = field(default_factory=lambda: Taper(-math.inf, math.inf))
    label: str = "no irregularity"

    stacked: HermiteTable | None = field(default=None, repr=False)
    """Set by :meth:`sampled`: the four component tables fused on one grid (columns in the
    order of :data:`COMPONENTS`), so one evaluation serves all components."""

    # -- evaluation --------------------------------------------------------------------------
    def at(self, x) -> tuple[RailGeometry, RailGeometry]:
        """Values [m] and slopes d/dx [-] at the positions ``x`` [m] (any shape)."""
        c, dc = self._components(x)
        return RailGeometry(*np.moveaxis(c, -1, 0)), RailGeometry(*np.moveaxis(dc, -1, 0))

    def rails(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Rail values [m] and slopes [-], each of shape (4, *x.shape), in the order of
        :data:`RAILS` (z_left, z_right, y_left, y_right).

        On a :meth:`sampled` irregularity this is the engine's fast path, either per time step
        (all wheels at once) or for all steps at once before the time loop, e.g.
        ``x = x0[None, :] + v * t[:, None]``.
        """
        values, slopes = self.rails_stacked(x)
        return np.moveaxis(values, -1, 0), np.moveaxis(slopes, -1, 0)

    def rails_stacked(self, x) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`rails` with the rails on the last axis: each of shape (*x.shape, 4), C order.

        Evaluated :data:`_RAIL_CHUNK` positions at a time, so that the tables' intermediate
        arrays stay in the cache however many positions are asked for; the same values."""
        x = np.asarray(x, dtype=float)
        flat = x.reshape(-1)
        values, slopes = np.empty((flat.size, 4)), np.empty((flat.size, 4))
        for a in range(0, flat.size, _RAIL_CHUNK):
            b = min(a + _RAIL_CHUNK, flat.size)
            c, dc = self._components(flat[a:b])
            _to_rails(c, values[a:b])
            _to_rails(dc, slopes[a:b])
        return values.reshape(x.shape + (4,)), slopes.reshape(x.shape + (4,))

    def _components(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Tapered components and slopes, shape x.shape + (4,)."""
        x = np.asarray(x, dtype=float)
        if self.stacked is not None:
            c, dc = self.stacked(x)
        else:
            pairs = [getattr(self, name)(x) for name in COMPONENTS]
            c = np.stack([p[0] for p in pairs], axis=-1)
            dc = np.stack([p[1] for p in pairs], axis=-1)
        tp = self.taper
        if x.size and x.min() >= tp.x_start + tp.run_in and (
            tp.run_out <= 0.0 or x.max() <= tp.x_end - tp.run_out
        ):
            return c, dc  # w = 1, w' = 0 everywhere: skip the taper
        w, dw = tp(x)
        w, dw = w[..., None], dw[..., None]
        return w * c, dw * c + w * dc

    @property
    def is_zero(self) -> bool:
        return all(isinstance(getattr(self, n), Zero) for n in COMPONENTS)

    @property
    def min_wavelength(self) -> float:
        """Shortest wavelength present [m] (inf for no irregularity)."""
        k = max(getattr(getattr(self, n), "max_wavenumber", 0.0) for n in COMPONENTS)
        return 2.0 * math.pi / k if k > 0 else math.inf

    # -- tabulation --------------------------------------------------------------------------
    def sampled(self, dx: float | None = None, *, max_points: int = 4_000_000) -> Irregularity:
        """The same irregularity with each profile tabulated for cubic Hermite interpolation.

        Parameters
        ----------
        dx : float, optional
            Table step [m]; default the shortest wavelength / 20 (value error below ~1e-4 of the
            amplitude of the shortest wave, slope error below ~1e-3).
        max_points : int
            Refuse tables longer than this (per profile).

        Spectral profiles (:class:`CosineSum` with ``d_omega``) are tabulated over their period
        by FFT and are valid for every x.  Others are tabulated over [x_start, x_end] and fall
        back to exact evaluation outside.
        """
        if dx is None:
            dx = self.min_wavelength / 20.0
        if not dx > 0:
            raise ValueError(f"dx must be positive, got {dx!r}")
        key = self._table_key(dx, max_points)
        hit = _TABLES.get(key) if key is not None else None
        if hit is None:
            profiles = {}
            for name in COMPONENTS:
                p = getattr(self, name)
                if isinstance(p, CosineSum):
                    p = _tabulate(p, dx, self.taper, max_points)
                profiles[name] = p
            hit = (profiles, _fuse(self, profiles))
            if key is not None:
                while len(_TABLES) >= _TABLES_KEPT:
                    _TABLES.pop(next(iter(_TABLES)))
                _TABLES[key] = hit
        return replace(self, **hit[0], stacked=hit[1])

    def _table_key(self, dx: float, max_points: int):
        """What the periodic tables of :meth:`sampled` depend on: every profile's terms, the
        step and the grid's origin (the taper's start); None unless every profile is spectral
        (periodic) or zero."""
        import hashlib

        parts = []
        for name in COMPONENTS:
            p = getattr(self, name)
            if isinstance(p, Zero):
                parts.append(None)
            elif isinstance(p, CosineSum) and p.d_omega is not None:
                h = hashlib.sha1()
                for a in (p.amplitude, p.wavenumber, p.phase):
                    h.update(np.ascontiguousarray(a, float).tobytes())
                parts.append((h.hexdigest(), float(p.d_omega)))
            else:
                return None
        return (tuple(parts), float(dx), int(max_points), float(self.taper.x_start))

    # -- constructors ------------------------------------------------------------------------
    @classmethod
    def none(cls, x_start: float = -math.inf, x_end: float = math.inf) -> Irregularity:
        """A perfect track: all components zero (the extent [m] only labels plots)."""
        return cls(taper=Taper(float(x_start), float(x_end)))

    @classmethod
    def from_psd(
        cls,
        spectrum: str | Spectrum,
        *,
        x_start: float,
        x_end: float,
        seed: int = 0,
        fra_class: int | None = None,
        wavelengths: tuple[float, float] | None = None,
        n_frequencies: int | None = None,
        run_in: float = 20.0,
        run_out: float = 0.0,
        components: tuple[str, ...] = COMPONENTS,
        scale: float = 1.0,
    ) -> Irregularity:
        """Random profiles from one-sided PSDs by spectral representation.

        r(x) = sum_k sqrt(2 G(Omega_k) dOmega) cos(Omega_k x + phi_k), phi_k ~ U[0, 2 pi),
        independent phase sets per component, drawn from ``numpy.random.default_rng([seed, i])``
        (i = component index), so a seed gives the same profile on every machine.

        Parameters
        ----------
        spectrum : str or Spectrum
            Registered name (``"fra-psd"``, ``"german-low"``, ``"german-high"``,
            ``"chinese-ballastless"``) or a spectrum object.
        x_start, x_end : float
            Extent of the irregular track, approach and exit included [m].
        seed : int
            Seed of the random phases.
        fra_class : int, optional
            FRA class 1-6 (``"fra-psd"`` only).
        wavelengths : (float, float), optional
            Band (lambda_min, lambda_max) [m]; default the spectrum's ``band_m``.
        n_frequencies : int, optional
            Number of cosines N; default max(2048, the next power of two that makes the repeat
            length 2 pi/dOmega at least x_end - x_start).
        run_in, run_out : float
            Taper lengths after x_start and before x_end [m] (see :class:`Taper`).
        components : tuple of str
            Components to generate; the others are zero.
        scale : float
            Factor on every amplitude.
        """
        if isinstance(spectrum, str):
            params = {} if fra_class is None else {"fra_class": fra_class}
            spectrum = get_spectrum(spectrum, **params)
        lam_min, lam_max = wavelengths or spectrum.band_m
        if not 0 < lam_min < lam_max:
            raise ValueError(f"need 0 < lambda_min < lambda_max, got {lam_min}, {lam_max} m")
        _check_extent(x_start, x_end)
        _check_components(components)
        o_lo, o_hi = 2.0 * math.pi / lam_max, 2.0 * math.pi / lam_min
        if n_frequencies is None:
            need = (o_hi - o_lo) * (x_end - x_start) / (2.0 * math.pi)
            n_frequencies = max(2048, 1 << max(0, math.ceil(math.log2(max(need, 1.0)))))
        omega, d_omega = _frequency_grid(o_lo, o_hi, int(n_frequencies))
        profiles = {}
        for i, name in enumerate(COMPONENTS):
            rng = np.random.default_rng([int(seed), i])
            phase = rng.uniform(0.0, 2.0 * math.pi, omega.size)
            if name in components:
                amp = scale * np.sqrt(2.0 * spectrum.psd(name, omega) * d_omega)
                profiles[name] = CosineSum(amp, omega, phase, d_omega)
        return cls(
            **profiles,
            taper=Taper(float(x_start), float(x_end), float(run_in), float(run_out)),
            label=f"{spectrum.label}, {lam_min:g}-{lam_max:g} m, seed {seed}",
        )

    @classmethod
    def fra_semi_periodic(
        cls,
        fra_class: int = 6,
        *,
        x_start: float,
        x_end: float,
        seed: int = 0,
        run_in: float = 20.0,
        run_out: float = 0.0,
        components: tuple[str, ...] = COMPONENTS,
        **params,
    ) -> Irregularity:
        """FRA semi-periodic profiles (Dinh et al., Section 3.3, Eqs 22-27).

        ``x_start``, ``x_end``, ``run_in``, ``run_out``, ``components`` as for
        :meth:`from_psd`; ``seed`` and the other parameters (lengths, numbers of harmonics,
        ``scale``) as for :func:`vbi3d.track.semi_periodic.terms`.
        """
        found = semi_periodic.terms(fra_class, seed=seed, **params)
        _check_extent(x_start, x_end)
        _check_components(components)
        return cls(
            **{name: CosineSum(*found[name]) for name in COMPONENTS if name in components},
            taper=Taper(float(x_start), float(x_end), float(run_in), float(run_out)),
            label=f"FRA class {fra_class} semi-periodic, seed {seed}",
        )


# -- helpers -------------------------------------------------------------------------------
_TO_RAILS = np.array([
    [1.0, 0.0, 0.5, 0.0],   # z_left  = v + c/2
    [1.0, 0.0, -0.5, 0.0],  # z_right = v - c/2
    [0.0, 1.0, 0.0, 0.5],   # y_left  = a + g/2
    [0.0, 1.0, 0.0, -0.5],  # y_right = a - g/2
])


_RAIL_CHUNK = 16_384  # positions per block of Irregularity.rails_stacked


def _to_rails(c: np.ndarray, out: np.ndarray) -> None:
    """The rails (..., 4) of the components c (..., 4), written to ``out``: _TO_RAILS as
    sums (x 1, x 0.5 and x 0 are exact, so these are the matrix product's values)."""
    half = 0.5 * c[..., 2]
    np.add(c[..., 0], half, out=out[..., 0])
    np.subtract(c[..., 0], half, out=out[..., 1])
    np.multiply(0.5, c[..., 3], out=half)
    np.add(c[..., 1], half, out=out[..., 2])
    np.subtract(c[..., 1], half, out=out[..., 3])


@dataclass(frozen=True, eq=False)
class _Stack:
    """Exact evaluation of the four profiles, stacked on a trailing axis."""

    profiles: tuple

    def __call__(self, x):
        pairs = [p(x) for p in self.profiles]
        return (np.stack([p[0] for p in pairs], axis=-1),
                np.stack([p[1] for p in pairs], axis=-1))


def _fuse(irr: Irregularity, tables: dict) -> HermiteTable | None:
    """One table with four columns if every non-zero profile is a table on the same grid."""
    grids = {(t.x0, t.h, t.values.shape[0], t.period) for t in tables.values()
             if isinstance(t, HermiteTable)}
    if len(grids) != 1 or not all(isinstance(t, HermiteTable | Zero) for t in tables.values()):
        return None
    x0, h, m, period = grids.pop()
    values, slopes = np.zeros((m, 4)), np.zeros((m, 4))
    for i, name in enumerate(COMPONENTS):
        t = tables[name]
        if isinstance(t, HermiteTable):
            values[:, i], slopes[:, i] = t.values, t.slopes
    outside = None if period else _Stack(tuple(getattr(irr, n) for n in COMPONENTS))
    return HermiteTable(x0, h, values, slopes, period=period, outside=outside)
def _check_extent(x_start, x_end):
    if not (math.isfinite(x_start) and math.isfinite(x_end) and x_end > x_start):
        raise ValueError(f"need finite x_start < x_end, got {x_start}, {x_end} m")


def _check_components(components):
    bad = [c for c in components if c not in COMPONENTS]
    if bad:
        raise ValueError(f"unknown component {bad[0]!r} (known: {', '.join(COMPONENTS)})")


def _frequency_grid(o_lo: float, o_hi: float, n: int) -> tuple[np.ndarray, float]:
    """Bin centres Omega_k = o_lo + (k + 1/2) dOmega with 2 o_lo/dOmega an integer.

    dOmega is adjusted from (o_hi - o_lo)/n so that m = o_lo/dOmega is a multiple of 1/2:
    then every 2 Omega_k/dOmega is an integer and the sum has period 4 pi/dOmega.  The lower
    band edge is kept exactly, the upper one moves by at most dOmega/2, and the number of
    frequencies changes by a factor within 1 +- 1/(4m) (m ~ 13 for the FRA default).
    """
    if n < 1:
        raise ValueError(f"n_frequencies must be positive, got {n}")
    d0 = (o_hi - o_lo) / n
    m = max(1, round(2.0 * o_lo / d0)) / 2.0
    d_omega = o_lo / m
    n = max(1, round((o_hi - o_lo) / d_omega))
    return o_lo + (np.arange(n) + 0.5) * d_omega, d_omega


def _tabulate(p: CosineSum, dx: float, taper: Taper, max_points: int) -> HermiteTable:
    if p.d_omega is not None:
        period = 4.0 * math.pi / p.d_omega
        q = np.rint(2.0 * p.wavenumber / p.d_omega).astype(np.int64)  # odd FFT bins
        m = 1 << math.ceil(math.log2(max(period / dx, 2 * (q.max() + 1))))
        if m > max_points:
            raise ValueError(
                f"the table would need {m} points (period {period:.0f} m at dx = {dx:g} m); "
                "raise dx or max_points, or evaluate exactly with at()"
            )
        h = period / m
        x0 = taper.x_start if math.isfinite(taper.x_start) else 0.0
        b = np.zeros(m, dtype=complex)
        b[q] = p.amplitude * np.exp(1j * (p.phase + p.wavenumber * x0))
        values = np.fft.ifft(b).real * m
        b[q] *= 1j * p.wavenumber
        slopes = np.fft.ifft(b).real * m
        return HermiteTable(x0, h, values, slopes, period=True)
    lo, hi = taper.x_start, taper.x_end
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError("a non-periodic profile needs a finite extent to be tabulated")
    m = math.ceil((hi - lo) / dx) + 1
    if m > max_points:
        raise ValueError(
            f"the table would need {m} points over [{lo:g}, {hi:g}] m at dx = {dx:g} m; "
            "raise dx or max_points, or evaluate exactly with at()"
        )
    h = (hi - lo) / (m - 1)
    values, slopes = p(lo + h * np.arange(m))
    return HermiteTable(lo, h, values, slopes, period=False, outside=p)
