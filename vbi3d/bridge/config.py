"""The ``[bridge]`` table of a scenario file -> :class:`ModalBridge`.

Every key is documented in ``docs/scenario.md``.
"""

from __future__ import annotations

import numpy as np

from vbi3d.bridge.frame import FrameBridge
from vbi3d.bridge.modal import ModalBridge, rayleigh_damping
from vbi3d.bridge.section import DOF_NAMES, FIXED, FREE, Section, Spring, Support
from vbi3d.config import Table

__all__ = ["bridge_from_table", "frame_from_table", "section_from_table", "SECTION_KEYS"]

MAX_ELEMENTS = 5000
"""Most frame elements of a ``[bridge.beam]`` (30,000 DOFs: a dense eigen-solution of minutes)."""

SECTION_KEYS = {
    "E_Pa": "E",
    "G_Pa": "G",
    "A_m2": "A",
    "Iy_m4": "Iy",
    "Iz_m4": "Iz",
    "J_m4": "J",
    "mass_kg_per_m": "mass",
    "polar_mass_kgm2_per_m": "polar_mass",
}


def section_from_table(t: Table, base: Section | None = None) -> Section:
    """A Section from its TOML keys; keys missing from ``t`` are taken from ``base``."""
    values = {}
    for key, attr in SECTION_KEYS.items():
        default = getattr(base, attr) if base is not None else None
        v = t.float(key, default, positive=True) if base is not None else t.float(key, positive=True)
        values[attr] = v
    return Section(**values)


def _condition(t: Table, key: str):
    value = t.any(key, FREE)
    if isinstance(value, str):
        if value not in (FIXED, FREE):
            raise t.error(key, f'expected "fixed", "free" or a spring stiffness, got {value!r}')
        return value
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0 \
            or not np.isfinite(value):
        raise t.error(
            key,
            f'expected "fixed", "free" or a positive finite spring stiffness [N/m or N m/rad], '
            f"got {value!r}",
        )
    return Spring(float(value))


def frame_from_table(beam: Table) -> FrameBridge:
    """A FrameBridge from ``[bridge.beam]``."""
    spans = beam.floats("spans_m", positive=True)
    continuous = beam.bool("continuous", False)
    # the frame's eigen-solution is dense in its DOFs (6 per node): bounded before it is built
    n_el = beam.int("elements_per_span", 20, positive=True, maximum=MAX_ELEMENTS)
    if n_el * len(spans) > MAX_ELEMENTS:
        raise beam.error("elements_per_span", f"{n_el} elements on each of {len(spans)} spans "
                                              f"is {n_el * len(spans)}; at most {MAX_ELEMENTS}")
    lumped = beam.bool("lumped_mass", False)
    section = beam.table("section")
    base = section_from_table(section)
    section.finish()
    total = float(np.sum(spans))
    zones = []
    for z in beam.tables("zone", None):
        x0, x1 = z.float("x_from_m"), z.float("x_to_m")
        if not x1 > x0:
            raise z.error("x_to_m", f"must be greater than x_from_m = {x0}")
        if x1 <= 0.0 or x0 >= total:
            raise z.error("x_from_m", f"the zone {x0} to {x1} m is off the deck "
                                      f"(0 to {total:g} m)")
        zones.append((x0, x1, section_from_table(z, base)))
        z.finish()

    def section_at(x_mid):
        for x0, x1, s in zones:
            if x0 <= x_mid <= x1:
                return s
        return base

    supports = None
    support_tables = beam.tables("support", None)
    if support_tables:
        supports = []
        for s in support_tables:
            x = s.float("x_m", minimum=0.0, maximum=total)
            supports.append(Support(x, **{d: _condition(s, d) for d in DOF_NAMES}))
            s.finish()
    beam.finish()
    return FrameBridge.from_spans(
        spans,
        section_at if zones else base,
        continuous=continuous,
        elements_per_span=n_el,
        supports=supports,
        lumped_mass=lumped,
    )


