"""Mode shapes along a line on the deck, as piecewise cubic polynomials.

A :class:`ModeLine` stores, for every mode and every segment of the line (a beam element, or the
interval between two sampled nodes of an imported mesh), the cubic polynomial in the local
coordinate xi = (x - x0) / L of three quantities: vertical displacement ``z``, lateral
displacement ``y`` and twist ``rx``.  Bending displacements come from the element's cubic Hermite
shape functions (nodal value and slope), so they and their slopes are exact at any x, not a linear
interpolation of nodal values; twist is linear within an element, as in the frame element.

Off the line (approach and exit track) every shape is zero: the ground does not move.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["ModeLine", "QUANTITIES", "hermite_coefficients", "linear_coefficients"]

QUANTITIES = ("z", "y", "rx")


def hermite_coefficients(f0, s0, f1, s1, length):
    """Power coefficients in xi of the cubic with values f0, f1 and slopes s0, s1 (d/dx).

    All arguments broadcast; returns an array with a trailing axis of 4 (c0..c3).
    """
    f0, s0, f1, s1, length = np.broadcast_arrays(f0, s0, f1, s1, length)
    c0 = f0
    c1 = length * s0
    c2 = 3.0 * (f1 - f0) - length * (2.0 * s0 + s1)
    c3 = 2.0 * (f0 - f1) + length * (s0 + s1)
    return np.stack([c0, c1, c2, c3], axis=-1)


def linear_coefficients(f0, f1):
    f0, f1 = np.broadcast_arrays(f0, f1)
    zero = np.zeros_like(f0)
    return np.stack([f0, f1 - f0, zero, zero], axis=-1)


@dataclass(frozen=True)
class ModeLine:
    """Piecewise-cubic mode shapes along x.

    Attributes
    ----------
    x0 : ndarray (ns,)
        Start of each segment [m], sorted.
    length : ndarray (ns,)
        Length of each segment [m].
    coef : dict[str, ndarray (n_modes, ns, 4)]
        Polynomial coefficients of ``z`` [m], ``y`` [m] and ``rx`` [rad] (per unit modal
        coordinate) in powers of xi.
    """

    x0: np.ndarray
    length: np.ndarray
    coef: dict

    def __post_init__(self):
        if np.any(np.diff(self.x0) < 0):
            raise ValueError("ModeLine segments must be sorted by x")
        if np.any(self.length <= 0):
            raise ValueError("ModeLine segments must have positive length")
        shapes = {c.shape for c in self.coef.values()}
        if len(shapes) != 1:
            raise ValueError(f"ModeLine coefficient arrays disagree in shape: {shapes}")

    @property
    def n_modes(self) -> int:
        return next(iter(self.coef.values())).shape[0]

    @property
    def x_start(self) -> float:
        return float(self.x0[0])

    @property
    def x_end(self) -> float:
        return float(np.max(self.x0 + self.length))

    def locate(self, x):
        """Segment index and local coordinate of each x; index -1 where x is off the line."""
        x = np.asarray(x, dtype=float)
        i = np.searchsorted(self.x0, x, side="right") - 1
        i = np.clip(i, 0, len(self.x0) - 1)
        xi = (x - self.x0[i]) / self.length[i]
        off = (xi < -1e-12) | (xi > 1.0 + 1e-12)
        return np.where(off, -1, i), np.clip(xi, 0.0, 1.0)

    def evaluate(self, x, quantity: str, derivative: int = 0, modes=None) -> np.ndarray:
        """Shape ``quantity`` (or its x-derivative) of every mode at x: array (n_modes, len(x));
        with ``modes`` (indices) only those rows, the same values."""
        seg, xi = self.locate(np.atleast_1d(x))
        coef = self.coef[quantity]
        return _polyval(coef if modes is None else coef[modes], self.length, seg, xi, derivative)

    @cached_property
    def digest(self) -> str:
        """SHA-1 (hex) of the segments and every coefficient: equal for equal lines, so that
        what is computed from a line's content can be kept for another line object equal to
        it (the deck checks of every case of a sweep on one bridge)."""
        import hashlib

        h = hashlib.sha1()
        for a in (self.x0, self.length, *(self.coef[q] for q in sorted(self.coef))):
            h.update(np.ascontiguousarray(a, float).tobytes())
            h.update(repr(np.shape(a)).encode())
        return h.hexdigest()

    @cached_property
    def _nonzero(self) -> dict:
        """Per quantity, (n_modes, segments): whether the mode's polynomial there is not zero."""
        return {q: np.any(c != 0.0, axis=2) for q, c in self.coef.items()}

    def modes_on(self, lo: float, hi: float, quantities=QUANTITIES) -> np.ndarray:
        """Indices of the modes whose ``quantities`` are not zero everywhere on [lo, hi]: the
        others evaluate to exactly 0 (and so do their derivatives) at every x in it, so a sum
        over modes there needs only these.  On a bridge of simply supported spans, the modes
        of the spans that [lo, hi] touches."""
        tol = 1e-9 * self.length  # wider than locate()'s tolerance at the segment ends
        seg = (self.x0 - tol <= hi) & (self.x0 + self.length + tol >= lo)
        nz = np.zeros(self.n_modes, bool)
        for q in quantities:
            nz |= self._nonzero[q][:, seg].any(axis=1)
        return np.flatnonzero(nz)

    def extent(self, modes, quantities=QUANTITIES) -> tuple[float, float] | None:
        """(lo, hi) [m]: the given modes' ``quantities`` are exactly 0 at every x below lo and
        above hi (lo and hi widened past locate()'s tolerance); None: 0 everywhere."""
        seg = np.zeros(len(self.x0), bool)
        for q in quantities:
            seg |= self._nonzero[q][modes].any(axis=0)
        if not seg.any():
            return None
        tol = 1e-9 * float(self.length.max())
        return (float(self.x0[seg].min()) - tol,
                float((self.x0 + self.length)[seg].max()) + tol)

    def combine(self, weights: dict[str, float]) -> np.ndarray:
        """Coefficients of a linear combination of quantities, e.g. z + e*rx."""
        return sum(w * self.coef[q] for q, w in weights.items())

    def select(self, modes) -> ModeLine:
        """The same line restricted to the given mode indices."""
        return ModeLine(self.x0, self.length, {q: c[modes] for q, c in self.coef.items()})

    def smoothed(self, length: float, *, step: float | None = None) -> ModeLine:
        """The shapes as seen at rail level through a rail on an elastic foundation.

        A rail of characteristic length L = 1/beta = (4 E I_rail / k_f)^(1/4) [m] resting on
        supports that move with the deck follows them through the influence line of a beam on
        an elastic foundation,

            w_rail(x) = integral K(x - s) w_deck(s) ds,
            K(u) = (beta / 2) exp(-beta |u|) (cos beta u + sin beta |u|),   integral K = 1,

        and, reciprocally, spreads a wheel force over the deck with the same K.  Smoothing the
        mode shapes so removes the kinks a rigid wheel would otherwise meet where the deck's
        slope jumps (abutments, joints of simply supported spans), which with stiff Hertz
        contacts make the wheels chatter.  Linear shapes are unchanged (K is symmetric with unit
        integral); the smoothed line extends ~6 L onto the approach and exit.

        Parameters
        ----------
        length : float
            Characteristic length of the rail on its supports [m], typically 0.7-1.0 m.
        step : float, optional
            Spacing of the new segments [m]; default L / 8, at most a quarter of the shortest
            segment.
        """
        if not length > 0:
            raise ValueError(f"rail characteristic length must be positive, got {length}")
        from scipy.signal import fftconvolve

        beta = 1.0 / length
        h = step or min(length / 8.0, 0.25 * float(self.length.min()))
        reach = 6.0 * length  # exp(-6) = 0.25 %: the kernel's tail beyond is negligible
        n_k = int(np.ceil(reach / h))
        u = np.arange(-n_k, n_k + 1) * h
        kernel = 0.5 * beta * np.exp(-beta * np.abs(u)) * (np.cos(beta * u)
                                                            + np.sin(beta * np.abs(u)))
        kernel *= 1.0 / (kernel.sum() * h)  # exact unit integral on the grid
        x = np.arange(self.x_start - reach, self.x_end + reach + 0.5 * h, h)
        coef = {}
        for q in QUANTITIES:
            f = self.evaluate(x, q)  # (n_modes, nx), zero off the line
            g = fftconvolve(f, kernel[None, :] * h, mode="same", axes=1)
            dg = np.gradient(g, h, axis=1)
            coef[q] = hermite_coefficients(g[:, :-1], dg[:, :-1], g[:, 1:], dg[:, 1:], h)
        return ModeLine(x[:-1], np.full(len(x) - 1, h), coef)


