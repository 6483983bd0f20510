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
import scipy.linalg.lapack
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse import csgraph

from vbi3d.bridge.line import ModeLine, hermite_coefficients, linear_coefficients
from vbi3d.bridge.section import DOF_NAMES, FIXED, Section, Spring, Support

__all__ = ["FrameBridge", "FrameModes", "element_matrices"]

# Up to this many DOFs a structure's eigen-problem is solved dense (LAPACK), above it by ARPACK's
# shift-invert Lanczos: on the banded frame matrices with 30 wanted modes the dense solve is
# 10x faster at 80 DOFs and even at 300 (benchmarks/setup_small.py, "eigen-solver").
_DENSE_LIMIT = 300
# Modes first asked of ARPACK, or of dsygvx above 150 DOFs, per bending structure when
# n_modes are wanted (more where needed).
_FIRST_ASKED = 10
_SIGMA = -1.0  # the shift [rad^2/s^2]: just below zero, safe even when a mechanism leaves K singular
_DSYGVD = scipy.linalg.lapack.dsygvd
_DSYGVX = scipy.linalg.lapack.dsygvx
# Two structures are taken as equal where their matrices agree to this fraction of
# sqrt(A_ii A_jj) in every entry A_ij: the round-off of the nodes' positions (1e-16 of x over
# an element's length, to the third power in the stiffness) and of the assembly, far below
# what changes a frequency by 1e-10.
_MATCH_TOL = 1e-12
# A structure proportional to one solved (a K, b M) takes its modes where the solved one's
# kappa = max(K_ii / M_ii) / lambda_1 is at most this: the lowest frequency moves with the last
# bits of the entries (a K and the assembled K differ there) as kappa times round-off.  Bending
# has kappa ~ 1e7 at 40 elements per span (shared modes within 2e-11 of solving each), 5.6e7
# at 60 (3e-10); kappa grows as elements^4, axial and torsion as elements^2 (3e4 at 320).
# Above it, only identical structures (a = b = 1, equal spans in series) share their modes.
_PROPORTIONAL_KAPPA = 3e7
# The sign that maps vertical bending (uz, ry: dw/dx = -ry) onto the lateral bending
# convention (uy, rz: dv/dx = +rz), so that the two bendings of one section compare as equal.
_CANON = np.array([1.0, 1.0, 1.0, 1.0, -1.0, 1.0])

# Local DOF indices of the two bending planes and the sign that maps the rotation DOF to the
# slope of the Hermite field (vertical: dw/dx = -ry, lateral: dv/dx = +rz).
_VERTICAL = (np.array([2, 4, 8, 10]), np.array([1.0, -1.0, 1.0, -1.0]))
_LATERAL = (np.array([1, 5, 7, 11]), np.array([1.0, 1.0, 1.0, 1.0]))
_AXIAL = np.array([0, 6])
_TORSION = np.array([3, 9])

# The entries an element couples: within each motion's DOFs (the rest of its 12 x 12 is zero).
_MOTIONS = (_AXIAL, _TORSION, _VERTICAL[0], _LATERAL[0])
_PATTERN = (np.concatenate([np.repeat(idx, len(idx)) for idx in _MOTIONS]),
            np.concatenate([np.tile(idx, len(idx)) for idx in _MOTIONS]))

# Section properties as the columns of one array, one row per element.
_PROPS = ("E", "G", "A", "Iy", "Iz", "J", "mass", "polar_mass")


# The Hermite element matrices as signed picks from a few distinct values (below): the same
# operations on the same numbers as writing each entry out, so the same bits.
_HK_PICK = np.array([0, 1, 0, 1, 1, 2, 1, 3, 0, 1, 0, 1, 1, 3, 1, 2])
_HK_SIGN = np.array([1, 1, -1, 1, 1, 1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1], dtype=float)
_HM_PICK = np.array([0, 1, 2, 3, 1, 4, 3, 5, 2, 3, 0, 1, 3, 5, 1, 4])
_HM_SIGN = np.array([1, 1, 1, -1, 1, 1, 1, -1, 1, 1, 1, -1, -1, -1, -1, 1], dtype=float)


