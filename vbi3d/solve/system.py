"""The coupled problem, laid out as arrays before the time loop.

Everything the step loop needs is computed here, once: the time grid, the position of every rail
input (wheel) at every step, the irregularity under it, and for each vehicle unit its Newmark
effective matrix and the *condensed* response of its rail forces to its rail inputs.

Condensation.  Within one Newmark step a vehicle is linear, so its new free displacements are

    u = h + S_r r + S_v r' + S_a r''                                            (1)

(h from the step's history and gravity; r, r', r'' the rail displacement, velocity and
acceleration at its wheels) and the forces it puts on the rail are

    P = P_h + H_r r + H_v r' + H_a r''.                                          (2)

The coupling iteration then needs only the small products (2) per unit, never a vehicle solve.
The rail motion under wheel i on track k at position x_i(t) with modal coordinates q is

    r_i = s_i psi_i(x_i) . q + irregularity,                                      (3)

psi_i the rail-level mode shape (z + y_w rx for a vertical input at lateral position y_w, y - h rx
for a lateral one) and s_i = 1 for vertical inputs, the train direction for lateral ones (the
vehicle frame's y points to the train's left).  Its modal forces are Q = sum_i s_i psi_i P_i.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg

from vbi3d.model import Analysis, TrackSetup, TrainRun, default_time_step
from vbi3d.solve.newmark import Newmark

__all__ = ["TrackSetup", "TrainRun", "Analysis", "CoupledSystem", "UnitBlock", "build_system"]


@dataclass
class UnitBlock:
    """One vehicle unit's condensed step matrices (see the module docstring)."""

    model: object
    run: int  # index of its TrainRun
    inputs: np.ndarray  # global indices of its rail inputs
    dofs: np.ndarray  # global indices of its free DOFs
    Kinv: np.ndarray = None
    Mff: np.ndarray = None
    Cff: np.ndarray = None
    Mrf: np.ndarray = None
    Crf: np.ndarray = None
    B: np.ndarray = None
    S: tuple = ()  # (S_r, S_v, S_a)
    H: tuple = ()  # (H_r, H_v, H_a)
    g_f: np.ndarray = None
    g_r: np.ndarray = None
    static_forces: np.ndarray = None
    u_const: np.ndarray = None  # added to h of eq. 1 (the static state in moving-load runs)
    open_mask: tuple = ()  # contacts currently open (lifted wheels)
    _cache: dict = field(default_factory=dict)
    _dense: tuple | None = None  # (M, C, K) over [free, rail], all contacts closed
    _static: np.ndarray | None = None
    _coupled: np.ndarray | None = None  # free DOFs that the rail inputs act on
    _contact_terms: list | None = None  # per contact: flat indices and values of w w^T


@dataclass
class CoupledSystem:
    """Arrays for the step loop. Shapes: n steps, m modes, w rail inputs, d vehicle DOFs."""

    bridge: object
    tracks: list
    runs: list
    analysis: Analysis
    newmark: Newmark
    time: np.ndarray  # (n,)
    x: np.ndarray  # (n, w) position of each rail input along x [m]
    irr: tuple  # (r, r', r'') of the irregularity under each input, each (n, w)
    input_track: np.ndarray  # (w,) track index
    input_vertical: np.ndarray  # (w,) bool
    input_weight: np.ndarray  # (w,) y_w for vertical inputs, -h for lateral [m]
    input_sign: np.ndarray  # (w,) s_i
    input_vx: np.ndarray  # (w,) dx/dt [m/s]
    input_path: np.ndarray  # (w,) the input's path (same track, same x at every step: an axle)
    input_names: list
    units: list
    n_dofs: int
    dof_names: list
    warnings: list = field(default_factory=list)
    # track structures (vbi3d.solve.track_layout.StructureLayout), None: wheels on the deck
    structure: object = None

    @property
    def n_steps(self) -> int:
        return len(self.time)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)


