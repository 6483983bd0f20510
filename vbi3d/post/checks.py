"""Code checks on a :class:`~vbi3d.solve.result.Result`: deck, passenger comfort, running safety.

Each check returns one :class:`CheckRow` (name, value, limit, unit, margin = limit - value,
pass) for the governing location, or ``None`` when the result lacks the data it needs;
:func:`check_result` runs every check the data allow and returns a :class:`CheckTable`.
Every check is of the form ``value <= limit``.  Values and limits are SI (m, m/s^2, N, -).

Limits, formulas and sources: ``docs/checks.md`` and ``shared/reference/standards.md``.
Values tagged [K] there (most limits here: EN 1990 A2.4.4, Nadal, Prud'homme, dQ/Q0 = 0.6,
Sperling and EN 12299 scales) were **not** re-checked against the primary text.

>>> table = check_result(vbi3d.load("run.h5"), track_type="ballasted")   # doctest: +SKIP
>>> print(table.format()); table.passed                                  # doctest: +SKIP
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from vbi3d.post import comfort as _comfort
from vbi3d.solve.result import car_bodies

__all__ = [
    "COMFORT_LEVELS",
    "DECK_ACCELERATION_LIMITS",
    "CheckRow",
    "CheckTable",
    "car_body_acceleration",
    "check_result",
    "deck_acceleration",
    "deck_acceleration_fmax",
    "deck_twist",
    "derailment_quotient",
    "lateral_axle_force",
    "lowpass",
    "lowpass_sos",
    "mean_comfort",
    "nadal_limit",
    "sperling_index",
    "twist_limit",
    "wheel_lift",
    "wheel_unloading",
]

#: EN 1990 A2.4.4.2.1 peak deck acceleration [m/s^2] (recommended values) [K]
DECK_ACCELERATION_LIMITS = {"ballasted": 3.5, "direct": 5.0}
#: EN 1990 A2.4.4.3 Table A2.9 max vertical car-body acceleration b_v [m/s^2] [K]
COMFORT_LEVELS = {"very good": 1.0, "good": 1.3, "acceptable": 2.0}
#: EN 1990 A2.4.4.2.2 deck twist over 3 m [m] by speed: (upper speed [km/h], limit) [K]
TWIST_LIMITS = ((120.0, 4.5e-3), (200.0, 3.0e-3), (math.inf, 1.5e-3))


@dataclass(frozen=True)
class CheckRow:
    """One check: ``value <= limit`` passes.

    Attributes
    ----------
    name : str
    value : float
        Governing value [unit].
    limit : float
        [unit].
    unit : str
        SI unit of value, limit and margin ("1" for ratios).
    margin : float
        limit - value [unit]; negative when the check fails.
    passed : bool
    where : str
        Governing section, vehicle, wheel or axle, and the time [s].
    source : str
        Clause of the limit, with [K] where not checked against the primary text.
    note : str
        Assumptions or data limits that matter for reading the value.
    """

    name: str
    value: float
    limit: float
    unit: str
    margin: float
    passed: bool
    where: str = ""
    source: str = ""
    note: str = ""

    @property
    def utilisation(self) -> float:
        """value / limit [-] (inf for a zero limit and a positive value)."""
        if self.limit == 0:
            return 0.0 if self.value <= 0 else math.inf
        return self.value / self.limit

    def to_dict(self) -> dict:
        return asdict(self)


def _row(name, value, limit, unit, *, where="", source="", note="") -> CheckRow:
    value, limit = float(value), float(limit)
    return CheckRow(name, value, limit, unit, limit - value, bool(value <= limit), where,
                    source, note)


@dataclass
class CheckTable:
    """Rows of checks plus the checks skipped for lack of data (name, reason)."""

    rows: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    run_finished: bool = True

    @property
    def passed(self) -> bool:
        """True when the run finished and every row passes."""
        return self.run_finished and all(r.passed for r in self.rows)

    def to_dict(self) -> dict:
        return {"passed": self.passed, "run_finished": self.run_finished,
                "checks": [r.to_dict() for r in self.rows],
                "skipped": [{"name": n, "reason": w} for n, w in self.skipped],
                "notes": list(self.notes)}

    def format(self) -> str:
        """Plain-text table in display units (mm, kN); SI stays in :meth:`to_dict`."""
        head = f"{'check':<36} {'value':>10} {'limit':>10} {'unit':<8} {'margin':>10} {'use':>6}  result  where"
        lines = [head, "-" * len(head)]
        for r in self.rows:
            k, unit = _DISPLAY.get(r.unit, (1.0, r.unit))
            lines.append(
                f"{r.name:<36} {k * r.value:10.4g} {k * r.limit:10.4g} {unit:<8} "
                f"{k * r.margin:10.4g} {_pct(r.utilisation):>6}  {'pass' if r.passed else 'FAIL':<6}  "
                f"{r.where}"
            )
        for r in self.rows:
            if r.note:
                lines.append(f"  note [{r.name}]: {r.note}")
        for name, why in self.skipped:
            lines.append(f"  skipped [{name}]: {why}")
        lines += [f"  note: {n}" for n in self.notes]
        lines.append(("ALL PASS" if self.passed else "FAIL") +
                     f" ({sum(r.passed for r in self.rows)}/{len(self.rows)} checks pass)")
        return "\n".join(lines)


_DISPLAY = {"m": (1e3, "mm"), "N": (1e-3, "kN")}


def _pct(u: float) -> str:
    return "inf" if not math.isfinite(u) else f"{100 * u:.0f}%"


# -- helpers ----------------------------------------------------------------------------------
def _fs(result) -> float:
    dt = result.attrs.get("dt_s")
    if dt:
        return 1.0 / float(dt)
    t = np.asarray(result.time)
    return 1.0 / float(np.median(np.diff(t)))


def _speed_kmh(result) -> float | None:
    """Highest train speed of the run's scenario [km/h], or None when the file does not say."""
    sc = result.attrs.get("scenario")
    if not sc:
        return None
    try:
        data = json.loads(sc) if isinstance(sc, str) else sc
        speeds = [float(t["speed_kmh"]) for t in data.get("train", []) if "speed_kmh" in t]
    except (ValueError, TypeError, AttributeError, KeyError):
        return None
    return max(speeds) if speeds else None