def _damping(bridge: Table):
    """Damping spec: ``damping_ratio`` (one value or one per mode) or ``[bridge.rayleigh]``."""
    ray = bridge.table("rayleigh", None)
    if ray is not None:
        if "damping_ratio" in bridge:
            raise bridge.error("rayleigh", "give either damping_ratio or [bridge.rayleigh], not both")
        ratio = ray.float("damping_ratio", nonnegative=True)
        if "periods_s" in ray and "frequencies_hz" in ray:
            raise ray.error("periods_s", "give either periods_s or frequencies_hz, not both")
        if "periods_s" in ray:
            periods = ray.floats("periods_s", positive=True, length=2)
            f1, f2 = 1.0 / periods[0], 1.0 / periods[1]
        else:
            f1, f2 = ray.floats("frequencies_hz", positive=True, length=2)
        if not abs(f1 - f2) > 1e-9 * max(f1, f2):
            key = "periods_s" if "periods_s" in ray else "frequencies_hz"
            raise ray.error(key, f"the two frequencies must differ (got {f1:g} Hz twice): "
                                 "Rayleigh damping is fitted at two frequencies")
        _warn_damping(ray, "damping_ratio", [ratio])
        ray.finish()
        return lambda f: rayleigh_damping(f, f1, f2, ratio)
    value = bridge.any("damping_ratio", 0.0)
    if isinstance(value, list):
        ratios = bridge.floats("damping_ratio", nonnegative=True)
    else:
        ratios = bridge.float("damping_ratio", 0.0, nonnegative=True)
    _warn_damping(bridge, "damping_ratio", np.atleast_1d(ratios))
    return ratios


def _warn_damping(t: Table, key: str, ratios) -> None:
    # valid (an overdamped mode) but no bridge is: EN 1991-2 Table 6.6 gives 0.5-2 %
    if np.max(ratios, initial=0.0) >= 1.0:
        t.warn(key, f"a damping ratio of {np.max(ratios):g} is critical damping or more "
                    "(a ratio, not a percentage: 2 % is 0.02)")


def bridge_from_table(bridge: Table) -> ModalBridge:
    """The modal bridge of a scenario's ``[bridge]`` table."""
    source = bridge.str("source", "beam", choices=("beam", "modes"))
    damping = _damping(bridge)
    n_modes = bridge.int("n_modes", None, positive=True)
    f_max = bridge.float("max_frequency_hz", None, positive=True)
    types = bridge.strs("mode_types", None)
    if types is not None:
        allowed = ("vertical", "lateral", "torsional", "axial", "coupled", "unknown")
        for t in types:
            if t not in allowed:
                raise bridge.error("mode_types", f"{t!r} is not one of {', '.join(allowed)}")
    if source == "beam":
        if n_modes is not None and f_max is not None:
            raise bridge.error("n_modes", "give either n_modes or max_frequency_hz, not both")
        if n_modes is None and f_max is None:
            n_modes = 30
        frame = frame_from_table(bridge.table("beam"))
        try:
            result = ModalBridge.from_frame(
                frame, n_modes=n_modes, max_frequency=f_max, damping=damping
            )
        except ValueError as exc:
            raise bridge.error("damping_ratio", str(exc)) from None
        if result.n_modes == 0:
            raise bridge.error("max_frequency_hz", f"no mode at or below {f_max:g} Hz")
    else:
        from vbi3d.io.bridge import modal_bridge_from_table

        result = modal_bridge_from_table(bridge.table("modes"), damping=damping)
        if n_modes is not None:
            result = result.select(slice(0, n_modes))
        if f_max is not None:
            lowest = float(np.min(result.frequencies))
            result = result.select(np.asarray(result.frequencies) <= f_max)
            if result.n_modes == 0:
                raise bridge.error("max_frequency_hz", f"no mode at or below {f_max:g} Hz "
                                                       f"(the lowest is {lowest:g} Hz)")
    if types is not None:
        result = result.select(np.array([t in types for t in result.types], dtype=bool))
        if result.n_modes == 0:
            raise bridge.error("mode_types", f"no mode of type {', '.join(types)} was found")
    bridge.finish()
    return result
