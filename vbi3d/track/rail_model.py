"""The finite-element track: rail beams on their sleeper chains over a stretch of track.

One :class:`TrackModel` per track of a scenario, fixed in space over the stretch its wheels
cover (plus a margin).  Each beam line of the :class:`~vbi3d.track.structure.TrackStructure`
(2D: both rails vertically; 3D: each rail vertically, and laterally where the structure has
lateral data) is a chain of Euler-Bernoulli (Hermite cubic) elements, ``elements_per_bay``
per sleeper bay, nodes at the sleepers and between; under every sleeper node hangs the support
chain (pad, sleeper mass, ballast ...).  The last spring of a chain rests on its base: rigid
ground on the embankments, the deck on the bridge, where the base moves with the modes
(:attr:`TrackModel.base`).  Sleepers sit at x0 + (j + 1/2) s from the deck's start x0, so the
deck ends fall midway between two sleepers.

The ends of the stretch are free: the margin (default 15 m, many characteristic lengths) keeps
them far from every wheel.  Units: m, kg, N; rail DOFs are the displacement [m] and the slope
dw/dx [rad] at each node (for Timoshenko rails, ``[rail] beam = "timoshenko"``, the section's
rotation [rad]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from vbi3d.track.beam import beam_matrices, chain_entries, hermite, shear_parameter
from vbi3d.track.structure import BeamLine, TrackStructure

__all__ = ["TrackModel", "EMBANKMENT", "DECK", "TRANSITION"]

EMBANKMENT, DECK, TRANSITION = 0, 1, 2
"""The support zones of :attr:`TrackModel.zone` (per sleeper)."""

HALF_GAUGE = 0.7175
"""Lateral position of a rail from the track's centre line [m] (1435 mm gauge)."""


@dataclass
class LineDofs:
    """Where one beam line's DOFs are in the track model."""

    direction: str  # "z" or "y"
    side: int  # +1 left rail, -1 right rail, 0 both (2D)
    offset: int  # first rail DOF
    n_nodes: int
    phi: float = 0.0  # the elements' shear parameter (Timoshenko; 0: Euler-Bernoulli)