def _contact(result) -> dict:
    return result.data.get("contact", {}) or {}


def _t(result, k: int) -> str:
    return f"t = {float(result.time[k]):.3f} s"


# -- filter -----------------------------------------------------------------------------------
def lowpass_sos(fs: float, f_cut: float, *, order: int = 4, zero_phase: bool = True) -> np.ndarray:
    """Digital Butterworth low-pass (analog prototype, bilinear transform, pre-warped).

    The digital filter has |H(f)|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi f_c/fs))^(2 order)).
    Without ``zero_phase``, f_c = f_cut: one pass is -3 dB at f_cut.  With ``zero_phase`` the
    filter is meant for forward-backward use (:func:`lowpass`, gain |H|^2) and f_c is raised to
    tan(pi f_c/fs) = tan(pi f_cut/fs) / (sqrt 2 - 1)^(1/(2 order)), so that both passes together
    are -3 dB (|H|^2 = 1/sqrt 2) at f_cut.
    """
    from scipy.signal import butter

    if not 0 < f_cut < 0.5 * fs:
        raise ValueError(f"low-pass cut-off {f_cut:.4g} Hz must lie between 0 and "
                         f"fs/2 = {fs / 2:.4g} Hz")
    fc = f_cut
    if zero_phase:
        r = (math.sqrt(2.0) - 1.0) ** (1.0 / (2 * order))
        fc = fs / math.pi * math.atan(math.tan(math.pi * f_cut / fs) / r)
    return butter(order, fc, btype="low", output="sos", fs=fs)


