"""A bridge deck of two-node 3D frame elements and its eigen-solution.

The deck is a line of elements along x (the shear-centre axis).  Each node has six DOFs
``ux, uy, uz, rx, ry, rz``.  An element has linear axial and torsion fields and Euler-Bernoulli
bending in both planes with cubic Hermite shape functions:

* vertical bending (x-z plane, stiffness E*Iy): w = uz, slope dw/dx = -ry;
* lateral bending (x-y plane, stiffness E*Iz): v = uy, slope dv/dx = +rz.

The mass is consistent (translational mass per length in all three directions and the polar mass
moment for torsion) or, as an option, lumped by diagonal scaling (HRZ), which keeps the
translational mass exact and gives the rotational DOFs m L^3 / 78.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse import csgraph

from vbi3d.bridge.line import ModeLine, hermite_coefficients, linear_coefficients
from vbi3d.bridge.section import DOF_NAMES, FIXED, Section, Spring, Support

__all__ = ["FrameBridge", "FrameModes", "element_matrices"]

_DENSE_LIMIT = 150  # below this many free DOFs a dense eigen-solve is faster than ARPACK

# Local DOF indices of the two bending planes and the sign that maps the rotation DOF to the
# slope of the Hermite field (vertical: dw/dx = -ry, lateral: dv/dx = +rz).
_VERTICAL = (np.array([2, 4, 8, 10]), np.array([1.0, -1.0, 1.0, -1.0]))
_LATERAL = (np.array([1, 5, 7, 11]), np.array([1.0, 1.0, 1.0, 1.0]))


def _hermite_k(L):
    return np.array(
        [
            [12.0, 6 * L, -12.0, 6 * L],
            [6 * L, 4 * L * L, -6 * L, 2 * L * L],
            [-12.0, -6 * L, 12.0, -6 * L],
            [6 * L, 2 * L * L, -6 * L, 4 * L * L],
        ]
    ) / L**3


def _hermite_m(L):
    return np.array(
        [
            [156.0, 22 * L, 54.0, -13 * L],
            [22 * L, 4 * L * L, 13 * L, -3 * L * L],
            [54.0, 13 * L, 156.0, -22 * L],
            [-13 * L, -3 * L * L, -22 * L, 4 * L * L],
        ]
    ) * (L / 420.0)


def element_matrices(s: Section, L: float, *, lumped: bool = False):
    """Stiffness and mass (12 x 12) of a frame element of length L [m] along x."""
    k = np.zeros((12, 12))
    m = np.zeros((12, 12))
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    bar_m = np.array([[2.0, 1.0], [1.0, 2.0]]) * (L / 6.0)
    for idx, stiff, inertia in (([0, 6], s.E * s.A, s.mass), ([3, 9], s.G * s.J, s.polar_mass)):
        k[np.ix_(idx, idx)] += stiff / L * bar
        m[np.ix_(idx, idx)] += inertia * bar_m
    for (idx, sign), EI in ((_VERTICAL, s.E * s.Iy), (_LATERAL, s.E * s.Iz)):
        T = np.diag(sign)
        k[np.ix_(idx, idx)] += EI * T @ _hermite_k(L) @ T
        m[np.ix_(idx, idx)] += s.mass * T @ _hermite_m(L) @ T
    if lumped:
        # HRZ: keep the diagonal, scale translations to the element mass (rotations alike).
        d = np.diag(m).copy()
        for idx, total in (([0, 6], s.mass * L), ([3, 9], s.polar_mass * L)):
            d[idx] *= total / d[idx].sum()
        for idx, _ in (_VERTICAL, _LATERAL):
            d[idx] *= s.mass * L / d[idx[[0, 2]]].sum()
        m = np.diag(d)
    return k, m


def _eigs(K, M, n_modes, max_frequency):
    """Lowest eigenpairs of K v = lambda M v: ``n_modes`` of them or all with f <= max_frequency."""
    n = K.shape[0]
    w2 = None if max_frequency is None else (2 * np.pi * max_frequency) ** 2
    if n <= _DENSE_LIMIT:
        Kd, Md = K.toarray(), M.toarray()
        if n_modes is not None:
            return scipy.linalg.eigh(Kd, Md, subset_by_index=[0, min(n_modes, n) - 1])
        return scipy.linalg.eigh(Kd, Md, subset_by_value=[-np.inf, w2])
    sigma = -1.0  # just below zero: safe even when a mechanism leaves K singular
    k = min(n_modes or 20, n - 2)
    while True:
        lam, vec = spla.eigsh(K.tocsc(), k=k, M=M.tocsc(), sigma=sigma, which="LM")
        if n_modes is not None or lam.max() > w2 or k == n - 2:
            break
        k = min(2 * k, n - 2)
    if w2 is not None:
        keep = lam <= w2
        lam, vec = lam[keep], vec[:, keep]
    return lam, vec


@dataclass(frozen=True)
class FrameModes:
    """Eigen-solution of a frame bridge.

    Attributes
    ----------
    frequencies : ndarray (n,)
        Natural frequencies [Hz], ascending.
    shapes : ndarray (n_dof, n)
        Mass-normalised mode shapes on all nodal DOFs (restrained DOFs are zero);
        ``shapes[6 * node + j]`` is DOF ``DOF_NAMES[j]`` of ``node``.
    energy : dict[str, ndarray (n,)]
        Share of each mode's kinetic energy in ``vertical`` (uz, ry), ``lateral`` (uy, rz),
        ``torsional`` (rx) and ``axial`` (ux) motion; the shares sum to 1.
    effective_mass : dict[str, ndarray (n,)]
        Effective modal mass as a fraction of the total, for rigid translation along ``z``, ``y``
        and rotation about the deck axis ``rx``.
    """

    frequencies: np.ndarray
    shapes: np.ndarray
    energy: dict
    effective_mass: dict

    @property
    def types(self) -> tuple[str, ...]:
        return tuple(classify(self.energy, i) for i in range(len(self.frequencies)))


def classify(energy: dict, i: int, threshold: float = 0.8) -> str:
    """Mode type from the kinetic energy shares: the dominant one if above ``threshold``."""
    name = max(energy, key=lambda n: energy[n][i])
    return name if energy[name][i] >= threshold else "coupled"


@dataclass(frozen=True)
class FrameBridge:
    """A deck of 3D frame elements on supports.

    Attributes
    ----------
    x : ndarray (n_nodes,)
        Node positions along the deck [m]. A position may appear twice where two structures
        meet (simply supported spans in series): those nodes are not connected.
    elements : ndarray (n_elements, 2)
        Node indices of each element.
    sections : tuple[Section, ...]
        Section of each element.
    supports : tuple[Support, ...]
        Supports; one at position x acts on every node at x.
    lumped_mass : bool
        Lumped (HRZ) instead of consistent element mass.
    """

    x: np.ndarray
    elements: np.ndarray
    sections: tuple
    supports: tuple
    lumped_mass: bool = False
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        if len(self.sections) != len(self.elements):
            raise ValueError(
                f"{len(self.elements)} elements but {len(self.sections)} sections were given"
            )
        lengths = np.diff(self.x[self.elements], axis=1).ravel()
        if np.any(lengths <= 0):
            raise ValueError("every element must run towards +x with a positive length")
        for s in self.supports:
            if not np.any(np.isclose(self.x, s.x, atol=1e-9)):
                raise ValueError(f"support at x = {s.x} m is not at a node")

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def from_spans(
        cls,
        spans,
        section,
        *,
        continuous: bool = False,
        elements_per_span: int = 20,
        supports=None,
        lumped_mass: bool = False,
    ) -> FrameBridge:
        """A line of spans.

        Parameters
        ----------
        spans : sequence of float
            Span lengths [m], from x = 0.
        section : Section or callable
            One section for every element, or ``section(x_mid) -> Section`` for stepped or
            tapered decks (evaluated at each element's mid-point [m]).
        continuous : bool
            One continuous girder over all supports, or (default) simply supported spans in
            series, each span its own structure.
        elements_per_span : int
            Elements per span.
        supports : sequence of Support, optional
            Replaces the default supports (fork bearings at every span end, ``ux`` held at
            x = 0 and, for spans in series, at the start of each span). Extra node positions
            are inserted where a support is not at a span end.
        """
        spans = np.asarray(spans, dtype=float)
        if spans.ndim != 1 or len(spans) == 0 or np.any(spans <= 0):
            raise ValueError(f"spans must be positive lengths, got {spans}")
        ends = np.concatenate([[0.0], np.cumsum(spans)])
        if supports is None:
            if continuous:
                supports = [Support.pinned(x, restrain_ux=(i == 0)) for i, x in enumerate(ends)]
            else:
                supports = [Support.pinned(x) for x in ends]
        extra = [s.x for s in supports]
        x, elements = [], []
        for i, (a, b) in enumerate(zip(ends[:-1], ends[1:], strict=True)):
            pts = np.linspace(a, b, elements_per_span + 1)
            inner = [p for p in extra if a + 1e-9 < p < b - 1e-9]
            pts = np.unique(np.concatenate([pts, inner]))
            first = len(x)
            if continuous and i > 0:
                first -= 1  # share the node at the pier
                pts = pts[1:]
            x.extend(pts)
            n_new = len(x) - first
            elements.extend((first + j, first + j + 1) for j in range(n_new - 1))
        x = np.asarray(x)
        elements = np.asarray(elements, dtype=int)
        mids = x[elements].mean(axis=1)
        if isinstance(section, Section):
            sections = tuple(section for _ in mids)
        else:
            sections = tuple(section(xm) for xm in mids)
        return cls(x, elements, sections, tuple(supports), lumped_mass)

    # -- matrices --------------------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return 6 * len(self.x)

    @property
    def length(self) -> float:
        return float(self.x.max() - self.x.min())

    def assemble(self):
        """Global stiffness and mass (sparse, all nodal DOFs), support springs included."""
        if "KM" not in self._cache:
            rows, cols, kv, mv = [], [], [], []
            for (a, b), s in zip(self.elements, self.sections, strict=True):
                k, m = element_matrices(s, self.x[b] - self.x[a], lumped=self.lumped_mass)
                dofs = np.concatenate([6 * a + np.arange(6), 6 * b + np.arange(6)])
                rows.append(np.repeat(dofs, 12))
                cols.append(np.tile(dofs, 12))
                kv.append(k.ravel())
                mv.append(m.ravel())
            rows, cols = np.concatenate(rows), np.concatenate(cols)
            n = self.n_dof
            K = sp.coo_matrix((np.concatenate(kv), (rows, cols)), shape=(n, n)).tocsr()
            M = sp.coo_matrix((np.concatenate(mv), (rows, cols)), shape=(n, n)).tocsr()
            springs = np.zeros(n)
            for dof, cond in self._conditions().items():
                if isinstance(cond, Spring):
                    springs[dof] += cond.k
            K = K + sp.diags(springs)
            self._cache["KM"] = (K.tocsr(), M)
        return self._cache["KM"]

    def _conditions(self) -> dict[int, object]:
        out: dict[int, object] = {}
        for s in self.supports:
            for node in np.flatnonzero(np.isclose(self.x, s.x, atol=1e-9)):
                for j, name in enumerate(DOF_NAMES):
                    cond = s.conditions()[name]
                    if cond == FIXED or isinstance(cond, Spring):
                        out[6 * node + j] = cond
        return out

    @property
    def free_dofs(self) -> np.ndarray:
        fixed = [d for d, c in self._conditions().items() if c == FIXED]
        return np.setdiff1d(np.arange(self.n_dof), fixed)

    def reduced(self):
        """Stiffness and mass on the free DOFs (fixed supports removed)."""
        K, M = self.assemble()
        f = self.free_dofs
        return K[f][:, f].tocsc(), M[f][:, f].tocsc()

    # -- analyses --------------------------------------------------------------------------
    def static(self, load: np.ndarray) -> np.ndarray:
        """Displacements [m, rad] under a nodal load vector (n_dof,) [N, N m]."""
        K, _ = self.reduced()
        u = np.zeros(self.n_dof)
        u[self.free_dofs] = spla.spsolve(K, np.asarray(load, dtype=float)[self.free_dofs])
        return u

    def point_load(self, x: float, *, Fz: float = 0.0, Fy: float = 0.0, Mx: float = 0.0):
        """Nodal load vector of a point load at x [m] (consistent with the shape functions)."""
        f = np.zeros(self.n_dof)
        line = self.mode_line(np.eye(self.n_dof))  # one "mode" per DOF: its shape functions
        for q, F in (("z", Fz), ("y", Fy), ("rx", Mx)):
            if F:
                f += F * line.evaluate([x], q)[:, 0]
        return f

    def modes(self, n_modes: int | None = None, max_frequency: float | None = None) -> FrameModes:
        """The lowest ``n_modes`` modes, or all below ``max_frequency`` [Hz]."""
        if (n_modes is None) == (max_frequency is None):
            raise ValueError("give exactly one of n_modes and max_frequency")
        K, M = self.reduced()
        # Simply supported spans in series are separate structures: solve each on its own
        # (fast, and each mode then lives on one span instead of mixing identical spans).
        n_comp, label = csgraph.connected_components(abs(K) + abs(M), directed=False)
        lams, vecs = [], []
        for c in range(n_comp):
            idx = np.flatnonzero(label == c)
            lam_c, vec_c = _eigs(K[idx][:, idx], M[idx][:, idx], n_modes, max_frequency)
            full = np.zeros((K.shape[0], len(lam_c)))
            full[idx] = vec_c
            lams.append(lam_c)
            vecs.append(full)
        lam, vec = np.concatenate(lams), np.hstack(vecs)
        if n_modes is not None:
            keep = np.argsort(lam, kind="stable")[:n_modes]
            lam, vec = lam[keep], vec[:, keep]
        order = np.argsort(lam)
        lam, vec = lam[order], vec[:, order]
        # Mass-normalise and fix the sign (largest component positive) for reproducibility.
        vec = vec / np.sqrt(np.einsum("ij,ij->j", vec, M @ vec))
        big = np.argmax(np.abs(vec), axis=0)
        vec = vec * np.sign(vec[big, np.arange(vec.shape[1])])
        shapes = np.zeros((self.n_dof, vec.shape[1]))
        shapes[self.free_dofs] = vec
        freqs = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
        return FrameModes(freqs, shapes, self._energy(shapes), self._effective_mass(shapes))

    def _energy(self, shapes):
        _, M = self.assemble()
        e = shapes * (M @ shapes)
        groups = {"vertical": (2, 4), "lateral": (1, 5), "torsional": (3,), "axial": (0,)}
        return {g: sum(e[j::6].sum(axis=0) for j in idx) for g, idx in groups.items()}

    def _effective_mass(self, shapes):
        _, M = self.assemble()
        f = self.free_dofs
        out = {}
        for name, j in (("z", 2), ("y", 1), ("rx", 3)):
            r = np.zeros(self.n_dof)
            r[j::6] = 1.0
            r[np.setdiff1d(np.arange(self.n_dof), f)] = 0.0
            Mr = M @ r
            gamma = shapes.T @ Mr
            total = r @ Mr
            out[name] = gamma**2 / total if total > 0 else np.zeros_like(gamma)
        return out

    def mode_line(self, shapes: np.ndarray) -> ModeLine:
        """Shapes (n_dof, n) on nodal DOFs -> piecewise cubic shapes along the deck axis."""
        order = np.argsort(self.x[self.elements[:, 0]], kind="stable")
        el = self.elements[order]
        a, b = el[:, 0], el[:, 1]
        L = self.x[b] - self.x[a]
        S = np.asarray(shapes).T  # (n, n_dof)

        def dof(nodes, j):
            return S[:, 6 * nodes + j]  # (n, ne)

        coef = {
            "z": hermite_coefficients(dof(a, 2), -dof(a, 4), dof(b, 2), -dof(b, 4), L),
            "y": hermite_coefficients(dof(a, 1), dof(a, 5), dof(b, 1), dof(b, 5), L),
            "rx": linear_coefficients(dof(a, 3), dof(b, 3)),
        }
        return ModeLine(self.x[a], L, coef)
