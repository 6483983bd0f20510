"""The nonlinear wheel-rail contact of a vehicle unit laid out for the step loops.

Within a step a vehicle is linear (its condensed matrices, :mod:`vbi3d.solve.system`); each
wheel with a nonlinear contact (:attr:`vbi3d.vehicle.Contact.nonlinear`) adds correction forces
c (:mod:`vbi3d.solve.contact_law`) along its vertical, lateral and longitudinal contact rows
W, a generalised force W^T c.  Through the condensed step they move the free DOFs and the rail
forces by

    u += D c,   P += E c,   D = K_hat^-1 W_f^T,   E = W_r^T - B D,

and the wheels' observations (gaps, linear creep forces) by Jo c, Jo = (O_u + c1 O_v)_f D.
Why this form: the condensed matrices (the hot path) keep the linearised contact and stay as
they are; the correction is a load of the coupling loop; and Newton's method on the few
corrections of a unit, with the unit's own step response as Jacobian, solves the law exactly
within the step (the bridge's compliance, two or three orders below the wheels', only makes
the loop check the residual once more after the rails have moved).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi3d.solve import contact_law as law

__all__ = ["WheelLaws", "wheel_laws", "separated", "unit_law", "solve_law", "law_pass",
           "corrected_loads", "static_corrections", "law_tolerance", "Scratch"]


@dataclass
class WheelLaws:
    """The nonlinear contacts of one model (after ``at_speed``).

    Attributes
    ----------
    n_wheels : int
    z_contact : numpy.ndarray
        Per wheel, the index of its vertical contact in ``model.contacts``.
    W : numpy.ndarray
        (3 n_wheels, n + nr): the force rows of its corrections (z, y, x per wheel).
    Ou, Ov : numpy.ndarray
        (N_OBS n_wheels, n + nr): the observations' rows over displacements and velocities.
    obs_cols, obs_u, obs_v : numpy.ndarray
        The same rows, sparse (a wheel's observations read two or three of the unit's
        freedoms): per row the columns of [u_f, r] (int64; padding: column 0) and the weights
        of the displacements and of the velocities (padding: 0), (N_OBS n_wheels, width).
    par : numpy.ndarray
        (n_wheels, N_PAR) constants of the law.
    scale : float
        Force scale of the residual test: the largest static wheel load [N].
    separated : frozenset
        The indices in ``model.contacts`` of the vertical contacts whose wheels the law lifts
        itself (``PAR_SEPARATES``): the loops never condense them open.
    """

    n_wheels: int
    z_contact: np.ndarray
    W: np.ndarray
    Ou: np.ndarray
    Ov: np.ndarray
    par: np.ndarray
    scale: float
    separated: frozenset = frozenset()
    obs_cols: np.ndarray = None
    obs_u: np.ndarray = None
    obs_v: np.ndarray = None

    def __post_init__(self):
        if self.obs_cols is None:
            self.obs_cols, self.obs_u, self.obs_v = sparse_rows(self.Ou, self.Ov)

    @property
    def obs_width(self) -> int:
        """Entries per sparse observation row."""
        return self.obs_cols.shape[1]


def sparse_rows(Ou, Ov):
    """(cols, u, v): the rows of Ou and Ov over their common non-zero columns, padded to the
    longest row (at least one entry) with column 0 and weight 0."""
    nz = (Ou != 0) | (Ov != 0)
    width = max(1, int(nz.sum(axis=1).max(initial=0)))
    cols = np.zeros((Ou.shape[0], width), dtype=np.int64)
    u, v = np.zeros((Ou.shape[0], width)), np.zeros((Ou.shape[0], width))
    for k in range(Ou.shape[0]):
        j = np.flatnonzero(nz[k])
        cols[k, :len(j)] = j
        u[k, :len(j)], v[k, :len(j)] = Ou[k, j], Ov[k, j]
    return cols, u, v


_BY_MODEL: dict = {}


LAW_LIFTS = True  # False: every lifted wheel is condensed open instead (to compare the two)


def wheel_laws(model) -> WheelLaws | None:
    """The :class:`WheelLaws` of a model, or None when none of its contacts is nonlinear."""
    key = (id(model), LAW_LIFTS)
    if key in _BY_MODEL and _BY_MODEL[key][0] is model:
        return _BY_MODEL[key][1]
    out = _build(model)
    if len(_BY_MODEL) > 64:
        _BY_MODEL.clear()
    _BY_MODEL[key] = (model, out)
    return out


def _build(model):
    contacts = model.contacts
    if not any(c.nonlinear for c in contacts):
        return None
    nq = model.n_dofs + model.n_rail
    speed = model.rolling_speed
    wheels = []
    for j, c in enumerate(contacts):
        if c.direction != "z" or model.dimension != "3d":
            continue
        lat = next((i for i, d in enumerate(contacts)
                    if d.direction == "y" and (d.axle, d.side) == (c.axle, c.side)), None)
        if c.nonlinear or (lat is not None and contacts[lat].nonlinear):
            wheels.append((j, lat))
    if model.dimension != "3d":  # 2D: one vertical contact per axle, Hertz only
        wheels = [(j, None) for j, c in enumerate(contacts) if c.direction == "z" and c.nonlinear]
    nw = len(wheels)
    W = np.zeros((law.N_CORR * nw, nq))
    Ou = np.zeros((law.N_OBS * nw, nq))
    Ov = np.zeros((law.N_OBS * nw, nq))
    par = np.zeros((nw, law.N_PAR))
    for i, (jz, jy) in enumerate(wheels):
        cz = contacts[jz]
        z, o = law.N_CORR * i, law.N_OBS * i
        W[z + law.CORR_Z] = cz.w
        Ou[o + law.OBS_GAP_Z] = cz.w
        if cz.c:  # (the rate only where there is contact damping)
            Ov[o + law.OBS_RATE_Z] = cz.w
        par[i, law.PAR_KZ] = cz.k
        par[i, law.PAR_CZ] = cz.c
        par[i, law.PAR_G] = cz.hertz_G
        # the law lifts the wheel where it observes every force of the wheel's linear contacts
        # (no damper across the rail but the creep's, no third contact, its spin creep moment
        # along the longitudinal row: below)
        par[i, law.PAR_SEPARATES] = float(LAW_LIFTS and cz.one_sided and sum(
            (d.axle, d.side) == (cz.axle, cz.side) for d in contacts) == 1 + (jy is not None))
        if jy is None:
            continue
        cy = contacts[jy]
        par[i, law.PAR_KY] = cy.k
        if not abs(cy.c - cy.creep_c) <= 1e-12 * abs(cy.c):
            par[i, law.PAR_SEPARATES] = 0.0
        W[z + law.CORR_Y] = cy.w
        Ou[o + law.OBS_GAP_Y] = cy.w
        # the linear creep forces on the wheel: the lateral slip damper and the rolling
        # creep terms whose force acts along this wheel's lateral or longitudinal row
        Ov[o + law.OBS_FY] -= cy.creep_c * cy.w
        terms = [t for t in model.rolling if (t.axle, t.side) == (cz.axle, cz.side)]
        spin = []
        for t in terms:
            if np.array_equal(t.force_row, cy.w):
                row = law.OBS_FY
            elif t.label.split(": ")[-1].startswith("f11"):
                row = law.OBS_FX
                W[z + law.CORR_X] = t.force_row
            else:
                spin.append(t)  # spin moments: not saturated
                continue
            Ou[o + row] -= t.f * t.displacement_row
            Ov[o + row] -= t.f / speed * t.velocity_row
        for t in spin:  # observed for a lifted wheel, as forces along the longitudinal row
            scale = _along(t.force_row, W[z + law.CORR_X])
            if scale is None:  # (not a yaw of the row: a lifted wheel would keep it)
                par[i, law.PAR_SEPARATES] = 0.0
                continue
            Ou[o + law.OBS_SPIN] -= scale * t.f * t.displacement_row
            Ov[o + law.OBS_SPIN] -= scale * t.f / speed * t.velocity_row
        par[i, law.PAR_MU] = cy.friction
        par[i, law.PAR_KF] = cy.flange_k
        par[i, law.PAR_CLEARANCE] = cy.flange_clearance
        par[i, law.PAR_ANGLE] = cy.flange_angle
    law.flange_constants(par)
    static = np.abs(model.static_rail_forces()) if model.n_dofs else np.zeros(1)
    separated = frozenset(j for i, (j, _) in enumerate(wheels) if par[i, law.PAR_SEPARATES])
    return WheelLaws(nw, np.array([j for j, _ in wheels], dtype=np.int64), W, Ou, Ov, par,
                     max(float(static.max(initial=0.0)), 1e3), separated)


def _along(row: np.ndarray, base: np.ndarray) -> float | None:
    """a with row = a base (a generalised force along ``row`` is a force a along ``base``),
    or None when the two are not parallel."""
    k = int(np.argmax(np.abs(base)))
    if base[k] == 0.0:
        return None
    a = row[k] / base[k]
    return float(a) if np.allclose(row, a * base, rtol=0.0, atol=1e-12 * abs(row[k])) else None


def separated(model) -> frozenset:
    """The contacts of a model whose wheels the nonlinear law lifts itself
    (:mod:`vbi3d.solve.contact_law`, "Lifting"): never condensed open."""
    laws = wheel_laws(model)
    return laws.separated if laws is not None else frozenset()


def unit_law(unit, c1: float):
    """The unit's law matrices for its current contact set (cached on the unit):
    (laws, D, E, Jo, tread, blocks), or None when its model has no nonlinear contact;
    ``blocks`` the groups of wheels Newton's method solves together
    (:func:`vbi3d.solve.contact_law.wheel_blocks` of Jo)."""
    laws = wheel_laws(unit.model)
    if laws is None:
        return None
    cache = unit.__dict__.setdefault("_law_cache", {})
    key = tuple(unit.open_mask)
    if key not in cache:
        n = unit.model.n_dofs
        D = unit.Kinv @ laws.W[:, :n].T
        E = laws.W[:, n:].T - unit.B @ D
        Jo = (laws.Ou[:, :n] + c1 * laws.Ov[:, :n]) @ D
        tread = np.array([j not in unit.open_mask for j in laws.z_contact], dtype=np.bool_)
        if len(cache) > 64:
            cache.clear()
        cache[key] = (laws, D, E, Jo, tread, law.wheel_blocks(Jo, laws.n_wheels))
    return cache[key]


class Scratch:
    """Work arrays of :func:`vbi3d.solve.contact_law.solve_unit` for up to ``nw`` wheels."""

    def __init__(self, nw: int):
        nc, no = law.N_CORR * max(nw, 1), law.N_OBS * max(nw, 1)
        self.dc, self.obs, self.phi = np.zeros(nc), np.zeros(no), np.zeros(nc)
        self.Jphi = np.zeros((nc, law.N_OBS))
        self.A, self.R = np.zeros((nc, nc)), np.zeros(nc)
        # the last law_pass: its largest residual and change (relative to the wheel load)
        # and each unit's change of its corrections
        self.res_pass, self.dc_pass, self.changes = 0.0, 0.0, {}


MAX_LAW_PASSES = 20  # couplings of one step before the law is declared not converged
MAX_NEWTON = 30  # Newton iterations of a unit's law with its rails held


def law_tolerance(analysis) -> float:
    """Tolerance of the law's residual, relative to a unit's largest static wheel load: a
    hundredth of the wheel-rail loop's.  The law's residual is a load of the next steps, and
    over a run the two errors add up: with a tenth a run's contact forces strayed from the
    direct solution by 1.2 times the tolerance the user asked of the coupling
    (tests/test_engine_vbi.py), with a hundredth they stay within it."""
    return 0.01 * analysis.tolerance


def solve_law(laws: WheelLaws, obs0, Jo, tread, blocks, c, tol: float, scratch: Scratch):
    """:func:`vbi3d.solve.contact_law.solve_unit` for a unit: (residual at the start [N],
    Newton iterations); the change of the corrections is in ``scratch.dc``."""
    s = scratch
    return law.solve_unit(laws.n_wheels, 0, obs0, Jo[None], laws.par[None], tread[None],
                          blocks[None], len(blocks) - 1, c, s.dc, tol * laws.scale, MAX_NEWTON,
                          s.obs, s.phi, s.Jphi, s.A, s.R)


def corrected_loads(system, law_units, laws, corr, hu_lin, p0_lin):
    """The nonlinear contacts' corrections as loads of the linear step: (h + D c of each unit,
    p0 + E c under its inputs), from the linear step's ``hu_lin`` (per unit) and ``p0_lin``;
    ``laws[k]`` :func:`unit_law`'s tuple (D second, E third)."""
    p0, hu = p0_lin.copy(), dict(hu_lin)
    for k in law_units:
        _, D, E, *_ = laws[k]
        hu[k] = hu_lin[k] + D @ corr[k]
        p0[system.units[k].inputs] += E @ corr[k]
    return hu, p0