def path_safe(name: str) -> str:
    """``name`` as an HDF5 group and file name: letters, digits, ``_`` and ``-`` only."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", str(name)).strip("_") or "train"


def unit_ids(runs, units) -> list[str]:
    """Stable, unique, path-safe identifiers of the vehicle ``units`` of ``runs``, in order:
    ``<train>/car<NN>``, NN the unit's position in its train from the front (1-based, two or
    more digits), ``<train>`` the run's name made path-safe (``train1``).  Wheel names are the
    unit's identifier and the rail input (``train1/car05/axle2.left.z``)."""
    trains: dict = {}
    for r, run in enumerate(runs):
        base, k = path_safe(run.name), 2
        name = base
        while name in trains.values():  # two names made the same by path_safe
            name, k = f"{base}_{k}", k + 1
        trains[r] = name
    count = np.bincount([u.run for u in units], minlength=len(runs))
    seen = np.zeros(len(runs), dtype=int)
    out = []
    for unit in units:
        seen[unit.run] += 1
        width = max(2, len(str(count[unit.run])))
        out.append(f"{trains[unit.run]}/car{seen[unit.run]:0{width}d}")
    return out


def build_system(bridge, tracks, runs, analysis: Analysis) -> CoupledSystem:
    """Lay out the coupled problem: time grid, rail inputs, condensed vehicle blocks."""
    names = [t.name for t in tracks]
    x0_deck, x1_deck = bridge.x_range
    L_deck = x1_deck - x0_deck
    units, inputs = [], []
    t_end = 0.0
    n_dofs = 0
    # speed-dependent vehicle terms (creep dampers f22 / V) are fixed once per run
    runs = [replace(run, train=run.train.at_speed(run.speed)) for run in runs]
    for r, run in enumerate(runs):
        k = names.index(run.track)
        track = tracks[k]
        d, v = run.direction, run.speed
        axles = run.train.axle_positions
        first = float(axles.min())
        x_entry = x0_deck if d > 0 else x1_deck
        t_in = run.entry_time + analysis.approach / v
        t_end = max(t_end, t_in + (L_deck + float(axles.max()) - first) / v)
        for model, offset in zip(run.train.units, run.train.unit_offsets, strict=True):
            idx = []
            for name in model.rail_names:
                parts = name.split(".")
                axle = int(parts[0][4:]) - 1
                behind = offset + model.axle_offsets[axle] - first
                vertical = parts[-1] == "z"
                if model.dimension == "2d":
                    y_w = track.line.eccentricity
                    side = 0.0
                else:
                    side = 1.0 if parts[1] == "left" else -1.0
                    y_w = track.line.eccentricity + d * side * _half_gauge(model, axle)
                inputs.append(
                    dict(
                        track=k,
                        # position at t: x_entry + d (v (t - t_in) - behind)
                        x_at_zero=x_entry + d * (-v * t_in - behind),
                        vx=d * v,
                        vertical=vertical,
                        weight=y_w if vertical else -track.line.height,
                        sign=1.0 if vertical else float(d),
                        side=side * d,  # +1: the track's left rail, -1: its right rail
                        run=r,
                        behind=behind,
                    )
                )
                idx.append(len(inputs) - 1)
            dofs = np.arange(n_dofs, n_dofs + model.n_dofs)
            n_dofs += model.n_dofs
            units.append(UnitBlock(model=model, run=r, inputs=np.array(idx, dtype=int), dofs=dofs))
    # the vehicles' DOFs and rail inputs named as in the results file (train1/car05/body.z,
    # train1/car05/axle2.left.z), so messages name what the user finds there
    input_names, dof_names = [""] * len(inputs), [""] * n_dofs
    for key, unit in zip(unit_ids(runs, units), units, strict=True):
        for i, rail in zip(unit.inputs, unit.model.rail_names, strict=True):
            input_names[i] = f"{key}/{rail}"
        for j, dof in zip(unit.dofs, unit.model.dof_names, strict=True):
            dof_names[j] = f"{key}/{dof}"
    t_end += analysis.free_vibration

    # the irregular track over the stretch the wheels cover (needed for the time step)
    ends = np.array([[i["x_at_zero"] for i in inputs],
                     [i["x_at_zero"] + i["vx"] * t_end for i in inputs]])
    tracks = [_with_profile(track, k, inputs, ends) for k, track in enumerate(tracks)]

    warnings = []
    dt_auto, resolved = default_time_step(bridge, units, analysis, tracks, runs)
    dt = analysis.dt if analysis.dt is not None else dt_auto
    if analysis.dt is not None and analysis.dt > 2.0 * dt_auto:
        warnings.append(
            f"time step {analysis.dt:g} s is coarse for {resolved}: "
            f"that asks for dt <= {dt_auto:.2e} s"
        )
    nm = Newmark(dt, analysis.beta, analysis.gamma)
    n_steps = int(math.ceil(t_end / dt)) + 1
    time = np.arange(n_steps) * dt

    x = np.empty((n_steps, len(inputs)))
    for i, inp in enumerate(inputs):
        x[:, i] = inp["x_at_zero"] + inp["vx"] * time
    # the inputs of an axle share their path, x = x0 + vx t on one track: numbered once here
    paths = {}
    path = np.array([paths.setdefault((i["track"], i["x_at_zero"], i["vx"]), len(paths))
                     for i in inputs], dtype=int)
    irr = _irregularity_under_wheels(tracks, runs, inputs, path, x, dt)

    system = CoupledSystem(
        bridge=bridge,
        tracks=tracks,
        runs=runs,
        analysis=analysis,
        newmark=nm,
        time=time,
        x=x,
        irr=irr,
        input_track=np.array([i["track"] for i in inputs], dtype=int),
        input_vertical=np.array([i["vertical"] for i in inputs], dtype=bool),
        input_weight=np.array([i["weight"] for i in inputs], dtype=float),
        input_sign=np.array([i["sign"] for i in inputs], dtype=float),
        input_vx=np.array([i["vx"] for i in inputs], dtype=float),
        input_path=path,
        input_names=input_names,
        units=units,
        n_dofs=n_dofs,
        dof_names=dof_names,
        warnings=warnings,
    )
    if any(t.structure is not None for t in tracks):
        from vbi3d.solve.track_layout import build_layout

        side = np.array([i["side"] for i in inputs], dtype=float)
        system.structure = build_layout(bridge, tracks, system.input_track,
                                        system.input_vertical, side, x, nm)
    for unit in units:
        condense(unit, nm, analysis.interaction)
    return system


