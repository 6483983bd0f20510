"""Plots of results and studies (matplotlib, Agg backend: no screen needed).

Everything handed in is SI (m, rad, m/s2, N, m/s); plots show display units (mm, mrad, kN,
km/h), converted only for the axes (:data:`DISPLAY`).  Each ``plot_*`` function writes one
figure and returns its path, or ``None`` when the result lacks the data it needs (no vehicle
with a free DOF, no contact forces, ...).

>>> r = vbi3d.load("results.h5")                                       # doctest: +SKIP
>>> plot_result(r, "figs", fmt="svg")                                   # doctest: +SKIP
[PosixPath('figs/sections.svg'), PosixPath('figs/vehicles.svg'), ...]
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

__all__ = [
    "DISPLAY",
    "PLOT_KINDS",
    "display",
    "envelope_groups",
    "plot_contact",
    "plot_envelope",
    "plot_irregularity",
    "plot_irregularity_profile",
    "plot_modal",
    "plot_modes",
    "plot_result",
    "plot_sections",
    "plot_study",
    "plot_vehicles",
]

#: SI unit -> (factor, display unit): the only unit conversions, for labels and axes.
DISPLAY = {
    "m": (1e3, "mm"),
    "rad": (1e3, "mrad"),
    "N": (1e-3, "kN"),
    "m/s2": (1.0, "m/s²"),
    "rad/s2": (1.0, "rad/s²"),
    "m/s": (3.6, "km/h"),
    "km/h": (1.0, "km/h"),
    "s": (1.0, "s"),
    "1": (1.0, "–"),
    "": (1.0, ""),
}


def display(unit: str, magnitude: float | None = None) -> tuple[float, str]:
    """(factor, label) turning a value in the SI ``unit`` into display units; lengths of
    ``magnitude`` 10 m and more stay in metres (a radius of curvature)."""
    from vbi3d.post.verdict import in_metres

    return (1.0, "m") if in_metres(unit, magnitude) else DISPLAY.get(unit, (1.0, unit))


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path, dpi: int = 110) -> Path:
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _finish(fig, axes, xlabel: str, title: str) -> None:
    for ax in np.ravel(axes):
        ax.grid(True, lw=0.3)
    for ax in np.atleast_2d(axes)[-1]:
        ax.set_xlabel(xlabel)
    fig.suptitle(title, fontsize=10)
    _layout(fig)


def _layout(fig) -> None:
    """Fixed margins in inches (a tight layout costs a second draw of every figure)."""
    w, h = fig.get_size_inches()
    ncols = fig.axes[0].get_gridspec().ncols if fig.axes else 1
    fig.subplots_adjust(left=0.85 / w, right=1 - 0.2 / w, bottom=0.55 / h, top=1 - 0.45 / h,
                        hspace=0.3, wspace=0.9 / (w / ncols))


def _label(result) -> str:
    a = result.attrs
    src = str(a.get("scenario_source", ""))
    src = "" if src.startswith("<") else Path(src).name
    parts = [p for p in (src, a.get("interaction"), a.get("dimension")) if p]
    if a.get("status") and a.get("status") != "finished":
        parts.append(f"status {a['status']}")
    return ", ".join(str(p) for p in parts)


# -- mode shapes -----------------------------------------------------------------------------
def plot_modes(bridge, path: str | Path, *, n_modes: int = 6, line: str | None = None) -> Path:
    """Vertical, lateral and twist shapes of the first modes along a line of the deck."""
    plt = _pyplot()
    n = min(n_modes, bridge.n_modes)
    track = bridge.track(line=line)
    x0, x1 = track.line.x_start, track.line.x_end
    x = np.linspace(x0, x1, 801)
    s = track.shapes(x)
    # one column per quantity: a mode's vertical, lateral and twist parts differ by orders of
    # magnitude (and rx is in rad), so each has its own axis
    columns = (("z", "vertical z [m/(kg^½ m)]", "C0"), ("y", "lateral y [m/(kg^½ m)]", "C1"),
               ("rx", "twist rx [rad/(kg^½ m)]", "C2"))
    fig, axes = plt.subplots(n, 3, figsize=(11, 1.6 * n + 0.8), sharex=True, squeeze=False)
    for i in range(n):
        for ax, (q, label, color) in zip(axes[i], columns, strict=True):
            ax.plot(x, getattr(s, q)[i], color=color, lw=1.0)
            ax.axhline(0.0, color="0.7", lw=0.5)
            if i == 0:
                ax.set_title(label, fontsize=9)
        axes[i, 0].set_ylabel(f"mode {i + 1}\n{bridge.frequencies[i]:.3f} Hz\n{bridge.types[i]}",
                              fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("x [m]")
    fig.suptitle("Mass-normalised mode shapes along the deck")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# -- time histories --------------------------------------------------------------------------
_SECTION_PANELS = (
    ("uz", "m", "vertical deflection uz"),
    ("uy", "m", "lateral displacement uy"),
    ("rx", "rad", "twist rx"),
    ("az", "m/s2", "vertical acceleration az"),
    ("ay", "m/s2", "lateral acceleration ay"),
    ("arx", "rad/s2", "twist acceleration"),
)


def plot_sections(result, path: str | Path) -> Path | None:
    """Deck-axis displacements (uz, uy, rx) and accelerations of every output section vs time."""
    sections = result.data.get("bridge", {}).get("sections", {})
    if not sections:
        return None
    plt = _pyplot()
    t = result.time
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    for (key, unit, title), ax in zip(_SECTION_PANELS, axes.T.ravel(), strict=True):
        k, lab = display(unit)
        for name, s in sections.items():
            if key in s:
                ax.plot(t, k * np.asarray(s[key]), lw=0.8,
                        label=f"{name} (x = {float(s['x_m']):g} m)")
        ax.set_ylabel(f"{title} [{lab}]", fontsize=8)
    axes[0, 0].legend(fontsize=7, loc="best")
    _finish(fig, axes[-1], "time [s]", f"Deck sections (on the deck axis): {_label(result)}")
    return _save(fig, path)


def _body_dofs(result) -> dict:
    """``{dof: [(unit name, acceleration)]}`` for every car-body DOF (``body.z``, ...)."""
    from vbi3d.solve.result import car_bodies

    out: dict = {}
    for name, acc in car_bodies(result.data.get("vehicles", {})).items():
        for comp, a in acc.items():
            out.setdefault(f"body.{comp}", []).append((name, a))
    order = ("body.z", "body.y", "body.roll", "body.pitch", "body.yaw")
    return {d: out[d] for d in sorted(out, key=lambda d: (order.index(d) if d in order else 9, d))}


def plot_vehicles(result, path: str | Path) -> Path | None:
    """Car-body accelerations (every ``body.*`` DOF of every vehicle) vs time."""
    dofs = _body_dofs(result)
    if not dofs:
        return None
    plt = _pyplot()
    t = result.time
    fig, axes = plt.subplots(len(dofs), 1, figsize=(10, 2.0 * len(dofs) + 1.0), sharex=True,
                             squeeze=False)
    for ax, (dof, rows) in zip(axes[:, 0], dofs.items(), strict=True):
        unit = "rad/s2" if dof.split(".")[-1] in ("roll", "pitch", "yaw") else "m/s2"
        k, lab = display(unit)
        for name, a in rows:
            ax.plot(t, k * a, lw=0.7, label=name)
        ax.set_ylabel(f"{dof} acc. [{lab}]", fontsize=8)
    if sum(len(r) for r in dofs.values()) <= 3 * len(dofs) * 4:
        axes[0, 0].legend(fontsize=6, loc="best", ncol=2)
    _finish(fig, axes, "time [s]", f"Car-body accelerations: {_label(result)}")
    return _save(fig, path)


def plot_contact(result, path: str | Path, *, max_lines: int = 4) -> Path | None:
    """Wheel loads Q, wheel-load ratio Q/Q0 and lateral wheel forces Y (3D) vs time.

    With more than ``max_lines`` wheels each panel shows the band between the smallest and the
    largest value over all wheels at each step, and the governing wheel as a line: the one with
    the lowest Q/Q0 (the largest unloading) on the Q and Q/Q0 panels, the one with the largest
    |Y| on the Y panel, named in the legend (``train1/car05 axle2 left``)."""
    c = result.data.get("contact", {})
    q = np.asarray(c.get("vertical", np.zeros((0, 0))))
    if q.ndim != 2 or not q.size:
        return None
    plt = _pyplot()
    t = result.time
    static = np.asarray(c.get("static_vertical", np.zeros(q.shape[1])))
    lateral = c.get("lateral")
    panels = 2 + (lateral is not None and np.size(lateral) > 0)
    fig, axes = plt.subplots(panels, 1, figsize=(10, 2.4 * panels + 1.0), sharex=True)
    k, lab = display("N")
    names = [str(n) for n in c.get("wheel_names", [f"wheel {i + 1}" for i in range(q.shape[1])])]
    ok = static > 0
    ratio = q[:, ok] / static[ok] if ok.any() else None
    # the governing wheel: the lowest Q/Q0 (else the lowest Q)
    if ratio is not None:
        i_min, j_min = np.unravel_index(np.argmin(ratio), ratio.shape)
        gov = int(np.flatnonzero(ok)[j_min])
    else:
        i_min, gov = np.unravel_index(np.argmin(q), q.shape)
    _wheel_panel(axes[0], t, k * q, names, gov, max_lines)
    axes[0].set_ylabel(f"wheel load Q [{lab}]", fontsize=8)
    if ratio is not None:
        _wheel_panel(axes[1], t, ratio, [n for n, o in zip(names, ok, strict=True) if o],
                     j_min, max_lines, legend=False)
        axes[1].plot(t[i_min], ratio[i_min, j_min], "v", color="k", ms=5,
                     label=f"min Q/Q0 = {ratio[i_min, j_min]:.3f} at {t[i_min]:.3f} s")
        axes[1].legend(fontsize=7, loc="best")
    axes[1].set_ylabel("wheel-load ratio Q/Q0 [–]", fontsize=8)
    if panels == 3:
        y = np.asarray(lateral)
        lat = [str(n) for n in c.get("lateral_names", [f"wheel {i + 1}" for i in range(y.shape[1])])]
        _wheel_panel(axes[2], t, k * y, lat, int(np.argmax(np.abs(y).max(axis=0))), max_lines,
                     what="max |Y|")
        axes[2].set_ylabel(f"lateral force Y [{lab}]", fontsize=8)
    _finish(fig, axes[:, None], "time [s]", f"Wheel–rail contact forces: {_label(result)}")
    return _save(fig, path)


def _wheel_panel(ax, t, values, names, governing, max_lines, *, what="min Q/Q0",
                 legend=True) -> None:
    """Every wheel as a line (few wheels), or the min-max band over the wheels and the governing
    wheel's line."""
    if values.shape[1] <= max_lines:
        for j in range(values.shape[1]):
            ax.plot(t, values[:, j], lw=0.7, label=_short(names[j]))
    else:
        ax.fill_between(t, values.min(axis=1), values.max(axis=1), color="0.8", lw=0,
                        label=f"min-max of {values.shape[1]} wheels")
        ax.plot(t, values[:, governing], lw=0.8, color="C3",
                label=f"{_short(names[governing])} ({what})")
    if legend:
        ax.legend(fontsize=7, loc="best")