class TrackModel:
    """Rail beams on discrete supports over [x_start, x_end] (see the module docstring).

    Parameters
    ----------
    structure : TrackStructure
    dimension : {"2d", "3d"}
    x_start, x_end : float
        The stretch of track [m].
    deck : tuple of float
        (x0, x1) of the deck [m]: sleepers inside rest on the deck chain, outside on the
        embankment chain.
    eccentricity : float
        Lateral position of the track's centre line [m] (for the rails' positions on the deck).
    rail_rayleigh : tuple of float
        (a0 [1/s], a1 [s]): the rail elements' damping a0 M_e + a1 K_e
        (:func:`~vbi3d.track.structure.rail_rayleigh`); (0, 0): none.
    """

    def __init__(self, structure: TrackStructure, dimension: str, x_start: float,
                 x_end: float, deck: tuple = (0.0, 0.0), eccentricity: float = 0.0,
                 rail_rayleigh: tuple = (0.0, 0.0)):
        self.structure = structure
        s = structure.spacing
        ne = structure.elements_per_bay
        self.le = le = s / ne
        x0 = float(deck[0])
        # nodes on the grid x0 + s/2 + i le, sleepers where i is a multiple of ne
        i0 = int(math.floor((x_start - x0 - 0.5 * s) / le / ne)) * ne
        i1 = int(math.ceil((x_end - x0 - 0.5 * s) / le / ne)) * ne
        self.grid_origin = x0 + 0.5 * s + i0 * le
        nn = i1 - i0 + 1
        self.x_nodes = self.grid_origin + le * np.arange(nn)
        sleepers = np.arange(0, nn, ne)
        self.x_sleepers = self.x_nodes[sleepers]
        on_deck = (self.x_sleepers > deck[0]) & (self.x_sleepers < deck[1])
        # the transition zones: the embankments within transition_length of the deck's ends
        gap = np.minimum(np.abs(self.x_sleepers - deck[0]), np.abs(self.x_sleepers - deck[1]))
        in_zone = (~on_deck & (gap < structure.transition_length)
                   & (structure.transition is not None) & (deck[1] > deck[0]))
        self.zone = np.where(on_deck, DECK, np.where(in_zone, TRANSITION, EMBANKMENT))

        rows, cols, kv, cv, mv = [], [], [], [], []  # (the layers' entries, one by one)
        rail = []  # (rows, cols, K, C, M) of each line's rail elements, as arrays

        def add(i, j, k=0.0, c=0.0, m=0.0):
            rows.append(i)
            cols.append(j)
            kv.append(k)
            cv.append(c)
            mv.append(m)

        self.lines: list[LineDofs] = []
        self.sleeper_nodes = sleepers  # node index of each sleeper
        self.chain_dofs: list[list[list[int]]] = []  # per line, per sleeper: its chain's DOFs
        base = []  # (dof, k, c, x, direction, y_rail): last springs on the deck
        n = 0
        for direction, side, line in structure.lines(dimension):
            ld = LineDofs(direction, side, n, nn, shear_parameter(line, le))
            self.lines.append(ld)
            Ke, Me = beam_matrices(line.EI, line.mass, le, line.kGA, line.rho_I)
            Ce = rail_rayleigh[0] * Me + rail_rayleigh[1] * Ke
            rail.append((*chain_entries(nn - 1, n),
                         *(np.tile(Xe.ravel(), nn - 1) for Xe in (Ke, Ce, Me))))
            n += 2 * nn
            y_rail = eccentricity + side * HALF_GAUGE
            self.chain_dofs.append([])
            for j, node in enumerate(sleepers):
                first = n
                chain = (line.deck if on_deck[j] else line.transition
                         if in_zone[j] and line.transition is not None else line.embankment)
                upper = 2 * node + ld.offset  # the rail's displacement DOF
                for layer in chain.layers:
                    if layer.mass > 0.0:  # a body below: a new DOF
                        n_node = n
                        n += 1
                        add(n_node, n_node, m=layer.mass)
                        _spring(add, upper, n_node, layer.k, layer.c)
                        upper = n_node
                    else:  # rests on the base
                        add(upper, upper, layer.k, layer.c)
                        if on_deck[j]:
                            base.append((upper, layer.k, layer.c, self.x_sleepers[j],
                                         direction, y_rail))
                self.chain_dofs[-1].append(list(range(first, n)))
        self.n_dofs = n
        shape = (n, n)
        rows, cols, kv, cv, mv = (
            np.concatenate([np.asarray(own, dtype=int if a < 2 else float)] + [r[a] for r in rail])
            for a, own in enumerate((rows, cols, kv, cv, mv)))
        self.K = sp.csr_matrix((kv, (rows, cols)), shape=shape)
        self.C = sp.csr_matrix((cv, (rows, cols)), shape=shape)
        self.M = sp.csr_matrix((mv, (rows, cols)), shape=shape)
        self.base = base

    @property
    def on_deck(self) -> np.ndarray:
        """Whether each sleeper is on the deck (bool per sleeper; see ``zone``)."""
        return self.zone == DECK

    # -- interpolation ---------------------------------------------------------------------
    def line_index(self, direction: str, side: int) -> int | None:
        """The beam line carrying inputs of ``direction`` on ``side`` (2D: side 0), or None."""
        for i, ld in enumerate(self.lines):
            if ld.direction == direction and (ld.side == side or ld.side == 0):
                return i
        return None

    def rows(self, line: int, x: np.ndarray):
        """Global DOF indices (n, 4) and the Hermite rows (3, n, 4): the rail displacement,
        slope and curvature of line ``line`` at positions x [m] are rows . u[dofs]."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        ld = self.lines[line]
        t = (x - self.grid_origin) / self.le
        e = np.clip(np.floor(t).astype(int), 0, ld.n_nodes - 2)
        if np.any((t < -1e-9) | (t > ld.n_nodes - 1 + 1e-9)):
            raise ValueError("a wheel is off the modelled stretch of track")
        xi = t - e
        dofs = ld.offset + 2 * e[:, None] + np.arange(4)
        n, d, dd = hermite(xi, self.le, ld.phi)
        return dofs, np.stack([n.T, d.T, dd.T])

    def element(self, x: np.ndarray) -> np.ndarray:
        """Index of the rail element containing each x."""
        t = (np.asarray(x, dtype=float) - self.grid_origin) / self.le
        return np.clip(np.floor(t).astype(int), 0, len(self.x_nodes) - 2)

    def patch_dofs(self, line: int, first: int, last: int) -> np.ndarray:
        """The DOFs of line ``line`` on nodes first..last: rail DOFs, then the chains of the
        sleepers among those nodes."""
        ld = self.lines[line]
        rail = ld.offset + np.arange(2 * first, 2 * last + 2)
        ne = self.structure.elements_per_bay
        j0, j1 = -(-first // ne), last // ne  # sleepers on nodes first..last
        chains = [d for j in range(j0, j1 + 1) for d in self.chain_dofs[line][j]]
        return np.concatenate([rail, np.array(chains, dtype=int)])

    # -- frequency domain ------------------------------------------------------------------
    def receptance(self, x: float, frequencies, line: int = 0) -> np.ndarray:
        """Point receptance (rail displacement / force) [m/N] at x, complex, per frequency
        [Hz], with the base held fixed."""
        dofs, N = self.rows(line, [x])
        f = np.zeros(self.n_dofs)
        f[dofs[0]] = N[0, 0]
        out = []
        import scipy.sparse.linalg as spla

        for fr in np.atleast_1d(frequencies):
            w = 2 * math.pi * fr
            A = (self.K + 1j * w * self.C - w**2 * self.M).tocsc()
            u = spla.spsolve(A, f.astype(complex))
            out.append(N[0, 0] @ u[dofs[0]])
        return np.array(out)

    def static_deflection(self, x_load: float, P: float, x, line: int = 0) -> np.ndarray:
        """Rail deflection [m] at positions x under a static force P [N] (+ up) at x_load."""
        import scipy.sparse.linalg as spla

        dofs, N = self.rows(line, [x_load])
        f = np.zeros(self.n_dofs)
        f[dofs[0]] = P * N[0, 0]
        u = spla.spsolve(self.K.tocsc(), f)
        d2, N2 = self.rows(line, x)
        return np.einsum("nk,nk->n", N2[0], u[d2])


def _spring(add, i, j, k, c):
    add(i, i, k, c)
    add(j, j, k, c)
    add(i, j, -k, -c)
    add(j, i, -k, -c)


def line_for(structure: TrackStructure, dimension: str) -> BeamLine:
    """The first beam line (vertical) of a structure in a dimension."""
    return structure.lines(dimension)[0][2]
