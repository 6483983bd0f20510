"""The rail's beam element: Euler-Bernoulli's (Hermite cubics) or Timoshenko's (shear and
rotary inertia), its stiffness, consistent mass and the shape functions that place a wheel on
it.  Plain NumPy on scalars, so that the track model (:mod:`vbi3d.track.rail_model`) and the
structures' checks (:mod:`vbi3d.track.structure`) share it.  SI units: m, kg, N.
"""

from __future__ import annotations

import numpy as np

__all__ = ["hermite", "rotations", "beam_matrices", "shear_parameter", "chain_entries",
           "assembled", "simply_supported_frequencies"]


def hermite(xi: np.ndarray, le: float, phi: float = 0.0):
    """The displacement shape functions (4, n) of a beam element of length le [m] and their
    first and second x-derivatives at local coordinates xi = (x - x_a) / le: Hermite's cubics
    for an Euler-Bernoulli element (phi = 0); for a Timoshenko element with
    phi = 12 E I / (kappa G A le^2) the cubics of its exact static solution (the
    interdependent interpolation of Friedman & Kosmatka 1993), with the nodes' rotations as
    the second and fourth DOFs."""
    xi = np.asarray(xi, dtype=float)
    f = 1.0 / (1.0 + phi)
    h = 0.5 * phi
    n = f * np.array([1 - 3 * xi**2 + 2 * xi**3 + phi * (1 - xi),
                      le * (xi - 2 * xi**2 + xi**3 + h * (xi - xi**2)),
                      3 * xi**2 - 2 * xi**3 + phi * xi,
                      le * (-xi**2 + xi**3 - h * (xi - xi**2))])
    d = f * np.array([-6 * xi + 6 * xi**2 - phi, le * (1 - 4 * xi + 3 * xi**2 + h * (1 - 2 * xi)),
                      6 * xi - 6 * xi**2 + phi,
                      le * (-2 * xi + 3 * xi**2 - h * (1 - 2 * xi))]) / le
    dd = f * np.array([-6 + 12 * xi, le * (-4 + 6 * xi - phi), 6 - 12 * xi,
                       le * (-2 + 6 * xi + phi)]) / le**2
    return n, d, dd


def rotations(xi: np.ndarray, le: float, phi: float):
    """The rotation shape functions (4, n) of a Timoshenko element (Friedman & Kosmatka 1993),
    for its rotary inertia: the section's rotation at xi from (w1, theta1, w2, theta2)."""
    xi = np.asarray(xi, dtype=float)
    f = 1.0 / (1.0 + phi)
    return f * np.array([6 * (xi**2 - xi) / le, 1 - 4 * xi + 3 * xi**2 + phi * (1 - xi),
                         -6 * (xi**2 - xi) / le, -2 * xi + 3 * xi**2 + phi * xi])


_GAUSS = np.polynomial.legendre.leggauss(4)  # exact for the elements' degree-6 integrands


def beam_matrices(EI: float, m: float, le: float, kGA: float = 0.0, rho_I: float = 0.0):
    """Stiffness and consistent mass of a beam element (w1, w1', w2, w2'): Euler-Bernoulli's
    (``kGA`` = 0), or Timoshenko's with the shear stiffness ``kGA`` = kappa G A [N] and the
    rotary inertia ``rho_I`` [kg m] per length (w1, theta1, w2, theta2; the stiffness of
    Przemieniecki 1968, the mass of the shape functions of :func:`hermite` and
    :func:`rotations` integrated)."""
    L = le
    if kGA <= 0.0:
        K = EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                                  [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])
        M = m * L / 420 * np.array([[156, 22 * L, 54, -13 * L],
                                    [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                                    [54, 13 * L, 156, -22 * L],
                                    [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])
        return K, M
    phi = 12.0 * EI / (kGA * L * L)
    K = EI / ((1.0 + phi) * L**3) * np.array(
        [[12, 6 * L, -12, 6 * L], [6 * L, (4 + phi) * L**2, -6 * L, (2 - phi) * L**2],
         [-12, -6 * L, 12, -6 * L], [6 * L, (2 - phi) * L**2, -6 * L, (4 + phi) * L**2]])
    xg, wg = 0.5 * (_GAUSS[0] + 1.0), 0.5 * _GAUSS[1]
    N = hermite(xg, L, phi)[0]
    R = rotations(xg, L, phi)
    M = L * ((m * N * wg) @ N.T + (rho_I * R * wg) @ R.T)
    return K, M


def shear_parameter(line, le: float) -> float:
    """phi = 12 E I / (kappa G A le^2) of a beam line's elements (0: Euler-Bernoulli)."""
    return 12.0 * line.EI / (line.kGA * le * le) if line.kGA > 0.0 else 0.0


def chain_entries(elements: int, first: int = 0):
    """Rows and columns (16 elements,) of the entries of a chain of equal elements, DOFs
    (w, slope or rotation) node after node from ``first``: each element's 4 x 4, row by row,
    the order of ``np.tile(Ke.ravel(), elements)``."""
    d = first + 2 * np.arange(elements)[:, None] + np.arange(4)
    return np.repeat(d, 4, axis=1).ravel(), np.tile(d, (1, 4)).ravel()


def assembled(EI: float, m: float, le: float, elements: int, kGA: float = 0.0,
              rho_I: float = 0.0):
    """Stiffness and mass (dense) of a straight beam of ``elements`` equal elements of length
    ``le`` [m], free ends: DOFs (w, slope or rotation) node after node."""
    nd = 2 * (elements + 1)
    rows, cols = chain_entries(elements)
    out = []
    for Xe in beam_matrices(EI, m, le, kGA, rho_I):
        X = np.zeros((nd, nd))
        np.add.at(X, (rows, cols), np.tile(Xe.ravel(), elements))
        out.append(X)
    return tuple(out)


def simply_supported_frequencies(line, span: float, elements: int) -> np.ndarray:
    """Natural frequencies [Hz] of a beam line's rail (``line``: EI, mass, kGA, rho_I) as a
    simply supported span [m] of ``elements`` elements (w = 0 at both ends), ascending."""
    import scipy.linalg

    K, M = assembled(line.EI, line.mass, span / elements, elements, line.kGA, line.rho_I)
    free = np.array([i for i in range(len(K)) if i not in (0, len(K) - 2)])
    lam = scipy.linalg.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True)
    return np.sqrt(lam) / (2 * np.pi)