def _short(wheel: str) -> str:
    """``train1/car03/axle2.left.z`` -> ``train1/car03 axle2 left``."""
    m = re.match(r"(.*?)[./](axle\d+)(?:\.(left|right))?(?:\.[yz])?$", wheel)
    return " ".join(p for p in m.groups() if p) if m else wheel


def plot_modal(result, path: str | Path, *, max_modes: int = 12) -> Path | None:
    """Modal coordinates q_n(t) (mass-normalised, kg^½ m) of the lowest modes."""
    modal = result.data.get("bridge", {}).get("modal", {})
    q = np.asarray(modal.get("q", np.zeros((0, 0))))
    if q.ndim != 2 or not q.size:
        return None
    plt = _pyplot()
    t = result.time
    f = np.asarray(modal.get("frequencies_hz", np.full(q.shape[1], np.nan)))
    types = [str(x) for x in modal.get("types", ["?"] * q.shape[1])]
    n = min(max_modes, q.shape[1])
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for i in range(n):
        axes[0].plot(t, q[:, i], lw=0.7, label=f"{i + 1}: {f[i]:.2f} Hz {types[i]}")
    axes[0].set_ylabel("modal coordinate q [kg^½ m]", fontsize=8)
    axes[0].legend(fontsize=6, ncol=3, loc="best")
    peak = np.max(np.abs(q), axis=0)
    share = peak / peak.max() if peak.max() > 0 else peak
    order = np.argsort(share)[::-1][:n]
    for i in order:
        axes[1].plot(t, q[:, i] / (peak.max() or 1.0), lw=0.7, label=f"mode {i + 1}")
    axes[1].set_ylabel("q / max|q| [–]", fontsize=8)
    _finish(fig, axes, "time [s]", f"Modal coordinates of the bridge: {_label(result)}")
    return _save(fig, path)