def _hermite_k(L):
    """Hermite bending stiffness per unit EI, (..., 4, 4) for lengths L (...,) [m]: rows
    [12, 6L, -12, 6L], [6L, 4L^2, -6L, 2L^2], [-12, -6L, 12, -6L], [6L, 2L^2, -6L, 4L^2], / L^3."""
    L = np.asarray(L, dtype=float)
    u = np.stack([np.full_like(L, 12.0), 6 * L, 4 * L * L, 2 * L * L], -1) / (L**3)[..., None]
    return (u[..., _HK_PICK] * _HK_SIGN).reshape(L.shape + (4, 4))


def _hermite_m(L):
    """Consistent Hermite mass per unit mass per length, (..., 4, 4): rows
    [156, 22L, 54, -13L], [22L, 4L^2, 13L, -3L^2], [54, 13L, 156, -22L],
    [-13L, -3L^2, -22L, 4L^2], times L / 420."""
    L = np.asarray(L, dtype=float)
    u = np.stack([np.full_like(L, 156.0), 22 * L, np.full_like(L, 54.0), 13 * L, 4 * L * L,
                  3 * L * L], -1) * (L / 420.0)[..., None]
    return (u[..., _HM_PICK] * _HM_SIGN).reshape(L.shape + (4, 4))


def _element_entries(props: np.ndarray, L: np.ndarray, lumped: bool):
    """Stiffness and mass entries (ne, 40) of ne elements at once, in the order of ``_PATTERN``
    (axial 2 x 2, torsion 2 x 2, vertical and lateral bending 4 x 4, each row by row): the
    only entries of an element's 12 x 12 matrices that are not zero.

    ``props`` (ne, 8) holds the section properties in the order of ``_PROPS``, ``L`` (ne,) the
    lengths [m]."""
    E, G, A, Iy, Iz, J, mass, polar = props.T
    ne = len(L)
    bar = np.array([1.0, -1.0, -1.0, 1.0])
    bar_m = np.array([2.0, 1.0, 1.0, 2.0])[None] * (L / 6.0)[:, None]
    hk, hm = _hermite_k(L).reshape(ne, 16), _hermite_m(L).reshape(ne, 16)
    k, m = [], []
    for stiff, inertia in ((E * A, mass), (G * J, polar)):
        k.append((stiff / L)[:, None] * bar)
        m.append(inertia[:, None] * bar_m)
    for (_, sign), EI in ((_VERTICAL, E * Iy), (_LATERAL, E * Iz)):
        T = np.outer(sign, sign).ravel()  # T @ X @ T for T = diag(sign): a sign per entry, exact
        k.append(EI[:, None] * (T * hk))
        m.append(mass[:, None] * (T * hm))
    if lumped:
        # HRZ: keep the diagonal, scale translations to the element mass (rotations alike).
        for i, total in ((0, mass * L), (1, polar * L)):
            d = m[i][:, [0, 3]]
            m[i] = np.zeros_like(m[i])
            m[i][:, [0, 3]] = d * (total / d.sum(axis=1))[:, None]
        for i in (2, 3):
            d = m[i][:, [0, 5, 10, 15]]
            m[i] = np.zeros_like(m[i])
            m[i][:, [0, 5, 10, 15]] = d * (mass * L / d[:, [0, 2]].sum(axis=1))[:, None]
    return np.concatenate(k, axis=1), np.concatenate(m, axis=1)


def element_matrices(s: Section, L: float, *, lumped: bool = False):
    """Stiffness and mass (12 x 12) of a frame element of length L [m] along x."""
    props = np.array([[getattr(s, p) for p in _PROPS]], dtype=float)
    kv, mv = _element_entries(props, np.array([float(L)]), lumped)
    k, m = np.zeros((12, 12)), np.zeros((12, 12))
    k[_PATTERN], m[_PATTERN] = kv[0], mv[0]
    return k, m


