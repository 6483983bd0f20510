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

    def evaluate(self, x, quantity: str, derivative: int = 0) -> np.ndarray:
        """Shape ``quantity`` (or its x-derivative) of every mode at x: array (n_modes, len(x))."""
        seg, xi = self.locate(np.atleast_1d(x))
        return _polyval(self.coef[quantity], self.length, seg, xi, derivative)

    def combine(self, weights: dict[str, float]) -> np.ndarray:
        """Coefficients of a linear combination of quantities, e.g. z + e*rx."""
        return sum(w * self.coef[q] for q, w in weights.items())

    def select(self, modes) -> ModeLine:
        """The same line restricted to the given mode indices."""
        return ModeLine(self.x0, self.length, {q: c[modes] for q, c in self.coef.items()})


def _polyval(coef, length, seg, xi, derivative):
    c = coef[:, np.maximum(seg, 0), :]  # (n_modes, nx, 4)
    if derivative == 0:
        v = c[..., 0] + xi * (c[..., 1] + xi * (c[..., 2] + xi * c[..., 3]))
    elif derivative == 1:
        v = (c[..., 1] + xi * (2.0 * c[..., 2] + 3.0 * xi * c[..., 3])) / length[np.maximum(seg, 0)]
    elif derivative == 2:
        v = (2.0 * c[..., 2] + 6.0 * xi * c[..., 3]) / length[np.maximum(seg, 0)] ** 2
    else:
        raise ValueError("derivative must be 0, 1 or 2")
    return np.where(seg >= 0, v, 0.0)