def plot_irregularity(result, path: str | Path) -> Path | None:
    """The scenario's track irregularity over the extent the wheels ran (``vbi3d track``'s plot).

    Rebuilt from the scenario stored in the result; ``None`` if it has no ``[irregularity]`` or
    its kind is ``"none"``.
    """
    import json

    from vbi3d.config import Table
    from vbi3d.track.from_table import irregularity_from_table
    from vbi3d.track.sampling import sample

    text = result.attrs.get("scenario")
    if not text:
        return None
    data = json.loads(text)
    table = data.get("irregularity")
    if not table or str(table.get("kind", "")).lower() == "none":
        return None
    x = np.asarray(result.data.get("contact", {}).get("x", np.zeros((0, 0))))
    if not x.size:
        return None
    lo, hi = float(x.min()), float(x.max())
    irr = irregularity_from_table(Table(table, str(result.attrs.get("scenario_source", "")),
                                        "irregularity", schema="scenario"), lo, hi)
    return plot_irregularity_profile(irr, sample(irr), path, bridge=_deck_range(data))


def plot_irregularity_profile(irr, cols, path: str | Path, *, bridge=None) -> Path:
    """Four panels (elevation, alignment, cross level, gauge) of an irregularity ``irr`` sampled
    as ``cols`` (:func:`vbi3d.track.sampling.sample`), the rails beside their component;
    ``bridge`` (x0, x1) [m] draws the bridge ends.  ``vbi3d track``'s figure."""
    plt = _pyplot()
    x = cols[0]
    fig, axes = plt.subplots(4, 1, figsize=(9, 7.5), sharex=True)
    panels = (
        ("elevation", [(1, "elevation v")], [(5, "z left"), (6, "z right")]),
        ("alignment", [(2, "alignment a")], [(7, "y left"), (8, "y right")]),
        ("cross level", [(3, "cross level c")], []),
        ("gauge", [(4, "gauge g")], []),
    )
    for ax, (title, main, rails) in zip(axes, panels, strict=True):
        for i, lab in rails:
            ax.plot(x, 1e3 * cols[i], lw=0.5, alpha=0.6, label=lab)
        for i, lab in main:
            ax.plot(x, 1e3 * cols[i], lw=0.7, color="k", label=lab)
        if bridge is not None:
            for xb in bridge:
                ax.axvline(xb, color="0.5", ls="--", lw=0.8)
        ax.set_ylabel(f"{title} [mm]")
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("x along the track [m]" + ("  (dashed: bridge ends)" if bridge else ""))
    axes[0].set_title(irr.label, fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def _deck_range(data: dict):
    spans = data.get("bridge", {}).get("beam", {}).get("spans_m")
    if spans is None:
        return None
    spans = [spans] if isinstance(spans, int | float) else spans
    return (0.0, float(sum(spans)))


def bridge_of(result):
    """The result's modal bridge, rebuilt from the scenario it stores (``attrs["scenario"]``).

    Beam bridges are recomputed; imported modes are read again from their file (which must
    still be where the scenario says).  With ``dimension = "2d"`` only the modes that run
    used (the vertical ones) are kept, as in the run.
    """
    import json

    from vbi3d.config import InputError
    from vbi3d.scenario import Scenario

    text = result.attrs.get("scenario")
    if not text:
        raise InputError(getattr(result, "source", ""), "scenario",
                         "the result does not store its scenario (write it with vbi3d.run or "
                         "'vbi3d run')")
    sc = Scenario.from_dict(json.loads(text), source=str(result.attrs.get("scenario_source",
                                                                          "<result>")))
    q = result.data.get("bridge", {}).get("modal", {}).get("q")
    if q is not None and np.ndim(q) == 2 and q.shape[1] != sc.bridge.n_modes:
        raise InputError(str(result.attrs.get("scenario_source", "")), "bridge",
                         f"the rebuilt bridge has {sc.bridge.n_modes} modes, the result "
                         f"{q.shape[1]}: the scenario or its mode file changed since the run")
    return sc


#: ``vbi3d plot --what`` names -> plotting function of a Result; the first four are the default.
PLOT_KINDS = {
    "sections": plot_sections,
    "vehicles": plot_vehicles,
    "contact": plot_contact,
    "modal": plot_modal,
    "modes": lambda r, p: plot_modes(bridge_of(r).bridge, p),
    "track": plot_irregularity,
}
DEFAULT_KINDS = ("sections", "vehicles", "contact", "modal")


def plot_result(result, folder: str | Path, *, fmt: str = "png",
                what: tuple | list = DEFAULT_KINDS) -> list[Path]:
    """Write ``<folder>/<kind>.<fmt>`` for each kind in ``what`` the result has data for."""
    unknown = [w for w in what if w not in PLOT_KINDS]
    if unknown:
        raise ValueError(f"unknown plot {unknown[0]!r} (known: {', '.join(PLOT_KINDS)})")
    folder = Path(folder)
    out = []
    for kind in what:
        p = PLOT_KINDS[kind](result, folder / f"{kind}.{fmt}")
        if p is not None:
            out.append(Path(p))
    return out


# -- envelopes of a speed sweep --------------------------------------------------------------
#: Envelope groups, in display order: (name, title, test on (column, unit)).
ENVELOPE_GROUPS = (
    ("checks", "Check values (vbi3d check)", lambda c, u: c.startswith("check.")),
    ("car_body", "Car-body accelerations", lambda c, u: c.startswith("body.")),
    ("wheel_load", "Wheel loads and wheel lift", lambda c, u: "wheel" in c or "lift" in c),
    ("twist", "Deck twist", lambda c, u: u == "rad"),
    # lateral deck response apart from the vertical: an order of magnitude smaller, it would
    # sit flat on the vertical's axis
    ("lateral", "Deck lateral displacements and accelerations",
     lambda c, u: u in ("m", "m/s2") and re.search(r"_(uy|ay)_", c) is not None),
    ("acceleration", "Deck accelerations", lambda c, u: u in ("m/s2", "rad/s2")),
    ("deflection", "Deck deflections and DAF", lambda c, u: u == "m" or c.endswith("daf_1")),
)
_NOT_PLOTTED = ("speed_kmh", "seed", "n_seeds_1")
_QUANTITY = {"m": "displacement", "rad": "rotation", "m/s2": "acceleration",
             "rad/s2": "angular acceleration", "1": "ratio", "s": "time", "N": "force"}


def envelope_groups(env) -> dict:
    """``{group: [column, ...]}`` of every numeric envelope column with a unit."""
    groups: dict = {}
    for col in env.names:
        unit = env.units.get(col, "")
        if col in _NOT_PLOTTED or not unit or env[col].dtype.kind not in "fiu":
            continue
        base = col.rsplit(".", 1)[0] if col.endswith((".mean",)) or re.search(
            r"\.p[\d.]+$", col) else col
        for name, _title, test in ENVELOPE_GROUPS:
            if test(base, unit):
                groups.setdefault(name, []).append(col)
                break
        else:
            groups.setdefault("other", []).append(col)
    order = [g[0] for g in ENVELOPE_GROUPS][::-1] + ["other"]
    return {g: groups[g] for g in order if g in groups}


def plot_envelope(env, folder: str | Path, *, fmt: str = "png", title: str = "") -> list[Path]:
    """One figure per group (``envelope_<group>.<fmt>``), one panel per unit, vs speed [km/h].

    With a ``seed`` column every case is a dot and the line is the mean over the seeds.
    """
    plt = _pyplot()
    folder = Path(folder)
    speed = np.asarray(env["speed_kmh"], dtype=float)
    seeds = "seed" in env
    titles = {g[0]: g[1] for g in ENVELOPE_GROUPS} | {"other": "Other quantities"}
    out = []
    for group, cols in envelope_groups(env).items():
        by_unit: dict = {}  # (unit, display factor, label) -> columns
        for c in cols:
            unit = env.units[c]
            by_unit.setdefault((unit, *display(unit, column_magnitude(env, c))), []).append(c)
        fig, axes = plt.subplots(len(by_unit), 1, figsize=(9, 2.6 * len(by_unit) + 1.0),
                                 sharex=True, squeeze=False)
        for ax, ((unit, k, lab), names) in zip(axes[:, 0], by_unit.items(), strict=True):
            for c in names:
                y = k * np.asarray(env[c], dtype=float)
                v, mean = _by_speed(speed, y)
                (line,) = ax.plot(v, mean, "-" if seeds else ".-", lw=1.0, ms=4,
                                  label=_column_label(c, unit,
                                                      magnitude=column_magnitude(env, c)))
                if seeds:
                    ax.plot(speed, y, ".", ms=3, color=line.get_color(), alpha=0.5)
            _draw_limits(ax, env, speed, names, k)
            ax.set_ylabel(f"{_QUANTITY.get(unit, '')} [{lab}]" if lab else "", fontsize=8)
            ax.legend(fontsize=7, loc="best")
        _finish(fig, axes, "train speed [km/h]",
                f"{titles.get(group, group)} vs speed" + (f": {title}" if title else ""))
        out.append(_save(fig, folder / f"envelope_{group}.{fmt}"))
    return out


#: envelope columns checked as lower bounds (value >= limit)
LOWER_BOUND_COLUMNS = ("check.wheel_load_in_tension", "check.first_lateral_frequency",
                       "check.deck_horizontal_radius")


def envelope_limit(col: str, speed_kmh=None):
    """The limit [SI] an envelope column is checked against and its label, or None.

    Deck acceleration (EN 1990 A2.4.4.2.1, ballasted), car-body acceleration b_v (Table A2.9,
    very good), deck twist over 3 m (A2.4.4.2.2, by speed: an array over ``speed_kmh``),
    dQ/Q0, Y/Q (Nadal), Sperling, N_MV, wheel lift, wheel loads in tension, the lateral
    frequency and the horizontal rotation and radius (Table A2.8, single deck, by speed), from
    the defaults of ``vbi3d check``; the columns of
    :data:`LOWER_BOUND_COLUMNS` pass at or above their limit.
    """
    from vbi3d.post import checks as ck

    c = col.lower()
    if c.startswith("body.") and "max_abs_az" in c or c.startswith("check.car_body_vertical"):
        return ck.COMFORT_LEVELS["very good"], "b_v very good, EN 1990 Table A2.9"
    if c.endswith("max_abs_az_m_s2") or c.startswith("check.deck_vertical_acceleration"):
        return ck.DECK_ACCELERATION_LIMITS["ballasted"], "ballasted, EN 1990 A2.4.4.2.1"
    v = np.atleast_1d(np.asarray(speed_kmh if speed_kmh is not None else np.inf, float))
    if c.startswith("check.deck_twist"):
        return np.array([ck.twist_limit(x) for x in v]), "twist, EN 1990 A2.4.4.2.2"
    if c.startswith("check.deck_horizontal_"):  # (Table A2.8, a single deck)
        from vbi3d.post.deck import horizontal_limits

        j = 0 if "rotation" in c else 1
        return (np.array([horizontal_limits(x)[j] for x in v]),
                "single deck, EN 1990 Table A2.8")
    table = (("wheel_unloading", 0.6, "dQ/Q0 0.6"),
             ("check.derailment_quotient", ck.nadal_limit(), "Nadal Y/Q"),
             ("check.sperling", 3.0, "Sperling 3.0"), ("check.en_12299", 2.0, "N_MV 2.0"),
             ("max_wheel_lift", 0.0, "no wheel lift"), ("check.wheel_lift", 0.0, "no wheel lift"),
             ("check.wheel_load_in_tension", 0.0, "wheel load Q >= 0"),
             ("check.first_lateral_frequency", 1.2, "f_h0 >= 1.2 Hz, EN 1990 A2.4.4.2.4"))
    for key, value, label in table:
        if key in c:
            return value, label
    return None


def _draw_limits(ax, env, speed, names, k) -> None:
    """Limit lines of the panel's columns, each with the peak utilisation in its label."""
    seen = set()
    v = np.unique(speed)
    for c in names:
        lim = envelope_limit(c, speed)
        if lim is None:
            continue
        lim_c, label = lim
        y = np.asarray(env[c], dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = lim_c / y if c.startswith(LOWER_BOUND_COLUMNS) else np.abs(y) / lim_c
            use = np.nanmax(np.where(np.isnan(ratio), 0.0, ratio)) if np.isfinite(y).any() \
                else np.nan
        if label in seen:
            continue
        seen.add(label)
        kw = {"color": "#b00", "lw": 1.0, "ls": "--",
              "label": f"limit: {label} (peak use {100 * use:.0f} %)"}
        if np.ndim(lim_c):  # a limit by speed band: drawn on a fine grid of speeds
            dense = np.linspace(v.min(), v.max(), 1000)
            ax.plot(dense, k * envelope_limit(c, dense)[0], **kw)
        else:
            ax.axhline(k * lim_c, **kw)


def _by_speed(speed: np.ndarray, y: np.ndarray):
    """Sorted unique speeds and the mean of y (NaN ignored) at each."""
    v = np.unique(speed)
    mean = np.array([np.nanmean(y[speed == s]) if np.isfinite(y[speed == s]).any() else np.nan
                     for s in v])
    return v, mean


def column_magnitude(env, col: str) -> float | None:
    """The largest |value| of an envelope column (None when it has none): what
    :func:`~vbi3d.post.verdict.display` needs to keep a radius in metres."""
    y = np.abs(np.asarray(env[col], dtype=float))
    return float(np.nanmax(y)) if np.isfinite(y).any() else None


def _column_label(col: str, unit: str, *, with_unit: bool = True,
                  magnitude: float | None = None) -> str:
    """``x10m.max_down_uz_m`` -> ``x10m max_down_uz [mm]``: the name without its unit suffix."""
    k, lab = display(unit, magnitude)
    base = col
    for suffix in ("_rad_s2", "_m_s2", "_kmh", "_rad", "_N", "_m", "_s", "_1"):
        if suffix in base:
            head, _, tail = base.rpartition(suffix)
            if tail in ("", ".mean") or re.fullmatch(r"\.p[\d.]+", tail):
                base = head + tail
                break
    tail = f" [{lab}]" if with_unit and lab and lab != "–" else ""
    return base.replace(".", " ") + tail


def plot_study(folder: str | Path, out: str | Path | None = None, *, fmt: str = "png"
               ) -> list[Path]:
    """Envelope plots of a sweep folder (``STUDY/envelope.csv``) into ``out`` (default STUDY)."""
    from vbi3d.config import InputError
    from vbi3d.post.envelope import Envelope

    folder = Path(folder)
    env = Envelope.read_study(folder)
    if not len(env) or "speed_kmh" not in env:
        raise InputError(str(folder / "envelope.csv"), "speed_kmh",
                         "the envelope has no rows or no speed_kmh column")
    return plot_envelope(env, out or folder, fmt=fmt, title=folder.name)