def _eigs(K, M, n_modes, max_frequency):
    """Lowest eigenpairs of K v = lambda M v: ``n_modes`` of them or all with f <= max_frequency.

    Both solvers work on the inverted problem M v = mu (K - sigma M) v, mu = 1 / (lambda - sigma),
    whose largest mu are the wanted modes: their error is round-off relative to the lowest
    lambda, where the direct problem's is round-off relative to the highest (on a fine mesh of a
    stiff deck, 1e-9 of f_1 at 40 elements, 1e-5 at 320).  ``K``, ``M``: dense arrays (LAPACK's
    dsygvd, or dsygvx for a few of many, called directly: ``scipy.linalg.eigh`` adds its checks
    to every call) or sparse matrices (ARPACK)."""
    n = K.shape[0]
    w2 = None if max_frequency is None else (2 * np.pi * max_frequency) ** 2
    if not sp.issparse(K):
        want = n if n_modes is None else min(n_modes, n)
        B = K - _SIGMA * M
        if want < n and n > 150:
            mu, vec, _, _, info = _DSYGVX(M, B, range="I", il=n - want + 1, iu=n)
            mu, vec = mu[:want], vec[:, :want]
        else:
            mu, vec, info = _DSYGVD(M, B)
        if info:
            raise np.linalg.LinAlgError(f"LAPACK's generalized eigen-solver failed (info {info})")
        lam, vec = 1.0 / mu[::-1] + _SIGMA, vec[:, ::-1]
        keep = want if w2 is None else int(np.searchsorted(lam, w2, "right"))
        return lam[:keep], vec[:, :keep]
    k = min(n_modes or 20, n - 2)
    while True:
        lam, vec = spla.eigsh(K.tocsc(), k=k, M=M.tocsc(), sigma=_SIGMA, which="LM")
        if n_modes is not None or lam.max() > w2 or k == n - 2:
            break
        k = min(2 * k, n - 2)
    if w2 is not None:
        keep = lam <= w2
        lam, vec = lam[keep], vec[:, keep]
    return lam, vec


def _near(x, at):
    """np.isclose(x, at, atol=1e-9) for finite positions, without its checks."""
    return np.abs(x - at) <= 1e-9 + 1e-5 * np.abs(at)


def _canonical(A, c):
    """S A S, S = diag(c) (c = +-1)."""
    return A * np.outer(c, c) if (c < 0).any() else A


def _yardstick(A):
    """``_MATCH_TOL`` sqrt(A_ii A_jj), or None where a diagonal entry is not positive:
    sqrt(A_ii A_jj) bounds the terms that make up A_ij, each element matrix being positive
    semi-definite."""
    d = np.diagonal(A)
    if not (d > 0).all():
        return None
    r = np.sqrt(_MATCH_TOL * d)
    return np.outer(r, r)