def _with_profile(track: TrackSetup, k: int, inputs: list, x: np.ndarray) -> TrackSetup:
    """Build a track's irregularity from its factory so that every train starts on smooth
    track: the profile begins (with its run-in taper) just ahead of the leading axle of the
    trains running towards +x, and ends likewise ahead of those running towards -x."""
    irr = track.irregularity
    if irr is None:
        return track
    if hasattr(irr, "rails"):  # an irregularity object given directly
        return replace(track, shortest_wavelength=getattr(irr, "min_wavelength", math.inf))
    cols = [i for i, inp in enumerate(inputs) if inp["track"] == k]
    if not cols:  # no train on this track
        return replace(track, irregularity=None)
    fwd = [x[0, i] for i in cols if inputs[i]["vx"] > 0]
    back = [x[0, i] for i in cols if inputs[i]["vx"] < 0]
    x_start = max(fwd) if fwd else float(x[:, cols].min()) - 1.0
    x_end = min(back) if back else float(x[:, cols].max()) + 1.0
    if not x_end > x_start:  # trains start side by side: cover everything instead
        x_start, x_end = float(x[:, cols].min()) - 1.0, float(x[:, cols].max()) + 1.0
    profile = irr(float(x_start), float(x_end))
    if back and profile.taper.run_out <= 0.0:
        profile = replace(profile, taper=replace(profile.taper, run_out=profile.taper.run_in))
    lam = profile.min_wavelength  # of the profile itself, not of its table
    if not profile.is_zero:
        profile = profile.sampled()  # Hermite tables: the fast path for millions of points
    return replace(track, irregularity=profile, shortest_wavelength=lam)


def _half_gauge(model, axle: int) -> float:
    for body in getattr(model, "bodies", ()):
        if getattr(body, "axle", None) == axle:
            return float(body.b0)
    return 0.7175  # half the 1435 mm standard gauge