def lowpass(signal, fs: float, f_cut: float, *, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass: -3 dB at f_cut, no phase shift (peaks stay in place)."""
    from scipy.signal import sosfiltfilt

    x = np.asarray(signal, dtype=float)
    sos = lowpass_sos(fs, f_cut, order=order, zero_phase=True)
    if x.size <= 3 * (2 * sos.shape[0] + 1):
        return x.copy()
    return sosfiltfilt(sos, x)


# -- deck -------------------------------------------------------------------------------------
def deck_acceleration_fmax(frequencies_hz, types=None) -> tuple[float, str]:
    """EN 1990 A2.4.4.2.1 frequency range: max(30 Hz, 1.5 f1, f3) [Hz] and how it was found.

    f1 and f3 are the 1st and 3rd vertical (bending) modes when the mode types say which are
    vertical, else the 1st and 3rd modes ([K]: the clause's "third mode" read as the third
    vertical mode).
    """
    f = np.asarray(frequencies_hz, dtype=float)
    if types is not None and len(types) == f.size:
        vert = np.array([str(t) == "vertical" for t in types], dtype=bool)
        if vert.any():
            f = f[vert]
    f = np.sort(f)
    parts = [30.0]
    how = "30 Hz"
    if f.size:
        parts.append(1.5 * f[0])
    if f.size >= 3:
        parts.append(f[2])
    fmax = max(parts)
    if f.size and fmax == 1.5 * f[0] and fmax > 30.0:
        how = f"1.5 f1 = 1.5 x {f[0]:.3g} Hz"
    elif f.size >= 3 and fmax == f[2] and fmax > 30.0:
        how = f"f3 = {f[2]:.3g} Hz"
    return float(fmax), how


def deck_acceleration(result, *, track_type: str = "ballasted", limit: float | None = None,
                      order: int = 4) -> CheckRow | None:
    """Peak vertical deck acceleration, low-passed to the EN 1990 A2 range, vs 3.5 / 5 m/s^2.

    Every output section's ``az`` is filtered with a zero-phase Butterworth low-pass (-3 dB at
    f_max = max(30 Hz, 1.5 f1, f3)); when f_max is at or above the Nyquist frequency the signal
    is used as is.  The governing section is the one with the largest filtered peak.
    """
    if track_type not in DECK_ACCELERATION_LIMITS:
        raise ValueError(f"track_type must be one of {', '.join(DECK_ACCELERATION_LIMITS)}, "
                         f"got {track_type!r}")
    secs = result.data.get("bridge", {}).get("sections", {})
    secs = {k: s for k, s in secs.items() if "az" in s and np.size(s["az"])}
    if not secs:
        return None
    modal = result.data.get("bridge", {}).get("modal", {})
    freqs = np.asarray(modal.get("frequencies_hz", []), dtype=float)
    fmax, how = deck_acceleration_fmax(freqs, modal.get("types"))
    fs = _fs(result)
    notes = []
    filtered = fmax < 0.49 * fs
    if not filtered:
        notes.append(f"f_max {fmax:.3g} Hz >= what the time step resolves (fs/2 = {fs / 2:.3g} "
                     "Hz): not filtered")
    if freqs.size and freqs.max() < fmax:
        notes.append(f"modes computed up to {freqs.max():.3g} Hz only; EN 1990 A2 asks for all "
                     f"modes up to {fmax:.3g} Hz")
    best = (-1.0, "", 0)
    for name, s in secs.items():
        az = np.asarray(s["az"], dtype=float)
        a = lowpass(az, fs, fmax, order=order) if filtered else az
        k = int(np.argmax(np.abs(a)))
        if abs(a[k]) > best[0]:
            best = (float(abs(a[k])), name, k)
    lim = DECK_ACCELERATION_LIMITS[track_type] if limit is None else limit
    return _row("deck vertical acceleration", best[0], lim, "m/s2",
                where=f"section {best[1]}, {_t(result, best[2])}",
                source=f"EN 1990 A2.4.4.2.1, {track_type} track [K]; filter -3 dB at {fmax:.3g} "
                       f"Hz ({how})",
                note="; ".join(notes))


def twist_limit(speed_kmh: float) -> float:
    """EN 1990 A2.4.4.2.2 deck twist limit over 3 m [m] for a line speed [km/h] [K]."""
    for v, t in TWIST_LIMITS:
        if speed_kmh <= v:
            return t
    return TWIST_LIMITS[-1][1]


def deck_twist(result, *, speed_kmh: float | None = None, gauge: float = 1.435,
               base: float = 3.0, limit: float | None = None) -> CheckRow | None:
    """Deck twist over a 3 m base from the section rotations rx, vs EN 1990 A2.4.4.2.2.

    For each pair of neighbouring output sections (x_i < x_j) the twist over the base is
    t = gauge |rx_j - rx_i| base / (x_j - x_i): exact for sections 3 m apart, the mean over the
    pair otherwise (so place sections 3 m apart where twist governs, e.g. near the supports).
    ``gauge`` is the rail distance used to turn a rotation into a cross-level [m]
    (1.435 m [K]).  Needs at least two sections.
    """
    secs = result.data.get("bridge", {}).get("sections", {})
    pts = sorted((float(s["x_m"]), name, np.asarray(s["rx"], float))
                 for name, s in secs.items() if "rx" in s and "x_m" in s)
    if len(pts) < 2:
        return None
    note = ""
    if limit is None:
        v = _speed_kmh(result) if speed_kmh is None else speed_kmh
        if v is None:
            v, note = math.inf, "train speed unknown: the strictest limit (V > 200 km/h) is used"
        limit = twist_limit(v)
        vtxt = f"V = {v:g} km/h" if math.isfinite(v) else "V unknown"
        source = f"EN 1990 A2.4.4.2.2, {vtxt} [K]"
    else:
        source = "user limit"
    best = (-1.0, "", 0)
    for (x0, n0, r0), (x1, n1, r1) in zip(pts[:-1], pts[1:], strict=True):
        if x1 - x0 <= 1e-9:
            continue
        t = gauge * np.abs(r1 - r0) * base / (x1 - x0)
        k = int(np.argmax(t))
        if t[k] > best[0]:
            best = (float(t[k]), f"sections {n0}-{n1} ({x1 - x0:g} m apart)", k)
    if best[0] < 0:
        return None
    return _row("deck twist over 3 m", best[0], limit, "m",
                where=f"{best[1]}, {_t(result, best[2])}", source=source,
                note=(note + "; " if note else "") + f"gauge {gauge:g} m [K]")


# -- passenger comfort ------------------------------------------------------------------------
def _bodies(result, comp: str) -> list[tuple[str, np.ndarray]]:
    """(vehicle/body.comp, acceleration) of every car body (single cars and articulated groups,
    see :func:`vbi3d.solve.result.car_bodies`)."""
    return [(f"{name}.{comp}", acc[comp]) for name, acc in car_bodies(result.vehicles).items()
            if comp in acc]


def car_body_acceleration(result, *, level: str = "very good",
                          limit: float | None = None) -> CheckRow | None:
    """Peak vertical car-body acceleration vs EN 1990 A2.4.4.3 Table A2.9 b_v [K].

    Uses the car-body centre DOFs ("body.z"); accelerations over the bogies (pitch) are not
    in the result and may be larger.
    """
    if level not in COMFORT_LEVELS:
        raise ValueError(f"comfort level must be one of {', '.join(COMFORT_LEVELS)}, got {level!r}")
    bodies = _bodies(result, "z")
    if not bodies:
        return None
    best = max(((float(np.max(np.abs(a), initial=0.0)), n, int(np.argmax(np.abs(a))))
                for n, a in bodies if a.size), default=None)
    if best is None:
        return None
    lim = COMFORT_LEVELS[level] if limit is None else limit
    return _row("car-body vertical acceleration", best[0], lim, "m/s2",
                where=f"{best[1]}, {_t(result, best[2])}",
                source=f"EN 1990 A2.4.4.3 Table A2.9, '{level}' [K]",
                note="car-body centre; unfiltered")


def sperling_index(result, direction: str = "vertical", *, limit: float = 3.0,
                   method: str = "spectrum") -> CheckRow | None:
    """Largest Sperling W_z over the car bodies ("body.z" vertical, "body.y" lateral).

    Default limit 3.0 = 'acceptable' of GB 5599-85 [K] (2.5 'excellent').
    """
    bodies = _bodies(result, "z" if direction == "vertical" else "y")
    fs = _fs(result)
    vals = [(_comfort.sperling(a, fs, direction, method=method), n) for n, a in bodies
            if a.size >= 4]
    if not vals:
        return None
    w, name = max(vals)
    return _row(f"Sperling W_z {direction}", w, limit, "1", where=name,
                source="Sperling (standards.md 6.1) [K]; limit GB 5599-85 'acceptable' [K]",
                note=f"{method} method over the whole record "
                     f"({len(result.time) / fs:.3g} s)")


def mean_comfort(result, *, limit: float = 2.0) -> CheckRow | None:
    """EN 12299 N_MV from car-body floor accelerations (x, y, z) where the record allows.

    Needs at least "body.z" or "body.y" and one full 5 s block.  A car body without a
    longitudinal DOF contributes a_xp95 = 0.  Default limit 2.0 = upper bound of
    'comfortable' [K].
    """
    fs = _fs(result)
    vals = []
    for unit, acc in car_bodies(result.vehicles).items():
        sig = {c: acc[c] for c in "xyz" if c in acc}
        if "y" not in sig and "z" not in sig:
            continue
        try:
            m = _comfort.mean_comfort(fs, ax=sig.get("x"), ay=sig.get("y"), az=sig.get("z"))
        except ValueError:
            continue
        vals.append((m.n_mv, unit, m))
    if not vals:
        return None
    n, unit, m = max(vals, key=lambda t: t[0])
    notes = [f"{m.blocks} block(s) of 5 s (EN 12299: 60, i.e. 5 min)"]
    if "x" not in m.components:
        notes.append("no longitudinal car-body DOF: a_x taken as 0")
    notes.append("car-body centre, not measured floor points")
    return _row("EN 12299 mean comfort N_MV", n, limit, "1", where=f"{unit} ({m.rating})",
                source="EN 12299 standard method, Wd/Wb (standards.md 6.2-6.3) [K]",
                note="; ".join(notes))


# -- running safety ---------------------------------------------------------------------------
def nadal_limit(flange_angle_deg: float = 70.0, friction: float = 0.36) -> float:
    """Nadal (Y/Q)_lim = (tan g - mu) / (1 + mu tan g) [-] (standards.md 5.1 [K])."""
    tg = math.tan(math.radians(flange_angle_deg))
    return (tg - friction) / (1.0 + friction * tg)


def _wheels(result):
    """Vertical Q (n, w), static Q0 (w,), names, and lateral Y (n, w) in the same order or None."""
    c = _contact(result)
    if "vertical" not in c or not np.size(c["vertical"]):
        return None
    q = np.asarray(c["vertical"], float)
    q0 = np.asarray(c.get("static_vertical", np.full(q.shape[1], np.nan)), float)
    names = [str(n) for n in c.get("wheel_names", [f"wheel{i + 1}" for i in range(q.shape[1])])]
    y = None
    if "lateral" in c and np.size(c["lateral"]) and "lateral_names" in c:
        lat = np.asarray(c["lateral"], float)
        index = {str(n): i for i, n in enumerate(c["lateral_names"])}
        cols = [index.get(n[:-2] + ".y") if n.endswith(".z") else None for n in names]
        if any(i is not None for i in cols):
            y = np.full_like(q, np.nan)
            for j, i in enumerate(cols):
                if i is not None:
                    y[:, j] = lat[:, i]
    return q, q0, names, y


def _moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    if n <= 1:
        return x
    k = np.ones(n) / n
    return np.apply_along_axis(lambda c: np.convolve(c, k, mode="same"), 0, x)


def _window_steps(result, window_m: float | None) -> tuple[int, str]:
    if not window_m:
        return 1, "instantaneous peak"
    v = _speed_kmh(result)
    if not v:
        return 1, "train speed unknown: instantaneous peak (no sliding mean)"
    n = max(1, int(round(window_m / (v / 3.6) * _fs(result))))
    return n, f"{window_m:g} m sliding mean ({n} steps)"


def derailment_quotient(result, *, flange_angle_deg: float = 70.0, friction: float = 0.36,
                        limit: float | None = None, window_m: float | None = None
                        ) -> CheckRow | None:
    """Max |Y|/Q per wheel vs the Nadal limit (gamma = 70 deg, mu = 0.36 -> 1.20) [K].

    Needs lateral and vertical forces per wheel (3D runs).  |Y| is used whatever its sign
    (conservative: the flange side is not identified); steps where the wheel is unloaded
    (Q <= 0, wheel lift) are left out and reported by :func:`wheel_lift`.  ``window_m`` applies
    a sliding mean over that length of track (UIC 518: 2 m) before taking the peak.
    """
    w = _wheels(result)
    if w is None or w[3] is None:
        return None
    q, _, names, y = w
    n, how = _window_steps(result, window_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(q > 0, np.abs(y) / q, np.nan)
    ratio = _moving_mean(np.nan_to_num(ratio, nan=0.0), n)
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    if limit is None:
        limit = nadal_limit(flange_angle_deg, friction)
        source = f"Nadal, flange angle {flange_angle_deg:g} deg, friction {friction:g} [K]"
    else:
        source = "user limit"
    return _row("derailment quotient Y/Q", ratio[k, j], limit, "1",
                where=f"{names[j]}, {_t(result, k)}", source=source,
                note=f"{how}; |Y| (flange side not identified)")


def wheel_unloading(result, *, limit: float = 0.6, window_m: float | None = None
                    ) -> CheckRow | None:
    """Max wheel unloading dQ/Q0 = (Q0 - Q)/Q0 per wheel vs 0.6 [K] (Q <= 0 gives >= 1)."""
    w = _wheels(result)
    if w is None:
        return None
    q, q0, names, _ = w
    ok = np.isfinite(q0) & (q0 > 0)
    if not ok.any():
        return None
    n, how = _window_steps(result, window_m)
    du = _moving_mean((q0[ok] - q[:, ok]) / q0[ok], n)
    k, j = np.unravel_index(int(np.argmax(du)), du.shape)
    return _row("wheel unloading dQ/Q0", du[k, j], limit, "1",
                where=f"{np.array(names)[ok][j]}, {_t(result, k)}",
                source="UIC 518 / EN 14363 quasi-static unloading; TB 10621 practice (standards.md 5.2-5.3) [K]",
                note=how)


def lateral_axle_force(result, *, alpha: float = 1.0, window_m: float | None = 2.0
                       ) -> CheckRow | None:
    """Max |sum Y| per axle vs Prud'homme alpha (10 kN + P0/3) [K], P0 the static axle load.

    Axles are the wheel names without their ".left.z" / ".right.z" ending; alpha = 1.0
    (locomotives, passenger vehicles), 0.85 (freight wagons).  The governing axle is the one
    with the smallest margin.  The limit is defined for (sum Y)_2m, the 2 m sliding mean of
    the track-shifting force (UIC 518 / EN 14363, standards.md 5.2), hence the default
    ``window_m = 2``; ``None`` takes instantaneous peaks.
    """
    w = _wheels(result)
    if w is None or w[3] is None:
        return None
    q, q0, names, y = w
    axles: dict[str, list[int]] = {}
    for j, name in enumerate(names):
        for side in (".left.z", ".right.z"):
            if name.endswith(side):
                axles.setdefault(name[: -len(side)], []).append(j)
    if not axles:
        return None
    n, how = _window_steps(result, window_m)
    best = None
    for axle, cols in axles.items():
        if np.isnan(y[:, cols]).any():
            continue
        sy = np.abs(_moving_mean(np.sum(y[:, cols], axis=1, keepdims=True), n)[:, 0])
        p0 = float(np.sum(q0[cols]))
        lim = alpha * (10e3 + p0 / 3.0)
        k = int(np.argmax(sy))
        cand = (lim - sy[k], float(sy[k]), lim, axle, k)
        if best is None or cand[0] < best[0]:
            best = cand
    if best is None:
        return None
    _, val, lim, axle, k = best
    return _row("lateral axle force (Prud'homme)", val, lim, "N",
                where=f"{axle}, {_t(result, k)}",
                source=f"Prud'homme alpha (10 kN + P0/3), alpha = {alpha:g} [K]", note=how)


def wheel_lift(result, *, limit: float = 0.0) -> CheckRow | None:
    """Largest wheel lift [m] from the one-sided contact (contact/lifted, contact/gap).

    Default limit 0: any lift fails (EN 14363 twisted-track tests allow 5 mm [K]; pass
    ``limit=5e-3`` for that).
    """
    c = _contact(result)
    if "lifted" not in c or not np.size(c["lifted"]):
        return None
    lifted = np.asarray(c["lifted"], bool)
    gap = np.asarray(c.get("gap", np.zeros(lifted.shape)), float)
    lift = np.where(lifted, np.maximum(gap, 0.0), 0.0)
    steps = int(lifted.any(axis=1).sum())
    names = [str(n) for n in c.get("wheel_names", [f"wheel{i + 1}" for i in range(lifted.shape[1])])]
    if not steps:
        return _row("wheel lift", 0.0, limit, "m", where="no wheel lifted",
                    source="one-sided contact; 0 = no lift allowed (5 mm twisted-track test [K])")
    k, j = np.unravel_index(int(np.argmax(lift)), lift.shape)
    if lift[k, j] <= 0:  # lifted, but no gap recorded
        k, j = np.unravel_index(int(np.argmax(lifted)), lifted.shape)
    value = float(lift[k, j])
    return CheckRow("wheel lift", value, float(limit), "m", float(limit) - value,
                    bool(limit > 0 and value <= limit),  # with limit 0 any lift fails
                    where=f"{names[j]}, {_t(result, k)}",
                    source="one-sided contact; 0 = no lift allowed (5 mm twisted-track test [K])",
                    note=f"{steps} step(s) with a lifted wheel")


# -- all --------------------------------------------------------------------------------------
def check_result(result, *, track_type: str = "ballasted", comfort_level: str = "very good",
                 speed_kmh: float | None = None, flange_angle_deg: float = 70.0,
                 friction: float = 0.36, unloading_limit: float = 0.6,
                 prudhomme_alpha: float = 1.0, sperling_limit: float = 3.0,
                 n_mv_limit: float = 2.0, lift_limit: float = 0.0,
                 window_m: float | None = None, twist_gauge: float = 1.435) -> CheckTable:
    """Run every check the result's data allow; the others are listed in ``skipped``.

    ``window_m``: sliding mean over that length of track [m] for Y/Q, dQ/Q0 and sum Y;
    default instantaneous peaks for Y/Q and dQ/Q0, and the criterion's own 2 m for sum Y.
    """
    table = CheckTable(run_finished=result.status in ("finished", ""))
    if not table.run_finished:
        table.notes.append(f"the run did not finish ({result.status}: {result.message}); "
                           "checks cover the steps computed")
    jobs = (
        ("deck vertical acceleration", "no bridge sections with az",
         lambda: deck_acceleration(result, track_type=track_type)),
        ("deck twist over 3 m", "needs rx at two or more sections",
         lambda: deck_twist(result, speed_kmh=speed_kmh, gauge=twist_gauge)),
        ("car-body vertical acceleration", "no car body (body.z) in the result",
         lambda: car_body_acceleration(result, level=comfort_level)),
        ("Sperling W_z vertical", "no car body (body.z)",
         lambda: sperling_index(result, "vertical", limit=sperling_limit)),
        ("Sperling W_z lateral", "no car body (body.y)",
         lambda: sperling_index(result, "lateral", limit=sperling_limit)),
        ("EN 12299 mean comfort N_MV", "no car body (body.y/z) or record shorter than 5 s",
         lambda: mean_comfort(result, limit=n_mv_limit)),
        ("derailment quotient Y/Q", "needs contact/lateral and contact/vertical per wheel (3D)",
         lambda: derailment_quotient(result, flange_angle_deg=flange_angle_deg,
                                     friction=friction, window_m=window_m)),
        ("wheel unloading dQ/Q0", "no contact/vertical with static loads",
         lambda: wheel_unloading(result, limit=unloading_limit, window_m=window_m)),
        ("lateral axle force (Prud'homme)", "needs contact/lateral per wheel (3D)",
         lambda: lateral_axle_force(result, alpha=prudhomme_alpha,
                                    window_m=2.0 if window_m is None else window_m)),
        ("wheel lift", "no contact/lifted in the result",
         lambda: wheel_lift(result, limit=lift_limit)),
    )
    for name, why, job in jobs:
        row = job()
        if row is None:
            table.skipped.append((name, why))
        else:
            table.rows.append(row)
    return table