def _shared(dofs, K, M, solved):
    """The solved structure (an entry of ``solved``) whose modes this dense one takes, with the
    factor on its lambda and the signs on its shapes; or None.

    A structure equal to a solved one up to a factor a on K and b on M (equal spans in series;
    the axial and torsional, or the two bending, motions of a uniform section) has its modes,
    lambda times a / b, where the solved one is well enough conditioned
    (``_PROPORTIONAL_KAPPA``); else only an identical one (a = b = 1) does.  The vertical
    bending compares in the lateral sign convention (``_CANON``).  Sparse structures are
    solved each on its own: ARPACK's lowest lambda at 640 elements is good to about 1e-6 (the
    factorised K - sigma M), and a scaled one would differ by that much."""
    c = _CANON[dofs % 6]
    n = len(dofs)
    mine = None
    for rep in solved:
        if rep["sparse"] or rep["n"] != n:
            continue
        if mine is None:  # this structure's side of the comparisons, made once
            mine = {"K": _canonical(K, c), "M": _canonical(M, c), "tK": np.trace(K),
                    "tM": np.trace(M)}
        if "K" not in rep:
            rep.update(K=_canonical(rep["K0"], rep["c"]), M=_canonical(rep["M0"], rep["c"]),
                       tK=np.trace(rep["K0"]), tM=np.trace(rep["M0"]))
        if "kappa" not in rep:
            top = np.max(np.diagonal(rep["K0"]) / np.diagonal(rep["M0"]))
            lam1 = rep["lam"][0]
            rep["kappa"] = top / lam1 if lam1 > 0 and np.isfinite(top) else np.inf
        if rep["kappa"] > _PROPORTIONAL_KAPPA:
            a = b = 1.0
            same = np.array_equal(mine["K"], rep["K"]) and np.array_equal(mine["M"], rep["M"])
        else:
            a, b = mine["tK"] / rep["tK"], mine["tM"] / rep["tM"]
            if "scale" not in mine:
                mine["scale"] = _yardstick(K), _yardstick(M)
            kd, md = mine["scale"]
            same = (kd is not None and md is not None
                    and bool((np.abs(mine["K"] - a * rep["K"]) <= kd).all())
                    and bool((np.abs(mine["M"] - b * rep["M"]) <= md).all()))
        if same:
            return rep, a / b, c * rep["c"]
    return None


def _solve(rep, max_frequency):
    """``rep``'s lowest ``rep["k"]`` modes (all where k is None) into ``rep``; a sparse one cut
    at max_frequency (ARPACK asks for more until past it), a dense one whole (its modes may
    serve a structure with a smaller factor)."""
    f = max_frequency if rep["sparse"] else None
    rep["lam"], rep["vec"] = _eigs(rep["K0"], rep["M0"], rep["k"], f)


_BLAS = []


def _one_blas_thread():
    """One BLAS thread for the eigen-solutions: on matrices of a few hundred rows threads only
    contend (an 80-DOF solve took 2-3x longer with two threads on a busy 2-core machine)."""
    if not _BLAS:
        from threadpoolctl import ThreadpoolController

        _BLAS.append(ThreadpoolController())  # made once (a few ms), after scipy's BLAS loaded
    return _BLAS[0].limit(limits=1, user_api="blas")


def _crest(shapes: np.ndarray) -> np.ndarray:
    """Row of each column's largest |value|, the sign reference of a mode.  Of crests equal
    within 1e-6 (the two of an antisymmetric mode of a symmetric span, equal but for the
    solver's round-off) the first, so that the sign does not hang on round-off."""
    a = np.abs(shapes)
    return np.argmax(a >= (1.0 - 1e-6) * a.max(axis=0), axis=0)


def _energy(shapes, Mshapes) -> dict:
    """Kinetic energy shares of each mode (M-normalised ``shapes``; ``Mshapes`` = M shapes)."""
    e = shapes * Mshapes
    groups = {"vertical": (2, 4), "lateral": (1, 5), "torsional": (3,), "axial": (0,)}
    return {g: sum(e[j::6].sum(axis=0) for j in idx) for g, idx in groups.items()}


