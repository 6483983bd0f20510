"""A :class:`~vbi3d.bridge.modal.ModalBridge` from a mode file: Python API and ``[bridge.modes]``.

Normalisation (what vbi3d assumes): the shapes in the file are **mass-normalised**
(phi^T M phi = 1 with M in kg, phi in m and rad), as FE programs write them with their "mass"
normalisation option.  Where a modal (generalised) mass m_j per mode is known (from the file, e.g.
UFF dataset 55, or from the scenario), the shapes are scaled to unit modal mass: phi / sqrt(m_j).
An optional check (:class:`MassCheck`) integrates int m (phi_x^2 + phi_y^2 + phi_z^2) + I_p
phi_rx^2 dx along one line (the deck axis) and compares it with 1.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from vbi3d.bridge.modal import AXIS, ModalBridge
from vbi3d.config import InputError, Table, check_name
from vbi3d.io.modes import ModeSet, axes_matrix, read_modes, reader_for
from vbi3d.io.sample import LineNodes, classify_line, line_modal_mass, sample_line

__all__ = [
    "MassCheck",
    "line_nodes_from_table",
    "modal_bridge_from_modes",
    "modal_bridge_from_table",
]

ACTIONS = ("error", "warn", "rescale")


@dataclass(frozen=True)
class MassCheck:
    """Check of the mass normalisation along one line of a beam-like deck.

    Attributes
    ----------
    mass : float
        Mass per length of the whole deck [kg/m].
    polar_mass : float
        Polar mass moment per length about the line [kg m^2/m].
    line : str
        The line to integrate along (normally ``"axis"``).
    tolerance : float
        Largest accepted |int ... dx - 1| [-].
    action : str
        ``"error"`` (raise), ``"warn"`` (warn and go on) or ``"rescale"`` (scale each mode by
        1/sqrt of its integral, i.e. normalise with the beam's mass).
    """

    mass: float
    polar_mass: float = 0.0
    line: str = AXIS
    tolerance: float = 0.1
    action: str = "error"

    def __post_init__(self):
        if self.action not in ACTIONS:
            raise ValueError(f"action {self.action!r} is not one of {', '.join(ACTIONS)}")


def modal_bridge_from_modes(
    modes: ModeSet,
    lines: dict[str, LineNodes],
    *,
    damping=0.0,
    mass_check: MassCheck | None = None,
) -> ModalBridge:
    """A ModalBridge with one :class:`~vbi3d.bridge.line.ModeLine` per entry of ``lines``.

    ``modes`` must have frequencies; modal masses, where given, are applied (unit modal mass).
    ``damping`` is as for :meth:`ModalBridge.from_frame`.  Raises ValueError/KeyError with a
    message naming the file.
    """
    src = modes.source or "the mode file"
    if modes.frequencies is None:
        raise ValueError(f"{src} has no frequencies: give them (frequencies_hz)")
    if not lines:
        raise ValueError("no line: give at least one track or the deck axis")
    modes = modes.unit_modal_mass()
    sampled = {}
    for name, spec in lines.items():
        try:
            sampled[name] = sample_line(modes, spec, with_ux=True)
        except (KeyError, ValueError) as exc:
            msg = exc.args[0] if exc.args else str(exc)
            raise type(exc)(f"line {name!r}: {msg}") from None
    types: tuple = ()
    if mass_check is not None:
        if mass_check.line not in sampled:
            raise KeyError(
                f"mass check on line {mass_check.line!r}, but the lines are {', '.join(sampled)}"
            )
        energy = line_modal_mass(sampled[mass_check.line], mass_check.mass, mass_check.polar_mass)
        total = energy["total"]
        bad = np.flatnonzero(~(np.abs(total - 1.0) <= mass_check.tolerance))
        if mass_check.action == "rescale":
            if np.any(~(total > 0)):
                raise ValueError(
                    f"{src}: modes {modes.numbers[total <= 0].tolist()} have no "
                    f"motion on line {mass_check.line!r}; cannot rescale"
                )
            scale = 1.0 / np.sqrt(total)
            sampled = {k: _scaled(v, scale) for k, v in sampled.items()}
        elif len(bad):
            listing = ", ".join(f"mode {modes.numbers[i]}: {total[i]:.4g}" for i in bad[:8])
            msg = (
                f"{src}: shapes do not look mass-normalised: int m phi^2 + I_p phi_rx^2 dx along "
                f"line {mass_check.line!r} should be 1 within {mass_check.tolerance}, got "
                f"{listing}. Give modal_masses_kg, check mass_kg_per_m, or set action = "
                f"'rescale' to normalise with the line's mass"
            )
            if mass_check.action == "error":
                raise ValueError(msg)
            warnings.warn(msg, stacklevel=2)
        types = classify_line(energy)
    mode_lines = {
        k: type(v)(v.x0, v.length, {q: c for q, c in v.coef.items() if q != "ux"})
        for k, v in sampled.items()
    }
    bridge = ModalBridge(
        frequencies=np.asarray(modes.frequencies, dtype=float),
        damping=np.zeros(modes.n_modes),
        lines=mode_lines,
        types=types,
        source=modes.source,
    )
    return bridge.with_damping(damping)


def _scaled(line, scale):
    return type(line)(
        line.x0, line.length, {q: c * scale[:, None, None] for q, c in line.coef.items()}
    )


# -- the scenario table ------------------------------------------------------------------------
def line_nodes_from_table(t: Table, *, nested: bool = True) -> LineNodes:
    """A :class:`LineNodes` from a table with one of ``nodes``, ``node_set``, ``polyline_m``."""
    nodes = t.any("nodes", None)
    node_set = t.str("node_set", None)
    poly = t.any("polyline_m", None)
    tol = t.float("tolerance_m", 0.01, positive=True)
    slopes = t.str("slopes", None, choices=("rotations", "spline", "pchip"))
    given = [
        k
        for k, v in (("nodes", nodes), ("node_set", node_set), ("polyline_m", poly))
        if v is not None
    ]
    if len(given) != 1:
        raise t.error(
            None,
            "give exactly one of nodes (node numbers), node_set (a set name) "
            "and polyline_m ([[x, y, z], ...] in m)"
            + (f"; got {', '.join(given)}" if given else ""),
        )
    if nodes is not None:
        if (
            not isinstance(nodes, list)
            or len(nodes) < 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in nodes)
        ):
            raise t.error("nodes", "expected an array of at least two node numbers (integers)")
        nodes = tuple(nodes)
    if poly is not None:
        ok = (
            isinstance(poly, list)
            and len(poly) >= 2
            and all(
                isinstance(p, list)
                and len(p) == 3
                and all(isinstance(c, int | float) and not isinstance(c, bool)
                        and np.isfinite(c) for c in p)
                for p in poly
            )
        )
        if not ok:
            raise t.error("polyline_m", "expected at least two points [x, y, z] in m (finite "
                                        "numbers)")
        poly = tuple(tuple(float(c) for c in p) for p in poly)
    twist = None
    if nested and "twist_from" in t:
        twist = line_nodes_from_table(t.table("twist_from"), nested=False)
    t.finish()
    return LineNodes(
        nodes=nodes,
        node_set=node_set,
        polyline=poly,
        tolerance=tol,
        twist_from=twist,
        slopes=slopes,
    )


def _per_mode(t: Table, key: str, n_file: int, n_sel: int, positive=True):
    vals = t.floats(key, None, positive=positive)
    if vals is not None and len(vals) not in (n_file, n_sel):
        expected = f"{n_sel}" if n_file == n_sel else f"{n_sel} (selected) or {n_file} (in file)"
        raise t.error(key, f"expected {expected} values, one per mode, got {len(vals)}")
    return vals


def modal_bridge_from_table(table: Table, *, damping=0.0) -> ModalBridge:
    """The ModalBridge described by a scenario's ``[bridge.modes]`` table.

    Every key is documented in ``docs/bridge_import.md``.  Errors are
    :class:`~vbi3d.config.InputError` naming the scenario file and key, and the mode file.
    """
    t = table
    path = t.path_("file")
    fmt = t.str("format", None)
    if not path.is_file():
        raise t.error("file", f"mode file not found: {path}")
    try:
        reader_for(path, fmt)
    except InputError as exc:
        raise t.error("format", str(exc)) from None
    scale = t.float("length_scale", 1.0, positive=True)
    units = _fe_units(t)
    axes = t.strs("axes", ["x", "y", "z"])
    try:
        axes_matrix(axes)
    except ValueError as exc:
        raise t.error(
            "axes", f"{exc} (vbi3d x, y, z as file axes, e.g. ['x', '-z', 'y'])"
        ) from None
    origin = t.floats("origin_m", [0.0, 0.0, 0.0], length=3)
    modes = read_modes(path, fmt)
    if units is not None:
        modes = modes.in_si_units(**units)
    modes = modes.transformed(length_scale=scale, origin=origin, axes=axes)
    n_file = modes.n_modes

    numbers = t.any("modes", None)
    if numbers is not None:
        if (
            not isinstance(numbers, list)
            or not numbers
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in numbers)
        ):
            raise t.error("modes", "expected an array of mode numbers (integers, from 1)")
    n_sel = n_file if numbers is None else len(numbers)
    freqs = _per_mode(t, "frequencies_hz", n_file, n_sel)
    masses = _per_mode(t, "modal_masses_kg", n_file, n_sel)
    if freqs is not None and len(freqs) == n_file:
        modes, freqs = modes.with_values(frequencies=freqs), None
    if masses is not None and len(masses) == n_file:
        modes, masses = modes.with_values(modal_masses=masses), None
    if numbers is not None:
        try:
            modes = modes.select(numbers)
        except KeyError as exc:
            raise t.error("modes", exc.args[0]) from None
    modes = modes.with_values(frequencies=freqs, modal_masses=masses)
    if modes.frequencies is None:
        raise t.error(
            "frequencies_hz",
            f"{path} holds no frequencies (expected field data 'frequencies_hz', UFF dataset 55 "
            "frequencies, or a '# frequencies_hz = ...' CSV line); list them here, one per mode "
            "[Hz]",
        )
    if np.any(modes.frequencies <= 0):
        raise t.error(
            "frequencies_hz",
            f"frequencies must be positive, got "
            f"{modes.frequencies.tolist()} (from {path} or this table)",
        )
    fmax = t.float("max_frequency_hz", None, positive=True)
    if fmax is not None:
        keep = np.flatnonzero(modes.frequencies <= fmax)
        if len(keep) == 0:
            raise t.error(
                "max_frequency_hz",
                f"no mode of {path} is at or below {fmax} Hz "
                f"(lowest {modes.frequencies.min():.4g} Hz)",
            )
        modes = modes.select(modes.numbers[keep])

    lines: dict[str, LineNodes] = {}
    tracks = t.table("tracks", {})
    for name in list(tracks.keys()):
        check_name(tracks.source, tracks.path, name, name, "line name")  # (a results group)
        lines[name] = line_nodes_from_table(tracks.table(name))
    tracks.finish()
    if "axis" in t:
        if AXIS in lines:
            raise t.error("axis", f"a track is named {AXIS!r} too; rename the track")
        lines[AXIS] = line_nodes_from_table(t.table("axis"))
    if not lines:
        raise t.error(
            None,
            "no line on the deck: give [bridge.modes.tracks.<name>] (nodes, "
            "node_set or polyline_m) and/or [bridge.modes.axis]",
        )

    check_table = t.data.get("mass_check")
    rescale = isinstance(check_table, dict) and check_table.get("action") == "rescale"
    if units is not None and not units["mass_normalised"] and modes.modal_masses is None \
            and not rescale:
        raise t.error("normalisation", f"shapes not normalised to unit modal mass need their "
                                       f"modal (generalised) masses: {path} has none; give "
                                       f"modal_masses_kg, or [bridge.modes.mass_check] with "
                                       f"action = 'rescale'")
    check = None
    if "mass_check" in t:
        c = t.table("mass_check")
        check = MassCheck(
            mass=c.float("mass_kg_per_m", positive=True),
            polar_mass=c.float("polar_mass_kgm2_per_m", 0.0, nonnegative=True),
            line=c.str("line", AXIS if AXIS in lines else next(iter(lines)), choices=tuple(lines)),
            tolerance=c.float("tolerance", 0.1, positive=True),
            action=c.str("action", "error", choices=ACTIONS),
        )
        c.finish()
    t.finish()

    try:
        return modal_bridge_from_modes(modes, lines, damping=damping, mass_check=check)
    except (KeyError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise
        msg = exc.args[0] if exc.args else str(exc)
        key = "mass_check" if "mass-normalised" in msg or "rescale" in msg else _line_key(msg)
        raise t.error(key, msg) from None


# units of FE models: length unit -> m, mass unit -> kg
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
MASS_UNITS = {"kg": 1.0, "t": 1e3}


def _fe_units(t: Table) -> dict | None:
    """``length_unit``, ``mass_unit`` and ``normalisation`` of ``[bridge.modes]``, as keyword
    arguments of :meth:`ModeSet.in_si_units`; None when none of the three is given (the file is
    SI and mass-normalised, ``length_scale`` aside)."""
    if not any(k in t for k in ("length_unit", "mass_unit", "normalisation")):
        return None
    length = t.str("length_unit", "m", choices=tuple(LENGTH_UNITS))
    mass = t.str("mass_unit", "kg", choices=tuple(MASS_UNITS))
    norm = t.str("normalisation", "mass", choices=("mass", "max"))
    if "length_scale" in t:
        raise t.error("length_scale", "give length_unit (the FE model's unit, which also "
                                      "converts mass-normalised shapes) or length_scale, not both")
    return {"length_m": LENGTH_UNITS[length], "mass_kg": MASS_UNITS[mass],
            "mass_normalised": norm == "mass"}


def _line_key(msg: str) -> str | None:
    if msg.startswith("line '"):
        name = msg.split("'")[1]
        return AXIS if name == AXIS else f"tracks.{name}"
    return None
