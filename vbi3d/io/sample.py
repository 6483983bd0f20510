"""Lines on the deck from nodal mode shapes: node selection, ordering, Hermite segments.

A line (a track, or the deck axis) is carried by a chain of nodes of the FE model.  The nodes are
ordered along x and each pair of neighbours becomes one segment of a
:class:`~vbi3d.bridge.line.ModeLine`:

* ``z`` and ``y`` are cubic Hermite polynomials through the nodal translations ``uz``, ``uy`` with
  slopes from the nodal rotations (dw/dx = -ry, dv/dx = +rz) when the file has rotations
  (``slopes = "rotations"``: exact for Euler-Bernoulli beam elements), else from a C1 cubic fit
  through the nodal values, per piece of the line (``"spline"``: scipy ``CubicSpline`` with
  not-a-knot ends; ``"pchip"``: monotone ``PchipInterpolator``);
* ``rx`` is linear between nodes: the nodal rotation ``rx``; without rotations, the twist from a
  second line of nodes (``twist_from``): rx = (z_line - z_other) / (y_line - y_other); else zero
  (with a warning).

Two nodes at the same x (simply supported spans in series) split the line: the first ends the
segment on the left, the second starts the segment on the right, and a spline fit restarts
there.  Which of the two comes first: the order given in a node list; for node sets and polylines
the mesh's line elements decide (the node joined to a node at smaller x goes first), then the
node number.  x is each node's x coordinate: the line runs along the deck's x axis.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from vbi3d.bridge.line import ModeLine, hermite_coefficients, linear_coefficients
from vbi3d.io.modes import ModeSet

__all__ = ["LineNodes", "classify_line", "line_modal_mass", "sample_line", "select_nodes"]

SLOPES = ("rotations", "spline", "pchip")


@dataclass(frozen=True)
class LineNodes:
    """Which nodes of a mode file carry a line (give one of nodes, node_set, polyline).

    Attributes
    ----------
    nodes : tuple of int, optional
        Node numbers, in order along the line where two share an x.
    node_set : str, optional
        Name of a node set of the file (Abaqus nset, Gmsh physical group, NPZ ``set_<name>``).
    polyline : tuple of (x, y, z), optional
        Points [m] of a polyline; the nodes within ``tolerance`` of it carry the line.
    tolerance : float
        Distance [m] from the polyline within which nodes are taken.
    twist_from : LineNodes, optional
        A second, parallel line of nodes for the twist when the file has no rotations.
    slopes : str, optional
        ``"rotations"``, ``"spline"`` or ``"pchip"``; default rotations when the file has
        them, else spline.
    """

    nodes: tuple | None = None
    node_set: str | None = None
    polyline: tuple | None = None
    tolerance: float = 0.01
    twist_from: LineNodes | None = None
    slopes: str | None = None

    def __post_init__(self):
        given = [k for k in ("nodes", "node_set", "polyline") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one of nodes, node_set and polyline"
                + (f" (got {', '.join(given)})" if given else "")
            )
        if self.slopes is not None and self.slopes not in SLOPES:
            raise ValueError(f"slopes {self.slopes!r} is not one of {', '.join(SLOPES)}")
        if not self.tolerance > 0:
            raise ValueError(f"tolerance must be positive, got {self.tolerance!r}")


def _xtol(x) -> float:
    return 1e-9 * max(1.0, float(np.ptp(x)) if len(x) else 1.0)


def select_nodes(modes: ModeSet, spec: LineNodes) -> np.ndarray:
    """Indices of the nodes that carry the line, ordered along x (see the module docstring)."""
    x_all = modes.coordinates[:, 0]
    if spec.nodes is not None:
        idx = modes.indices(spec.nodes)  # KeyError names unknown ids
        if len(np.unique(idx)) != len(idx):
            raise ValueError("a node is listed twice")
        order = np.argsort(x_all[idx], kind="stable")
        return _check_groups(modes, idx[order])
    if spec.node_set is not None:
        if spec.node_set not in modes.node_sets:
            known = ", ".join(sorted(modes.node_sets)) or "none"
            raise KeyError(
                f"no node set {spec.node_set!r} in {modes.source or 'the mode file'} "
                f"(node sets there: {known})"
            )
        idx = modes.indices(modes.node_sets[spec.node_set])
        return _order_ties(modes, np.unique(idx))
    pts = np.asarray(spec.polyline, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
        raise ValueError("a polyline needs at least two points [x, y, z]")
    d = _distance_to_polyline(modes.coordinates, pts)
    near = np.flatnonzero(d <= spec.tolerance)
    if len(near) < 2:
        i = int(np.argmin(d))
        raise ValueError(
            f"the polyline has {len(near)} node(s) within tolerance {spec.tolerance} m of it "
            f"(at least 2 needed); the nearest node, {modes.node_ids[i]}, is {d[i]:.6g} m away"
        )
    # At one x keep only the node(s) nearest the polyline (several if they coincide).
    xtol = _xtol(x_all[near])
    near = near[np.argsort(x_all[near], kind="stable")]
    keep = []
    groups = np.split(near, np.flatnonzero(np.diff(x_all[near]) > xtol) + 1)
    for g in groups:
        best = g[np.argmin(d[g])]
        same = np.linalg.norm(modes.coordinates[g] - modes.coordinates[best], axis=1) <= xtol
        keep.extend(g[same])
    return _order_ties(modes, np.asarray(keep, dtype=int))


def _distance_to_polyline(X, pts):
    best = np.full(len(X), np.inf)
    for p0, p1 in zip(pts[:-1], pts[1:], strict=True):
        dv = p1 - p0
        dd = float(dv @ dv)
        t = np.zeros(len(X)) if dd == 0 else np.clip((X - p0) @ dv / dd, 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(X - (p0 + t[:, None] * dv), axis=1))
    return best


def _order_ties(modes: ModeSet, idx: np.ndarray) -> np.ndarray:
    """Sort by x; at equal x the node joined (by a line element) to smaller x first, then id."""
    x = modes.coordinates[:, 0]
    idx = idx[np.lexsort((modes.node_ids[idx], x[idx]))]
    xtol = _xtol(x[idx])
    e = modes.edges
    for k in np.flatnonzero(np.diff(x[idx]) <= xtol):
        a, b = idx[k], idx[k + 1]
        if e is not None and len(e) and _side(e, x, b, xtol) < _side(e, x, a, xtol):
            idx[k], idx[k + 1] = b, a
    return _check_groups(modes, idx)


def _side(edges, x, i, xtol) -> int:
    """-1 if node i is joined only to smaller x, +1 only to larger x, else 0."""
    nb = np.concatenate([edges[edges[:, 0] == i, 1], edges[edges[:, 1] == i, 0]])
    left = bool(np.any(x[nb] < x[i] - xtol))
    right = bool(np.any(x[nb] > x[i] + xtol))
    return int(right) - int(left)


def _check_groups(modes, idx):
    x = modes.coordinates[idx, 0]
    if len(idx) < 2:
        raise ValueError(f"a line needs at least two nodes, got {len(idx)}")
    same = np.diff(x) <= _xtol(x)
    triple = np.flatnonzero(same[:-1] & same[1:])
    if len(triple):
        i = triple[0]
        ids = modes.node_ids[idx[i : i + 3]]
        raise ValueError(
            f"nodes {', '.join(map(str, ids))} share x = {x[i]:.6g} m: at one x a line can "
            "have at most two nodes (the end of one span and the start of the next)"
        )
    if np.all(same):
        raise ValueError("all nodes of the line share one x")
    return idx


def _pieces(x, xtol):
    """Start/stop positions of runs of nodes without a zero-length gap."""
    cut = np.flatnonzero(np.diff(x) <= xtol) + 1
    bounds = np.concatenate([[0], cut, [len(x)]])
    return list(zip(bounds[:-1], bounds[1:], strict=True))


def _fit_slopes(x, f, pieces, method):
    """Slopes d/dx of a C1 cubic fit through f (n_modes, n) per piece."""
    from scipy.interpolate import CubicSpline, PchipInterpolator

    s = np.zeros_like(f)
    for a, b in pieces:
        xp, fp = x[a:b], f[:, a:b]
        if b - a < 2:
            continue
        if b - a == 2:
            s[:, a:b] = ((fp[:, 1] - fp[:, 0]) / (xp[1] - xp[0]))[:, None]
        elif method == "pchip":
            s[:, a:b] = PchipInterpolator(xp, fp, axis=1).derivative()(xp)
        else:
            s[:, a:b] = CubicSpline(xp, fp, axis=1, bc_type="not-a-knot")(xp, 1)
    return s


def sample_line(modes: ModeSet, spec: LineNodes, *, with_ux: bool = False) -> ModeLine:
    """The :class:`ModeLine` carried by the nodes ``spec`` selects (module docstring).

    With ``with_ux`` the coefficients also hold ``ux`` (linear), for mass checks.
    """
    idx = select_nodes(modes, spec)
    x = modes.coordinates[idx, 0]
    xtol = _xtol(x)
    pieces = _pieces(x, xtol)
    seg_a = np.concatenate([np.arange(a, b - 1) for a, b in pieces])
    seg_b = seg_a + 1
    L = x[seg_b] - x[seg_a]
    slopes = spec.slopes or ("rotations" if modes.has_rotations else "spline")
    if slopes == "rotations" and not modes.has_rotations:
        raise ValueError(
            f"slopes = 'rotations' but {modes.source or 'the mode file'} has no rotations; "
            "use 'spline' or 'pchip'"
        )
    w = modes.component("uz")[idx].T  # (n_modes, n)
    v = modes.component("uy")[idx].T
    if slopes == "rotations":
        sw = -modes.component("ry")[idx].T
        sv = modes.component("rz")[idx].T
    else:
        sw = _fit_slopes(x, w, pieces, slopes)
        sv = _fit_slopes(x, v, pieces, slopes)
    if modes.has_rotations:
        rx = modes.component("rx")[idx].T
    elif spec.twist_from is not None:
        rx = _twist(modes, spec, idx, w, pieces)
    else:
        warnings.warn(
            f"{modes.source or 'mode file'}: no rotations and no twist_from line: the twist rx "
            "of this line is taken as zero (an eccentric track gets no twist contribution)",
            stacklevel=2,
        )
        rx = np.zeros_like(w)
    coef = {
        "z": hermite_coefficients(w[:, seg_a], sw[:, seg_a], w[:, seg_b], sw[:, seg_b], L),
        "y": hermite_coefficients(v[:, seg_a], sv[:, seg_a], v[:, seg_b], sv[:, seg_b], L),
        "rx": linear_coefficients(rx[:, seg_a], rx[:, seg_b]),
    }
    if with_ux:
        u = modes.component("ux")[idx].T
        coef["ux"] = linear_coefficients(u[:, seg_a], u[:, seg_b])
    return ModeLine(x[seg_a], L, coef)


def _twist(modes, spec, idx, w, pieces):
    other_spec = LineNodes(
        nodes=spec.twist_from.nodes,
        node_set=spec.twist_from.node_set,
        polyline=spec.twist_from.polyline,
        tolerance=spec.twist_from.tolerance,
        slopes=spec.twist_from.slopes or spec.slopes,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        other = sample_line(modes, other_spec)
    oidx = select_nodes(modes, other_spec)
    x = modes.coordinates[idx, 0]
    # Evaluate the other line on the segment that belongs to the same side of a joint: the last
    # node of a piece takes the segment ending there, every other node the one starting there.
    last = np.zeros(len(x), dtype=bool)
    last[[b - 1 for _, b in pieces]] = True
    lo, hi = other.x_start, other.x_end
    xt = 1e-9 * max(1.0, hi - lo)
    if np.any((x < lo - xt) | (x > hi + xt)):
        raise ValueError(
            f"twist_from line covers x = {lo:.6g} .. {hi:.6g} m, the line x = {x.min():.6g} .. "
            f"{x.max():.6g} m: it must cover the whole line"
        )
    seg = np.where(
        last,
        np.searchsorted(other.x0, x - xt, side="right") - 1,
        np.searchsorted(other.x0, x + xt, side="right") - 1,
    )
    seg = np.clip(seg, 0, len(other.x0) - 1)
    xi = np.clip((x - other.x0[seg]) / other.length[seg], 0.0, 1.0)
    c = other.coef["z"][:, seg, :]
    z_other = c[..., 0] + xi * (c[..., 1] + xi * (c[..., 2] + xi * c[..., 3]))
    ox = modes.coordinates[oidx, 0]
    y_other = np.interp(x, ox, modes.coordinates[oidx, 1])
    dy = modes.coordinates[idx, 1] - y_other
    if np.any(np.abs(dy) < 1e-6):
        raise ValueError("the twist_from line must be at a different y from the line")
    return (w - z_other) / dy


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)


def line_modal_mass(line: ModeLine, mass: float, polar_mass: float = 0.0) -> dict:
    """Kinetic-energy integrals of every mode along a line, per unit modal velocity squared.

    Returns ``z``, ``y``, ``rx``, ``ux`` (when the line holds ``ux``) and ``total`` arrays
    (n_modes,) [kg]: int m phi_z^2 dx, int m phi_y^2 dx, int I_p phi_rx^2 dx, int m phi_x^2 dx.
    For a beam-like deck whose whole mass m [kg/m], I_p [kg m] sits on the line, ``total`` is the
    modal mass (1 for mass-normalised shapes; exact for Euler-Bernoulli elements with consistent
    mass and rotations, which carry no rotary inertia).
    """
    xi = 0.5 * (_GAUSS_X + 1.0)
    xq = (line.x0[:, None] + line.length[:, None] * xi[None, :]).ravel()
    dx = (line.length[:, None] * (0.5 * _GAUSS_W)[None, :]).ravel()

    def integral(q, rho):
        return rho * (line.evaluate(xq, q) ** 2 @ dx)

    out = {"z": integral("z", mass), "y": integral("y", mass), "rx": integral("rx", polar_mass)}
    if "ux" in line.coef:
        out["ux"] = integral("ux", mass)
    out["total"] = sum(out.values())
    return out


def classify_line(energy: dict, threshold: float = 0.8) -> tuple[str, ...]:
    """Mode types from :func:`line_modal_mass` shares, as the frame classifies its modes."""
    names = {"z": "vertical", "y": "lateral", "rx": "torsional", "ux": "axial"}
    parts = {names[k]: v for k, v in energy.items() if k in names}
    total = np.maximum(sum(parts.values()), 1e-300)
    out = []
    for i in range(len(total)):
        best = max(parts, key=lambda n: parts[n][i])
        out.append(best if parts[best][i] / total[i] >= threshold else "coupled")
    return tuple(out)
