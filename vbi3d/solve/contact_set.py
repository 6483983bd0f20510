"""The state of the one-sided wheel-rail contacts within a step, shared by the step loops on
point contacts (:mod:`vbi3d.solve.engine`) and on track structures
(:mod:`vbi3d.solve.track_loop`): which contacts open and close, and the failure of the
nonlinear contact law.
"""

from __future__ import annotations

import numpy as np

from vbi3d.solve.contact_law import contact_force, lifted_by_law
from vbi3d.solve.system import condense
from vbi3d.solve.wheels import separated

__all__ = ["update_contacts", "record_contacts", "law_failed", "law_failure"]


def update_contacts(unit, u1, ud1, r, rd, system) -> bool:
    """Open contacts in tension, close those that penetrate; True if the set changed."""
    model = unit.model
    full_u = np.concatenate([u1[unit.dofs], r[unit.inputs]])
    full_v = np.concatenate([ud1[unit.dofs], rd[unit.inputs]])
    open_now = set(unit.open_mask)
    new_open = set(open_now)
    by_law = separated(model)
    for j, c in enumerate(model.contacts):
        if not c.one_sided or j in by_law:
            continue
        gap = c.w @ full_u
        # the force the contact carries (or would carry) now; with contact damping a wheel
        # below the rail but leaving it fast pulls: it stays open (closing on gap < 0 alone
        # opened and closed it again and again, "contact set did not settle"); a wheel above
        # the rail pulls on the linear spring: it opens
        force_on_wheel = contact_force(gap, c.w @ full_v, c.k, c.c, c.hertz_G)
        if j in open_now:
            if gap < 0.0 and force_on_wheel > 0.0:
                new_open.discard(j)
        else:
            if force_on_wheel < 0.0:
                new_open.add(j)
    if new_open != open_now:
        condense(unit, system.newmark, system.analysis.interaction, tuple(sorted(new_open)))
        return True
    return False


def record_contacts(h, step: int, unit, u, ud, r, rd) -> None:
    """A unit's contacts at ``step`` into the history ``h``: each gap [m] (wheel - rail,
    negative in compression) and whether the wheel is lifted, condensed open or lifted by the
    law.  ``u``, ``ud`` the vehicles' state, ``r``, ``rd`` the rail inputs' motion."""
    model = unit.model
    full_u = np.concatenate([u[unit.dofs], r[unit.inputs]])
    full_v = np.concatenate([ud[unit.dofs], rd[unit.inputs]])
    by_law = separated(model)
    for j, c in enumerate(model.contacts):
        i = unit.inputs[model.contact_inputs[j]]
        gap = c.w @ full_u
        h.gap[step, i] = gap
        h.lifted[step, i] = j in unit.open_mask or (
            j in by_law and lifted_by_law(gap, c.w @ full_v, c.k, c.c, c.hertz_G))


def law_failure(system, step: int) -> str:
    """What a run whose contact law did not converge at ``step`` says."""
    return (f"wheel-rail contact law did not converge at step {step} "
            f"(t = {system.time[step]:.4f} s); reduce the time step")


def law_failed(h, system, step):
    """``h`` ended "failed" at ``step`` by the contact law (:func:`law_failure`)."""
    h.status, h.message = "failed", law_failure(system, step)
    return h