_STEPS_PER_BLOCK = 128  # steps of the irregularity under the wheels evaluated at a time


def _rails_stacked(irr, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rail values and slopes at x, the rails z_L, z_R, y_L, y_R on the last axis."""
    if hasattr(irr, "rails_stacked"):
        return irr.rails_stacked(x)
    values, slopes = irr.rails(x)  # an irregularity object given directly: (4, *x.shape)
    return np.moveaxis(values, 0, -1), np.moveaxis(slopes, 0, -1)


def _irregularity_under_wheels(tracks, runs, inputs, path, x, dt):
    """Irregularity (r, dr/dt, d2r/dt2) under every rail input at every step, in the vehicle
    frame: the wheel's rail for vertical inputs (2D: the mean of the two rails), the lateral
    rail position times the train direction for lateral ones, plus hunting."""
    n, w = x.shape
    r = np.zeros((n, w))
    rd = np.zeros((n, w))
    for k, track in enumerate(tracks):
        irr = track.irregularity
        sel = np.array([i for i, inp in enumerate(inputs) if inp["track"] == k], dtype=int)
        if irr is None or irr.is_zero or not sel.size:
            continue
        # evaluated once per path (the inputs of an axle share theirs), the rails z_L, z_R,
        # y_L, y_R on the last axis; each input reads one rail (2D: the mean of the two)
        paths, first = np.unique(path[sel], return_index=True)
        col = 4 * np.searchsorted(paths, path[sel])
        vertical = np.array([inputs[i]["vertical"] for i in sel], dtype=bool)
        side = np.array([inputs[i]["side"] for i in sel], dtype=float)
        both = vertical & (side == 0)
        rail = np.where(vertical, np.where(side > 0, 0, 1), np.where(side > 0, 2, 3))
        rail[both] = 0
        weight = np.where(vertical, np.where(both, 0.5, 1.0),
                          [inputs[i]["sign"] for i in sel])
        vx_weight = np.array([inputs[i]["vx"] for i in sel]) * weight
        xp = x[:, sel[first]]
        into = slice(None) if np.array_equal(sel, np.arange(w)) else sel  # all inputs: a view
        for a in range(0, n, _STEPS_PER_BLOCK):  # a block of steps at a time: in the cache
            b = min(a + _STEPS_PER_BLOCK, n)
            values, slopes = _rails_stacked(irr, xp[a:b])
            values, slopes = values.reshape(b - a, -1), slopes.reshape(b - a, -1)
            v, s = np.take(values, col + rail, axis=1), np.take(slopes, col + rail, axis=1)
            if both.any():
                v[:, both] += values[:, col[both] + 1]
                s[:, both] += slopes[:, col[both] + 1]
            if isinstance(into, slice):
                np.multiply(weight, v, out=r[a:b])
                np.multiply(vx_weight, s, out=rd[a:b])
            else:
                r[a:b, into] = weight * v
                rd[a:b, into] = vx_weight * s
    phases = {}
    for i, inp in enumerate(inputs):
        run = runs[inp["run"]]
        if not inp["vertical"] and run.hunting_amplitude > 0:
            # kinematic hunting of the wheelset relative to the track (vehicle frame), with a
            # random phase per axle: y_h = A sin(2 pi x / L_h + phi)
            if inp["run"] not in phases:
                n_axles = run.train.n_axles
                rng = np.random.default_rng(run.hunting_seed)
                phases[inp["run"]] = dict(zip(sorted({j["behind"] for j in inputs
                                                      if j["run"] == inp["run"]}),
                                              rng.uniform(0, 2 * np.pi, n_axles), strict=False))
            phi = phases[inp["run"]][inp["behind"]]
            k = 2 * np.pi / run.hunting_wavelength
            arg = k * x[:, i] + phi
            # run-in: over the first wavelength travelled the amplitude grows as the quintic
            # smoothstep s^3 (10 - 15 s + 6 s^2), whose slope and curvature vanish at both
            # ends: the train starts centred and at rest, and the rail acceleration is
            # continuous (no start-up jolt, no kink where the ramp ends)
            s = np.minimum(np.abs(x[:, i] - x[0, i]) / run.hunting_wavelength, 1.0)
            ramp = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
            dramp = 30.0 * s**2 * (1.0 - s) ** 2 * abs(inp["vx"]) / run.hunting_wavelength
            amp = run.hunting_amplitude
            r[:, i] += amp * ramp * np.sin(arg)
            rd[:, i] += amp * (ramp * k * inp["vx"] * np.cos(arg) + dramp * np.sin(arg))
    ra = np.gradient(rd, dt, axis=0) if n > 2 else np.zeros_like(rd)
    return r, rd, ra


_CONDENSED_CACHE = 64  # condensed contact sets kept per unit


def _spd_inverse(A: np.ndarray) -> np.ndarray:
    """Inverse of the (symmetric positive definite) Newmark effective matrix by Cholesky.

    Not scipy.linalg.inv: for the long chain of an articulated group (171 DOFs) the far
    couplings of the inverse decay to ~1e-90 and the pivoted LU behind inv() then crawls
    through subnormal numbers (0.25 s instead of 2 ms)."""
    N = 0.5 * (A - A.T)  # rolling creep (wheelset yaw) is not symmetric, on a few DOFs J
    J = np.flatnonzero(np.any(N != 0.0, axis=0) | np.any(N != 0.0, axis=1))
    try:
        Sinv = scipy.linalg.cho_solve(scipy.linalg.cho_factor(A - N), np.eye(A.shape[0]))
    except np.linalg.LinAlgError:  # not positive definite (e.g. negative stiffness): general
        return scipy.linalg.inv(A)
    if J.size == 0:
        return Sinv
    # Woodbury: A = S + N[:, J] E_J^T, so A^-1 = S^-1 - S^-1 N_J (I + S^-1_J N_J)^-1 S^-1_J
    SU = Sinv @ N[:, J]
    return Sinv - SU @ np.linalg.solve(np.eye(J.size) + SU[J], Sinv[J])


def condense(unit: UnitBlock, nm: Newmark, interaction: str, open_mask: tuple = ()) -> None:
    """Fill the step matrices of a unit (eqs. 1-2 of the module docstring).

    ``open_mask``: indices of its contacts that are open (wheel lifted): their springs and
    dampers are taken out of K and C, and so is the lateral contact of the same wheel (a
    lifted wheel carries no creep force either).
    """
    key = (interaction, tuple(open_mask))
    if key in unit._cache:
        for name, value in unit._cache[key].items():
            setattr(unit, name, value)
        unit.open_mask = tuple(open_mask)
        return
    model = unit.model
    n, nr = model.n_dofs, model.n_rail
    nq = n + nr
    if unit._dense is None:  # once per unit: dense M, C, K, static rail forces, contact terms
        unit._dense = tuple(A.toarray() for A in (model.M, model.C, model.K))
        unit._static = model.static_rail_forces()  # rails fixed: whatever the contact state
        unit._contact_terms = []
        for c in model.contacts:  # w touches a wheel's DOFs and one rail input: w w^T is tiny
            nz = np.flatnonzero(c.w)
            unit._contact_terms.append(((nz[:, None] * nq + nz).ravel(),
                                        np.outer(c.w[nz], c.w[nz]).ravel()))
    M, C, K = unit._dense
    lifted = {(model.contacts[j].axle, model.contacts[j].side) for j in open_mask}
    removed = [j for j, c in enumerate(model.contacts) if (c.axle, c.side) in lifted]
    if removed:
        terms = [unit._contact_terms[j] for j in removed]
        flat = np.concatenate([t[0] for t in terms])
        ww = np.concatenate([t[1] for t in terms])
        sizes = [len(t[1]) for t in terms]

        def without(A, coefs):  # A - sum_j coef_j w_j w_j^T over the removed contacts
            weights = ww * np.repeat(coefs, sizes)
            return A - np.bincount(flat, weights, minlength=nq * nq).reshape(nq, nq)

        K = without(K, [model.contacts[j].k for j in removed])
        C = without(C, [model.contacts[j].c for j in removed])
        dK, dC = model.creep_of_wheels(lifted)  # and its rolling creep (wheelset yaw)
        K, C = K - dK, C - dC
    g = np.asarray(model.gravity, dtype=float)
    c0, c1, *_ = nm.c
    static = unit._static
    if interaction == "moving-load" or n == 0:
        zero_rr = np.zeros((nr, nr))
        values = dict(
            Kinv=np.zeros((n, n)), Mff=np.zeros((n, n)), Cff=np.zeros((n, n)),
            Mrf=np.zeros((nr, n)), Crf=np.zeros((nr, n)), B=np.zeros((nr, n)),
            S=(np.zeros((n, nr)),) * 3,
            # moving loads: the static rail forces, whatever the rail does
            H=(zero_rr, zero_rr, zero_rr) if interaction == "moving-load" else
            tuple(-A[n:, n:] for A in (K, C, M)),
            g_f=np.zeros(n), g_r=static if interaction == "moving-load" else g[n:],
            static_forces=static,
            # a moving-load run does not integrate the vehicles: they keep their static state
            u_const=model.static_displacement() if n else np.zeros(0),
        )
    else:
        Mff, Mfr, Mrf, Mrr = M[:n, :n], M[:n, n:], M[n:, :n], M[n:, n:]
        Cff, Cfr, Crf, Crr = C[:n, :n], C[:n, n:], C[n:, :n], C[n:, n:]
        Kff, Kfr, Krf, Krr = K[:n, :n], K[:n, n:], K[n:, :n], K[n:, n:]
        Kinv = _spd_inverse(Kff + c1 * Cff + c0 * Mff)
        B = c0 * Mrf + c1 * Crf + Krf
        # the rail inputs couple to a few DOFs only (wheelsets, or the bodies of rail-following
        # wheelsets): restrict the products to those rows, and B (= the transposed coupling
        # blocks, M, C, K being symmetric) to those columns
        rows = unit._coupled
        if rows is None:
            rows = unit._coupled = np.flatnonzero(
                np.any(np.hstack([A[:n, n:] for A in unit._dense]) != 0.0, axis=1))
        S = tuple(-Kinv[:, rows] @ A[rows] for A in (Kfr, Cfr, Mfr))
        H = (-B[:, rows] @ S[0][rows] - Krr, -B[:, rows] @ S[1][rows] - Crr,
             -B[:, rows] @ S[2][rows] - Mrr)
        values = dict(Kinv=Kinv, Mff=Mff, Cff=Cff, Mrf=Mrf, Crf=Crf, B=B, S=S, H=H,
                      u_const=np.zeros(n),
                      g_f=g[:n], g_r=g[n:], static_forces=static)
    if len(unit._cache) >= _CONDENSED_CACHE:
        # a rough track can open many different sets of wheels: keep the memory bounded (a
        # 171-DOF articulated group holds ~1 MB per set), always keeping the all-closed set
        for k in [k for k in unit._cache if k[1]][: len(unit._cache) // 2]:
            del unit._cache[k]
    unit._cache[key] = values
    for name, value in values.items():
        setattr(unit, name, value)
    unit.open_mask = tuple(open_mask)


def unit_history(unit: UnitBlock, vm: np.ndarray, vc: np.ndarray, r0, rd0, ra0):
    """A unit's share of the linear step (eqs. 1-2 of the module docstring), before the rails
    move: h = K^-1 (g_f + M_ff m_f + C_ff c_f) + u_const, and its rail forces at the rails'
    offsets, p0 = P_h + H_r r0 + H_v r0' + H_a r0'' with P_h = g_r + M_rf m_f + C_rf c_f - B h.
    ``vm``, ``vc``: Newmark's history of all DOFs; ``r0``... of all inputs.  (h, p0)."""
    f, i = unit.dofs, unit.inputs
    h = unit.Kinv @ (unit.g_f + unit.Mff @ vm[f] + unit.Cff @ vc[f]) + unit.u_const
    Ph = unit.g_r + unit.Mrf @ vm[f] + unit.Crf @ vc[f] - unit.B @ h
    Hr, Hv, Ha = unit.H
    return h, Ph + Hr @ r0[i] + Hv @ rd0[i] + Ha @ ra0[i]