def _effective_mass(Mshapes, total) -> dict:
    """Effective modal mass fractions for rigid motion r along z, y and about x on the free
    DOFs: (phi^T M r)^2 / (r^T M r), with phi^T M r the sum of M phi over r's DOFs and
    ``total`` (6,) the r^T M r of each DOF kind."""
    out = {}
    for name, j in (("z", 2), ("y", 1), ("rx", 3)):
        gamma = Mshapes[j::6].sum(axis=0)
        out[name] = gamma**2 / total[j] if total[j] > 0 else np.zeros_like(gamma)
    return out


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
        """:func:`classify` of every mode."""
        names = list(self.energy)
        e = np.array([self.energy[k] for k in names]).reshape(len(names), -1)
        top = np.argmax(e, axis=0)  # the first of equal shares, as max() takes it
        share = e[top, np.arange(e.shape[1])]
        return tuple(names[k] if v >= 0.8 else "coupled" for k, v in zip(top, share, strict=True))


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
        if (lengths <= 0).any():
            raise ValueError("every element must run towards +x with a positive length")
        if self.supports:
            at = np.array([s.x for s in self.supports], dtype=float)
            on = _near(self.x[:, None], at[None, :]).any(axis=0)
            if not on.all():
                s = self.supports[int(np.argmin(on))]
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
            if inner:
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

    def _props(self) -> np.ndarray:
        """Section properties (n_elements, 8), columns in the order of ``_PROPS``."""
        rows: dict[int, list] = {}  # sections are usually shared: read each one once
        for s in self.sections:
            if id(s) not in rows:
                rows[id(s)] = [getattr(s, p) for p in _PROPS]
        return np.array([rows[id(s)] for s in self.sections], dtype=float)

    def _entries(self):
        """The element matrices' non-zero entries: global rows, columns, stiffness, mass."""
        if "entries" not in self._cache:
            a, b = self.elements[:, 0], self.elements[:, 1]
            kv, mv = _element_entries(self._props(), self.x[b] - self.x[a], self.lumped_mass)
            # global DOF of local DOF i (0-11) of each element: 6 * node + i % 6
            I, J = _PATTERN
            base = np.where(_PATTERN[0] < 6, 0, 1), np.where(_PATTERN[1] < 6, 0, 1)
            ends = self.elements * 6
            self._cache["entries"] = ((ends[:, base[0]] + I % 6).ravel(),
                                      (ends[:, base[1]] + J % 6).ravel(), kv.ravel(), mv.ravel())
        return self._cache["entries"]

    def assemble(self):
        """Global stiffness and mass (sparse, all nodal DOFs), support springs included."""
        if "KM" not in self._cache:
            rows, cols, kv, mv = self._entries()
            n = self.n_dof
            K = sp.csr_matrix((kv, (rows, cols)), shape=(n, n))
            M = sp.csr_matrix((mv, (rows, cols)), shape=(n, n))
            springs = self._springs()
            if springs.any():
                K = (K + sp.diags(springs)).tocsr()
            self._cache["KM"] = (K, M)
        return self._cache["KM"]

    def _support_dofs(self):
        """Fixed DOFs (n_dof,) bool and support springs (n_dof,) [N/m, N m/rad]; a support acts
        on every node at its x, and where two act on one DOF the later one holds."""
        if "supports" not in self._cache:
            fixed = np.zeros(self.n_dof, dtype=bool)
            springs = np.zeros(self.n_dof)
            for s in self.supports:
                nodes = np.flatnonzero(_near(self.x, s.x))
                for j, name in enumerate(DOF_NAMES):
                    cond = getattr(s, name)
                    if cond == FIXED:
                        fixed[6 * nodes + j] = True
                        springs[6 * nodes + j] = 0.0
                    elif isinstance(cond, Spring):
                        fixed[6 * nodes + j] = False
                        springs[6 * nodes + j] = cond.k
            self._cache["supports"] = fixed, springs
        return self._cache["supports"]

    def _springs(self) -> np.ndarray:
        """Support spring stiffness on each nodal DOF (n_dof,) [N/m, N m/rad]."""
        return self._support_dofs()[1].copy()

    @property
    def free_dofs(self) -> np.ndarray:
        if "free" not in self._cache:
            self._cache["free"] = np.flatnonzero(~self._support_dofs()[0])
        return self._cache["free"]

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

    def structures(self):
        """The free DOFs split into independent structures, each with its own K and M.

        Yields ``(dofs, K, M)``: the structure's nodal DOF indices (ascending) and its matrices,
        dense up to ``_DENSE_LIMIT`` DOFs, sparse above.  Simply supported spans in series are
        separate structures, and in each the axial, torsional and the two bending motions of a
        straight frame are uncoupled: each is an eigen-problem of its own (fast, and each mode
        lives on one span instead of mixing identical spans)."""
        rows, cols, kv, mv = self._entries()
        free = self.free_dofs
        nf = len(free)
        pos = np.full(self.n_dof, -1)
        pos[free] = np.arange(nf)
        r, c = pos[rows], pos[cols]
        ok = (r >= 0) & (c >= 0)
        r, c, kv, mv = r[ok], c[ok], kv[ok], mv[ok]
        # the graph of the couplings, each once (i < j), in compressed rows built directly
        up = r < c
        order = np.argsort(r[up], kind="stable")
        indptr = np.zeros(nf + 1, dtype=np.int32)
        np.cumsum(np.bincount(r[up], minlength=nf), out=indptr[1:])
        graph = sp.csr_matrix((np.ones(len(order)), c[up][order].astype(np.int32), indptr),
                              shape=(nf, nf))
        n_comp, label = csgraph.connected_components(graph, directed=False)
        sizes = np.bincount(label, minlength=n_comp)
        members = np.argsort(label, kind="stable")  # each structure's DOFs, ascending
        starts = np.concatenate([[0], np.cumsum(sizes)])
        local = np.empty(nf, dtype=int)
        local[members] = np.arange(nf) - starts[label[members]]
        spring = self._support_dofs()[1][free]
        springs = bool(spring.any())
        # Dense structures: all their entries summed in one pass into one flat buffer.
        dense = sizes <= _DENSE_LIMIT
        offset = np.concatenate([[0], np.cumsum(np.where(dense, sizes**2, 0))])
        lab = label[r]
        if dense.all():
            flat = offset[lab] + local[r] * sizes[lab] + local[c]
            Kbuf = np.bincount(flat, weights=kv, minlength=offset[-1])
            Mbuf = np.bincount(flat, weights=mv, minlength=offset[-1])
        else:
            d = dense[lab]
            flat = offset[lab[d]] + local[r[d]] * sizes[lab[d]] + local[c[d]]
            Kbuf = np.bincount(flat, weights=kv[d], minlength=offset[-1])
            Mbuf = np.bincount(flat, weights=mv[d], minlength=offset[-1])
            by = np.argsort(lab, kind="stable")
            cut = np.searchsorted(lab[by], np.arange(n_comp + 1))
        for i in range(n_comp):
            idx = members[starts[i]:starts[i + 1]]
            n = sizes[i]
            if dense[i]:
                Ki = Kbuf[offset[i]:offset[i + 1]].reshape(n, n)
                Mi = Mbuf[offset[i]:offset[i + 1]].reshape(n, n)
                if springs:
                    Ki[np.arange(n), np.arange(n)] += spring[idx]
            else:
                e = by[cut[i]:cut[i + 1]]
                li, lj = local[r[e]], local[c[e]]
                Ki = sp.csc_matrix((kv[e], (li, lj)), shape=(n, n)) + sp.diags(spring[idx])
                Mi = sp.csc_matrix((mv[e], (li, lj)), shape=(n, n))
            yield free[idx], Ki, Mi

    def modes(self, n_modes: int | None = None, max_frequency: float | None = None) -> FrameModes:
        """The lowest ``n_modes`` modes, or all below ``max_frequency`` [Hz].

        Each structure (:meth:`structures`) is solved on its own, or takes the modes of one
        solved that it equals up to a factor on K and on M (:func:`_shared`); the lowest
        ``n_modes`` of all of them are kept."""
        if (n_modes is None) == (max_frequency is None):
            raise ValueError("give exactly one of n_modes and max_frequency")
        structs = []  # (dofs, M, the solved structure it takes its modes from, factor, signs)
        solved: list = []
        with _one_blas_thread():
            for dofs, K, M in self.structures():
                found = None if sp.issparse(K) else _shared(dofs, K, M, solved)
                if found is None:
                    n = len(dofs)
                    rep = {"n": n, "K0": K, "M0": M, "c": _CANON[dofs % 6],
                           "sparse": sp.issparse(K), "k": n_modes}
                    if n_modes is not None:
                        # ARPACK's and dsygvx's time grow with the modes asked (ARPACK's 2.2
                        # times from 10 to 30): a few first, more only where the lowest
                        # n_modes of all structures may need them.  Not for an axial or
                        # torsional structure of dsygvx (lambda ~ k^2: many of the lowest;
                        # there asking twice costs more than asking once), nor for one that
                        # dsygvd solves whole (up to 150 DOFs)
                        rep["cap"] = min(n_modes, n - 2 if rep["sparse"] else n)
                        bending = bool((dofs % 6 >= 4).any())
                        if rep["sparse"] or (bending and n > 150):
                            rep["k"] = min(_FIRST_ASKED, rep["cap"])
                    _solve(rep, max_frequency)
                    solved.append(rep)
                    found = rep, 1.0, np.ones(n)
                structs.append((dofs, M, *found))
            while n_modes is not None:
                union = np.concatenate([rep["lam"] * f for _, _, rep, f, _ in structs])
                cut = np.inf if len(union) < n_modes else np.partition(union, n_modes - 1)[
                    n_modes - 1]  # the lowest n_modes can only fall below it
                short = {id(rep): rep for _, _, rep, f, _ in structs
                         if rep["k"] < rep["cap"] and not rep["lam"].max() * f > cut}
                if not short:
                    break
                for rep in short.values():
                    rep["k"] = min(2 * rep["k"], rep["cap"])
                    _solve(rep, max_frequency)
        lams = []
        for i, (dofs, M, rep, f, signs) in enumerate(structs):
            lam_c, vec_c = rep["lam"] * f, signs[:, None] * rep["vec"]
            if max_frequency is not None and not rep["sparse"]:
                keep = int(np.searchsorted(lam_c, (2 * np.pi * max_frequency) ** 2, "right"))
                lam_c, vec_c = lam_c[:keep], vec_c[:, :keep]
            structs[i] = (dofs, M, vec_c)
            lams.append(lam_c)
        counts = np.array([len(x) for x in lams])
        lam = np.concatenate(lams)
        first = np.cumsum(counts) - counts
        block = np.repeat(np.arange(len(lams)), counts)
        owner = np.stack([block, np.arange(len(lam)) - first[block]])  # structure, its mode
        pick = np.arange(len(lam))
        if n_modes is not None:
            pick = np.argsort(lam, kind="stable")[:n_modes]
            lam = lam[pick]
        order = np.argsort(lam)
        lam, pick = lam[order], pick[order]
        # Each mode lives on one structure: its shape and M times it come from that block.
        shapes = np.zeros((self.n_dof, len(pick)))
        Mshapes = np.zeros_like(shapes)
        which, col_in = owner[:, pick]
        for c in np.unique(which):
            cols = np.flatnonzero(which == c)
            dofs, Mc, vec = structs[c]
            V = vec[:, col_in[cols]]
            shapes[np.ix_(dofs, cols)] = V
            Mshapes[np.ix_(dofs, cols)] = Mc @ V
        # Mass-normalise and fix the sign (largest component positive) for reproducibility.
        scale = 1.0 / np.sqrt(np.einsum("ij,ij->j", shapes, Mshapes))
        scale *= np.sign(shapes[_crest(shapes), np.arange(shapes.shape[1])])
        shapes *= scale
        Mshapes *= scale
        freqs = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
        rows, cols, _, mv = self._entries()
        fixed = self._support_dofs()[0]
        on = ~fixed[rows] & ~fixed[cols] & (rows % 6 == cols % 6)
        total = np.bincount(rows[on] % 6, weights=mv[on], minlength=6)  # r^T M r per DOF kind
        return FrameModes(freqs, shapes, _energy(shapes, Mshapes),
                          _effective_mass(Mshapes, total))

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