def law_pass(system, law_units, laws, jacobians, corr, u1, ud1, r, rd, tol: float,
              scratch: Scratch):
    """One pass of the units' contact laws after a coupled solve of the step: each unit's
    observations at the state (u1, ud1 of the vehicles; r, rd under the inputs), Newton's
    method on its corrections with ``jacobians[k]`` (the observations' response), and
    ``corr[k]`` moved by the change where the residual exceeds ``tol`` times its wheel load.
    ``laws[k]`` is :func:`unit_law`'s tuple (laws first, tread fifth, blocks last).  Returns None when a
    unit's Newton did not converge, else whether every residual was within the tolerance (the
    corrections unchanged: the step has settled).  ``scratch`` keeps the pass's largest
    residual and change and the changes (see :class:`Scratch`)."""
    settled = True
    scratch.res_pass, scratch.dc_pass, scratch.changes = 0.0, 0.0, {}
    for k in law_units:
        unit = system.units[k]
        lw, tread, blocks = laws[k][0], laws[k][4], laws[k][-1]
        f, i = unit.dofs, unit.inputs
        obs0 = (lw.Ou @ np.concatenate([u1[f], r[i]])
                + lw.Ov @ np.concatenate([ud1[f], rd[i]]))
        resid, its = solve_law(lw, obs0, jacobians[k], tread, blocks, corr[k], tol, scratch)
        if its >= MAX_NEWTON:
            return None
        scratch.res_pass = max(scratch.res_pass, resid / lw.scale)
        if resid > tol * lw.scale:
            settled = False
            dc = scratch.dc[:len(corr[k])].copy()
            corr[k] = corr[k] + dc
            scratch.changes[k] = dc
            scratch.dc_pass = max(scratch.dc_pass, float(np.abs(dc).max()) / lw.scale)
    return settled


def static_corrections(unit, u_f, r0, tol: float):
    """Static equilibrium of a unit with its nonlinear contacts, rails at ``r0``, from the
    linear one ``u_f``: (corrections, new u_f, rail-force change).  Rails held, at rest."""
    laws = wheel_laws(unit.model)
    n = unit.model.n_dofs
    K = unit.model.K.toarray()
    D = np.linalg.solve(K[:n, :n], laws.W[:, :n].T)
    Jo = laws.Ou[:, :n] @ D
    obs0 = laws.Ou @ np.concatenate([u_f, r0])
    c = np.zeros(laws.W.shape[0])
    s = Scratch(laws.n_wheels)
    tread = np.ones(laws.n_wheels, dtype=np.bool_)
    _, its = solve_law(laws, obs0, Jo, tread, law.wheel_blocks(Jo, laws.n_wheels), c, tol, s)
    if its >= MAX_NEWTON:
        raise RuntimeError(f"{unit.model.name}: no static equilibrium on the nonlinear contacts")
    c = s.dc.copy()[:len(c)]
    return c, u_f + D @ c, laws.W[:, n:].T @ c