def _polyval(coef, length, seg, xi, derivative):
    # Horner in place on one gathered coefficient at a time: (n_modes, nx) arrays are large
    # (the deck checks evaluate 100 modes at 10^4-10^5 points), so no (n_modes, nx, 4) gather
    # and no temporaries; the same operations in the same order as the textbook form.
    if derivative not in (0, 1, 2):
        raise ValueError("derivative must be 0, 1 or 2")
    on = seg >= 0
    s = np.where(on, seg, 0)
    c = [coef[:, s, k] for k in range(derivative, 4)]  # c[0] = c_derivative ... c[-1] = c3
    v = c[-1]
    if derivative == 0:  # c0 + xi (c1 + xi (c2 + xi c3))
        v *= xi
        v += c[2]
        v *= xi
        v += c[1]
        v *= xi
        v += c[0]
    elif derivative == 1:  # (c1 + xi (2 c2 + 3 xi c3)) / L
        v *= 3.0 * xi
        v += 2.0 * c[1]
        v *= xi
        v += c[0]
        v /= length[s]
    else:  # (2 c2 + 6 xi c3) / L^2
        v *= 6.0 * xi
        v += 2.0 * c[0]
        v /= length[s] ** 2
    if not on.all():
        v[:, ~on] = 0.0
    return v
