"""The time-step loop: Newmark steps of vehicles and bridge modes, coupled at the wheels.

Each step n -> n+1 (notation of :mod:`vbi3d.solve.system`):

1. history terms of every bridge mode and vehicle unit, the rail-level mode shapes psi, psi',
   psi'' at the wheels' new positions (set-up work of the step, done once);
2. the wheel-rail compatibility loop (seeds 003 Fig. 5, 004 Fig. 7): from the modal coordinates
   q, the rail motion under each wheel (bridge + irregularity + hunting) -> the vehicles' rail
   forces through their condensed step matrices -> modal forces -> the bridge modes' Newmark
   step -> new q; repeated with Aitken relaxation until rail displacements and forces change by
   less than the tolerance (``coupling = "iterative"``), or solved in one go as the linear system
   it is (``coupling = "direct"``);
3. the vehicles' free DOFs from the converged rail motion; one-sided contacts are checked and,
   where a wheel lifts or lands, the step is done again with the new contact set.

A step that does not converge stops the run with its step, time and residual; the result keeps
every finished step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi3d.solve.contact_law import accept_law_change
from vbi3d.solve.contact_set import law_failed, record_contacts, update_contacts
from vbi3d.solve.divergence import mode_scales, stop_if_bad
from vbi3d.solve.kernel import error_estimate
from vbi3d.solve.shapes import rail_shapes
from vbi3d.solve.system import CoupledSystem, unit_history
from vbi3d.solve.wheels import (
    MAX_LAW_PASSES,
    Scratch,
    corrected_loads,
    law_pass,
    law_tolerance,
    static_corrections,
    unit_law,
    wheel_laws,
)

__all__ = ["integrate", "StepFailure", "RawHistory"]


class StepFailure(RuntimeError):
    """A step did not converge (carries the step, time and residual)."""

    def __init__(self, step: int, time: float, residual: float, message: str, history=None):
        self.step, self.time, self.residual = step, time, residual
        self.history = history
        super().__init__(message)


@dataclass
class RawHistory:
    """Arrays filled by the loop (n steps)."""

    q: np.ndarray  # (n, m) modal coordinates
    qd: np.ndarray
    qa: np.ndarray
    u: np.ndarray  # (n, d) vehicle free DOFs [m, rad]
    ua: np.ndarray  # (n, d) their accelerations
    P: np.ndarray  # (n, w) force of each vehicle rail input on the rail [N], vehicle frame
    iterations: np.ndarray  # (n,)
    lifted: np.ndarray  # (n, w) bool: the contact at this input is open
    gap: np.ndarray  # (n, w) wheel - rail relative displacement at contact inputs [m]
    rail: np.ndarray | None = None  # (n, w) rail displacement under each input [m] (tracks
    # with a track structure only), vehicle frame
    steps_done: int = 0
    status: str = "running"
    message: str = ""


def _initial_state(system: CoupledSystem):
    """Static equilibrium of every vehicle on its rails at t = 0 (bridge at rest)."""
    u = np.zeros(system.n_dofs)
    r0 = system.irr[0][0]
    for unit in system.units:
        model = unit.model
        n = model.n_dofs
        if n:
            K = model.K.toarray()
            rhs = model.gravity[:n] - K[:n, n:] @ r0[unit.inputs]
            u[unit.dofs] = np.linalg.solve(K[:n, :n], rhs)
    return u


def integrate(system: CoupledSystem, progress=None, *, compiled: bool = True) -> RawHistory:
    """Run the time loop: the compiled kernel (default) or the reference NumPy loop.

    Ctrl-C does not lose the finished steps: the history comes back with status
    ``"interrupted"`` and ``steps_done`` set.
    """
    from vbi3d.solve import kernel

    h = _start(system)
    try:
        if system.structure is not None:  # wheels on track structures: their own loop
            from vbi3d.solve.track_loop import integrate_track

            h.rail = np.zeros_like(h.P)
            integrate_track(system, h, progress, compiled=compiled)
        elif compiled and kernel.AVAILABLE:
            h.status, h.message = kernel.run_compiled(system, h, progress)
            if h.status == "failed":
                raise StepFailure(h.steps_done, float(system.time[min(h.steps_done,
                                  system.n_steps - 1)]), np.nan, h.message, h)
        else:
            _integrate_numpy(system, h, progress)
    except KeyboardInterrupt:
        done = h.steps_done
        h.status = "interrupted"
        h.message = (f"interrupted after {done} of {system.n_steps} steps "
                     f"(t = {system.time[done - 1]:.4f} s)")
    return h


def _start(system: CoupledSystem) -> RawHistory:
    """History arrays with step 0 filled: vehicles in static equilibrium, bridge at rest."""
    n, w, m, d = system.n_steps, system.n_inputs, system.bridge.n_modes, system.n_dofs
    h = RawHistory(
        q=np.zeros((n, m)), qd=np.zeros((n, m)), qa=np.zeros((n, m)),
        u=np.zeros((n, d)), ua=np.zeros((n, d)), P=np.zeros((n, w)),
        iterations=np.zeros(n, dtype=np.int32), lifted=np.zeros((n, w), dtype=bool),
        gap=np.zeros((n, w)),
    )
    r_irr = system.irr[0]
    u = _initial_state(system)
    point_contacts = system.analysis.interaction == "vbi" and system.structure is None
    for unit in system.units:
        unit._law_c0 = np.zeros(0)
        dP = 0.0
        if point_contacts and wheel_laws(unit.model) is not None:
            # the static state on the nonlinear contacts (Hertz compresses more than its
            # tangent at the static load)
            unit._law_c0, u[unit.dofs], dP = static_corrections(
                unit, u[unit.dofs], r_irr[0, unit.inputs], law_tolerance(system.analysis))
        full = np.concatenate([u[unit.dofs], r_irr[0, unit.inputs]])
        h.P[0, unit.inputs] = unit.model.rail_forces(full) + dP
        if point_contacts:  # the static state's gaps (the compression of each contact)
            for j, c in enumerate(unit.model.contacts):
                h.gap[0, unit.inputs[unit.model.contact_inputs[j]]] = c.w @ full
    h.u[0] = u
    h.steps_done = 1
    return h


def _integrate_numpy(system: CoupledSystem, h: RawHistory, progress=None) -> RawHistory:
    """The reference NumPy loop."""
    nm = system.newmark
    c0, c1, c2, c3, c4, c5 = nm.c
    a = system.analysis
    bridge = system.bridge
    n, w, m, d = system.n_steps, system.n_inputs, bridge.n_modes, system.n_dofs
    omega = bridge.omega
    two_zw = 2.0 * np.asarray(bridge.damping) * omega
    kb = omega**2 + c1 * two_zw + c0

    r_irr, rd_irr, ra_irr = system.irr
    vx = system.input_vx
    u = h.u[0].copy()
    ud = np.zeros(d)
    ua = np.zeros(d)
    q, qd, qa = np.zeros(m), np.zeros(m), np.zeros(m)
    contact_units = [unit for unit in system.units if unit.model.contacts and a.interaction == "vbi"]
    scales = mode_scales(bridge)
    # nonlinear contacts: the units with a law, their corrections (from the static state)
    law_units = [k for k, unit in enumerate(system.units)
                 if a.interaction == "vbi" and wheel_laws(unit.model) is not None]
    corr = {k: system.units[k]._law_c0.copy() for k in law_units}
    scratch = Scratch(max([wheel_laws(system.units[k].model).n_wheels for k in law_units],
                          default=1))
    law_tol = law_tolerance(a)

    for step in range(1, n):
        psi, dpsi, ddpsi = rail_shapes(system, system.x[step])
        bm, bc = nm.history(q, qd, qa)
        hist_b = bm + two_zw * bc
        # rail motion = R q + offsets (q: new modal coordinates)
        r0 = r_irr[step]
        rd0 = -psi @ bc + rd_irr[step]
        ra0 = -psi @ bm - 2.0 * vx * (dpsi @ bc) + ra_irr[step]
        R1 = c1 * psi + vx[:, None] * dpsi
        R2 = c0 * psi + (2.0 * c1) * vx[:, None] * dpsi + (vx**2)[:, None] * ddpsi
        vm, vc = nm.history(u, ud, ua)

        for _attempt in range(10):
            p0_lin = np.empty(w)
            hu_lin = {}
            for k, unit in enumerate(system.units):
                hu_lin[k], p0_lin[unit.inputs] = unit_history(unit, vm, vc, r0, rd0, ra0)
            laws = {k: unit_law(system.units[k], c1) for k in law_units}
            jacobians = {k: laws[k][3] for k in law_units}  # (the rails held)
            q_guess = q + nm.dt * qd + 0.5 * nm.dt**2 * qa
            dc_prev = 0.0  # the last pass's largest change of a correction / wheel load
            for _pass in range(MAX_LAW_PASSES):
                hu, p0 = corrected_loads(system, law_units, laws, corr, hu_lin, p0_lin)
                step_out = _coupled_step(system, a, nm, p0, hu, psi, R1, R2, r0, rd0, ra0,
                                         kb, hist_b, q_guess, step, h, scales)
                if isinstance(step_out, RawHistory):
                    return step_out
                q1, P, r_tot, rd_tot, u1, iterations = step_out
                ud1, ua1 = nm.update(u1, u, ud, ua)
                settled = law_pass(system, law_units, laws, jacobians, corr, u1, ud1, r_tot,
                                   rd_tot, law_tol, scratch)
                if settled is None:
                    return law_failed(h, system, step)
                if settled:
                    break
                if accept_law_change(scratch.res_pass, scratch.dc_pass, dc_prev, a.tolerance,
                                     law_tol):
                    # the changes kept with the rails held: the vehicles and the rail forces
                    # move by D dc and E dc, the bridge within the tolerance
                    u1, P = u1.copy(), P.copy()
                    for k, dc in scratch.changes.items():
                        _, D, E, *_ = laws[k]
                        u1[system.units[k].dofs] += D @ dc
                        P[system.units[k].inputs] += E @ dc
                    ud1, ua1 = nm.update(u1, u, ud, ua)
                    break
                dc_prev = scratch.dc_pass
                q_guess = q1
            else:
                return law_failed(h, system, step)

            changed = False
            for unit in contact_units:
                changed |= update_contacts(unit, u1, ud1, r_tot, rd_tot, system)
            if not changed:
                break
        else:
            h.status, h.message = "failed", (
                f"contact set did not settle at step {step} (t = {system.time[step]:.4f} s)"
            )
            return h

        qd1, qa1 = nm.update(q1, q, qd, qa)
        q, qd, qa, u, ud, ua = q1, qd1, qa1, u1, ud1, ua1
        h.q[step], h.qd[step], h.qa[step] = q, qd, qa
        h.u[step], h.ua[step] = u, ua
        h.P[step] = P
        h.iterations[step] = iterations
        for unit in contact_units:
            record_contacts(h, step, unit, u, ud, r_tot, rd_tot)
        h.steps_done = step + 1
        if (step % 100 == 0 or step == n - 1) and stop_if_bad(system, h, max(1, step - 99),
                                                              step + 1, scales):
            return h  # NaN or exploded: stopped at the first bad step
        if progress is not None:
            progress(step)
    h.status = "finished"
    return h


def _coupled_step(system, a, nm, p0, hu, psi, R1, R2, r0, rd0, ra0, kb, hist_b, q_guess,
                  step, h, scales):
    """The wheel-rail compatibility of one step for the vehicles' loads p0 (rail forces at
    q = 0) and histories hu: (q1, P, r, r', u1, iterations), or the history when the state
    diverged before the iteration failed."""
    w, m, d = system.n_inputs, system.bridge.n_modes, system.n_dofs

    def rail_forces(qn):
        # (P and the rail displacement under every input, bridge and irregularity)
        r, rd, ra = psi @ qn, R1 @ qn, R2 @ qn
        P = p0.copy()
        for unit in system.units:
            i = unit.inputs
            Hr, Hv, Ha = unit.H
            P[i] += Hr @ r[i] + Hv @ rd[i] + Ha @ ra[i]
        return P, r + r0

    if a.coupling == "direct":
        G = np.zeros((w, m))
        for unit in system.units:
            i = unit.inputs
            Hr, Hv, Ha = unit.H
            G[i] = Hr @ psi[i] + Hv @ R1[i] + Ha @ R2[i]
        A = np.diag(kb) - psi.T @ G
        q1 = np.linalg.solve(A, psi.T @ p0 + hist_b)
        P, rb = rail_forces(q1)
        iterations = 1
    else:
        try:
            q1, P, rb, iterations = _iterate(rail_forces, psi, kb, hist_b, q_guess, a, step,
                                             system.time[step])
        except StepFailure as exc:
            if stop_if_bad(system, h, max(1, step - 100), step, scales):
                return h  # the state diverged first: say so
            exc.history = h
            raise
    rd_tot = R1 @ q1 + rd0
    ra_tot = R2 @ q1 + ra0
    u1 = np.empty(d)
    for k, unit in enumerate(system.units):
        i = unit.inputs
        Sr, Sv, Sa = unit.S
        u1[unit.dofs] = hu[k] + Sr @ rb[i] + Sv @ rd_tot[i] + Sa @ ra_tot[i]
    return q1, P, rb, rd_tot, u1, iterations



def _iterate(rail_forces, psi, kb, hist_b, q_guess, analysis, step, time):
    """Fixed-point iteration on the modal coordinates with Aitken relaxation, stopped when the
    estimated error of the rail forces and displacements is within the tolerance
    (:func:`~vbi3d.solve.kernel.error_estimate`, docs/theory.md sec. 6)."""
    tol = analysis.tolerance
    q1 = q_guess
    omega_r = 1.0
    res_prev = None
    P_prev = r_prev = None
    error = np.inf
    change_prev, theta_prev = 0.0, np.inf
    r_scale = 1e-9
    for it in range(1, analysis.max_iterations + 1):
        P, r = rail_forces(q1)
        if it == 1:  # (the scale of r's changes: the first iterate's largest |r|)
            r_scale = max(np.max(np.abs(r), initial=0.0), 1e-9)
        q_new = (psi.T @ P + hist_b) / kb
        res = q_new - q1
        if P_prev is not None:
            change = max(np.max(np.abs(P - P_prev)) / max(np.max(np.abs(P)), 1.0),
                         np.max(np.abs(r - r_prev)) / r_scale)
            theta = change / change_prev if change_prev > 0.0 else np.inf
            error = error_estimate(change, max(theta, theta_prev))
            change_prev, theta_prev = change, theta
            if error <= tol:
                return q1, P, r, it
        if res_prev is not None:
            dres = res - res_prev
            denom = dres @ dres
            if denom > 0:
                omega_r = -omega_r * (res_prev @ dres) / denom
        res_prev = res
        P_prev, r_prev = P, r
        q1 = q1 + omega_r * res
    raise StepFailure(
        step, time, float(error),
        f"wheel-rail iteration did not converge at step {step} (t = {time:.5f} s): relative "
        f"error {error:.2e} > tolerance {tol:.1e} after {analysis.max_iterations} "
        "iterations; reduce the time step or use coupling = \"direct\"",
    )
