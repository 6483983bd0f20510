"""Checks of a :class:`~vbi3d.solve.result.Result`: deck, passenger comfort, running safety.

:func:`check_result` runs every check and returns a :class:`CheckTable`: one
:class:`CheckRow` per evaluated check (value, limit, utilisation, pass, where, the standard's
clause) and, for each check the results file cannot evaluate, the reason (*not evaluated*,
never a pass).  Values and limits are SI (m, m/s^2, N, rad, Hz, -).

* deck (:mod:`vbi3d.post.deck`): acceleration along each track over the whole deck, twist over
  3 m (the run, and LM71 x Phi), vertical deflection, end rotation, lateral frequency and
  deformation (EN 1990:2002+A1:2005 Annex A2, A2.4.4.2);
* passenger comfort: car-body acceleration b_v and the deflection criterion (A2.4.4.3),
  Sperling W_z, EN 12299 N_MV (:mod:`vbi3d.post.comfort`);
* running safety (:mod:`vbi3d.post.safety`): Y/Q (Nadal), (sum Y)_2m (Prud'homme), dQ/Q0,
  wheel lift and wheel loads in tension.

Limits, formulas, sources, and the values not verified against the standards' text:
``docs/checks.md``.

>>> table = check_result(vbi3d.load("run.h5"), track_type="ballasted")   # doctest: +SKIP
>>> print(table.format()); table.passed                                  # doctest: +SKIP
"""

from __future__ import annotations

import math

import numpy as np

from vbi3d.post import comfort as _comfort
from vbi3d.post import deck as _deck
from vbi3d.post.deck import DECK_ACCELERATION_LIMITS, TWIST_LIMITS, twist_limit
from vbi3d.post.deck_model import Member, deck_of
from vbi3d.post.safety import (
    derailment_quotient,
    lateral_axle_force,
    minimum_wheel_load,
    nadal_limit,
    wheel_lift,
    wheel_unloading,
)
from vbi3d.post.signals import lowpass, lowpass_sos, sample_rate, time_label, train_speed_kmh
from vbi3d.post.verdict import _DISPLAY, CheckRow, CheckTable, NotEvaluated, make_row
from vbi3d.solve.result import car_bodies, provenance

__all__ = [
    "COMFORT_LEVELS",
    "DECK_ACCELERATION_LIMITS",
    "TWIST_LIMITS",
    "CheckRow",
    "CheckTable",
    "NotEvaluated",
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
    "minimum_wheel_load",
    "nadal_limit",
    "sperling_index",
    "twist_limit",
    "wheel_lift",
    "wheel_unloading",
]

#: EN 1990 A2.4.4.3.1 (Table A2.9): max vertical car-body acceleration b_v [m/s^2]
COMFORT_LEVELS = {"very good": 1.0, "good": 1.3, "acceptable": 2.0}

_ = (_DISPLAY, make_row)  # re-exported for callers of the former single module


# -- helpers (shared with deck and safety, in vbi3d.post.signals) ----------------------------
_fs = sample_rate
_speed_kmh = train_speed_kmh
_t = time_label


# -- deck -------------------------------------------------------------------------------------
def deck_acceleration_fmax(frequencies_hz) -> tuple[float, str]:
    """EN 1990 A2.4.4.2.1 frequency range of one member, max(30 Hz, 1.5 f0, f3) [Hz], from
    the member's own vertical frequencies (each mode of the member once), and which term
    governs.  For a deck of several members see :func:`vbi3d.post.deck_model.deck_of`."""
    f = tuple(sorted(float(v) for v in np.atleast_1d(frequencies_hz)))
    return Member("member", 0.0, 1.0, f, math.nan).fmax()


def deck_acceleration(result, *, track_type: str = "ballasted", limit: float | None = None,
                      method: str = "modes", members_m=None) -> CheckRow:
    """Peak deck acceleration along each track over the whole deck (see
    :func:`vbi3d.post.deck.deck_acceleration`); raises :class:`NotEvaluated`."""
    return _deck.deck_acceleration(result, deck_of(result, members_m=members_m),
                                   track_type=track_type, limit=limit, method=method)


def deck_twist(result, *, speed_kmh: float | None = None, gauge: float = 1.435,
               limit: float | None = None, members_m=None) -> CheckRow:
    """Deck twist over 3 m of each track during the run (see :func:`vbi3d.post.deck.deck_twist`)."""
    return _deck.deck_twist(result, deck_of(result, members_m=members_m), speed_kmh=speed_kmh,
                            gauge=gauge, limit=limit)


# -- passenger comfort ------------------------------------------------------------------------
def _bodies(result, comp: str) -> list[tuple[str, np.ndarray]]:
    """(vehicle/body.comp, acceleration) of every car body (single cars and articulated groups,
    see :func:`vbi3d.solve.result.car_bodies`)."""
    if result.attrs.get("interaction") == "moving-load":
        raise NotEvaluated("a moving-load run: the vehicles are not modelled")
    out = [(f"{name}.{comp}", acc[comp]) for name, acc in car_bodies(result.vehicles).items()
           if comp in acc and np.size(acc[comp])]
    if not out:
        raise NotEvaluated(f"no car body with a {'vertical' if comp == 'z' else 'lateral'} "
                           f"degree of freedom (body.{comp}) in the results file")
    return out


def car_body_acceleration(result, *, level: str = "very good",
                          limit: float | None = None) -> CheckRow:
    """Peak vertical car-body acceleration b_v against EN 1990 A2.4.4.3.1 (Table A2.9).

    Uses the car-body centre DOFs ("body.z"); accelerations over the bogies (pitch) are not
    in the result and may be larger.
    """
    if level not in COMFORT_LEVELS:
        raise ValueError(f"comfort level must be one of {', '.join(COMFORT_LEVELS)}, got {level!r}")
    best = max((float(np.max(np.abs(a))), n, int(np.argmax(np.abs(a))))
               for n, a in _bodies(result, "z"))
    lim = COMFORT_LEVELS[level] if limit is None else limit
    return make_row("car-body vertical acceleration b_v", best[0], lim, "m/s2",
                    where=f"{best[1]}, {_t(result, best[2])}",
                    source=f"EN 1990 A2.4.4.3.1, Table A2.9, comfort '{level}'",
                    note="car-body centre; unfiltered")


def sperling_index(result, direction: str = "vertical", *, limit: float = 3.0,
                   method: str = "spectrum") -> CheckRow:
    """Largest Sperling W_z over the car bodies ("body.z" vertical, "body.y" lateral).

    Default limit 3.0: the upper end of 'acceptable' for passenger cars in GB 5599-85.
    """
    fs = _fs(result)
    vals = [(_comfort.sperling(a, fs, direction, method=method), n)
            for n, a in _bodies(result, "z" if direction == "vertical" else "y") if a.size >= 4]
    if not vals:
        raise NotEvaluated("car-body records shorter than 4 samples")
    w, name = max(vals)
    return make_row(f"Sperling W_z {direction}", w, limit, "1", where=name,
                    source="Sperling's ride index W_z; limit: GB 5599-85, 'acceptable'",
                    note=f"{method} method over the whole record ({len(result.time) / fs:.3g} s)")


def mean_comfort(result, *, limit: float = 2.0) -> CheckRow:
    """EN 12299 N_MV from car-body accelerations (x, y, z) where the record allows.

    Needs at least "body.z" or "body.y" and one full 5 s block.  A car body without a
    longitudinal DOF contributes a_xp95 = 0.  Default limit 2.0: the upper bound of
    'comfortable'.
    """
    if result.attrs.get("interaction") == "moving-load":
        raise NotEvaluated("a moving-load run: the vehicles are not modelled")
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
        raise NotEvaluated("no car body (body.y or body.z) with a record of one 5 s block")
    n, unit, m = max(vals, key=lambda t: t[0])
    notes = [f"{m.blocks} block(s) of 5 s (EN 12299 asks for 60, i.e. 5 min)"]
    if "x" not in m.components:
        notes.append("no longitudinal car-body DOF: a_x taken as 0")
    notes.append("car-body centre, not measured floor points")
    return make_row("EN 12299 mean comfort N_MV", n, limit, "1", where=f"{unit} ({m.rating})",
                    source="EN 12299:2009 mean comfort, standard method (Wd, Wb weightings)",
                    note="; ".join(notes))


# -- all --------------------------------------------------------------------------------------
def check_result(result, *, track_type: str = "ballasted", comfort_level: str = "very good",
                 speed_kmh: float | None = None, flange_angle_deg: float = 70.0,
                 friction: float = 0.36, unloading_limit: float = 0.6,
                 prudhomme_alpha: float = 1.0, sperling_limit: float = 3.0,
                 n_mv_limit: float = 2.0, lift_limit: float = 0.0,
                 window_m: float | None = None, twist_gauge: float = 1.435,
                 acceleration_method: str = "modes", members_m=None, alpha: float = 1.0,
                 maintenance: str = "standard", l_over_delta: float | None = None,
                 end_rotation_limit: float | None = None,
                 lateral_load_N_per_m: float | None = None,
                 horizontal_decks: str = "single") -> CheckTable:
    """Run every check; those the results file cannot evaluate are listed with the reason.

    ``window_m``: sliding mean over that length of track [m] for Y/Q, dQ/Q0 and sum Y
    (default: the 2 m that defines (Y/Q)_2m and (sum Y)_2m in EN 14363 and UIC 518, and the
    instantaneous peak of dQ/Q0).
    ``acceleration_method``: "modes" (the modes up to each member's f_max, default) or
    "lowpass" (every mode, low-passed at f_max).  ``members_m``: member edges [m] replacing the
    scenario's spans.  ``alpha`` (classified vertical load) and ``maintenance`` ("standard":
    Phi_3, "careful": Phi_2) set the LM71 x Phi x alpha load case.  ``l_over_delta``: L/delta
    read from EN 1990 Figure A2.3; ``end_rotation_limit`` [rad]: EN 1991-2 6.5.4.
    ``lateral_load_N_per_m`` [N/m]: a uniform horizontal load along the deck (wind, centrifugal
    force) added to the nosing force of the horizontal deformation (EN 1990 A2.4.4.2.4);
    ``horizontal_decks``: its radius limit for a "single" deck (default) or a "multi"-deck
    bridge (Table A2.8).
    """
    made = dict(result.provenance)
    table = CheckTable(run_finished=result.status in ("finished", ""),
                       provenance={**provenance(), "scenario_sha256": made["scenario_sha256"]},
                       results_provenance=made)
    if not table.run_finished:
        table.notes.append(f"the run did not finish ({result.status}: {result.message}); "
                           "checks cover the steps computed")
    if speed_kmh is None and _speed_kmh(result) is None:
        table.notes.append("train speed unknown: the twist limit of V > 200 km/h is used")
    try:
        deck, no_deck = deck_of(result, members_m=members_m), ""
    except NotEvaluated as exc:
        deck, no_deck = None, str(exc)
    d = _deck

    def on_deck(fn, **kw):
        def job():
            if deck is None:
                raise NotEvaluated(no_deck)
            return fn(result, deck, **kw)
        return job

    lm = {"alpha": alpha, "maintenance": maintenance}
    jobs = (
        ("deck vertical acceleration",
         on_deck(d.deck_acceleration, track_type=track_type, method=acceleration_method)),
        ("deck twist over 3 m, the run",
         on_deck(d.deck_twist, speed_kmh=speed_kmh, gauge=twist_gauge)),
        ("deck twist over 3 m, LM71 x Phi",
         on_deck(d.lm71_twist, speed_kmh=speed_kmh, gauge=twist_gauge, **lm)),
        ("vertical deflection, LM71 x Phi", on_deck(d.vertical_deflection, **lm)),
        ("deck end rotation, LM71 x Phi",
         on_deck(d.end_rotation, limit=end_rotation_limit, **lm)),
        ("first lateral frequency f_h0", on_deck(d.lateral_frequency)),
        ("dynamic effect vs LM71 x Phi", on_deck(d.dynamic_factor, maintenance=maintenance)),
        ("horizontal deformation of the deck",
         on_deck(d.lateral_deformation, speed_kmh=speed_kmh, alpha=alpha,
                 lateral_load_N_per_m=lateral_load_N_per_m, decks=horizontal_decks)),
        ("car-body vertical acceleration b_v",
         lambda: car_body_acceleration(result, level=comfort_level)),
        ("comfort deflection delta (LM71 x Phi)",
         on_deck(d.passenger_comfort_deflection, l_over_delta=l_over_delta,
                 maintenance=maintenance)),
        ("Sperling W_z vertical", lambda: sperling_index(result, "vertical",
                                                         limit=sperling_limit)),
        ("Sperling W_z lateral", lambda: sperling_index(result, "lateral", limit=sperling_limit)),
        ("EN 12299 mean comfort N_MV", lambda: mean_comfort(result, limit=n_mv_limit)),
        ("derailment quotient Y/Q",
         lambda: derailment_quotient(result, flange_angle_deg=flange_angle_deg,
                                     friction=friction,
                                     window_m=2.0 if window_m is None else window_m)),
        ("wheel unloading dQ/Q0",
         lambda: wheel_unloading(result, limit=unloading_limit, window_m=window_m)),
        ("lateral axle force (sum Y)_2m",
         lambda: lateral_axle_force(result, alpha=prudhomme_alpha,
                                    window_m=2.0 if window_m is None else window_m)),
        ("wheel lift", lambda: wheel_lift(result, limit=lift_limit)),
        ("wheel load in tension (lift)", lambda: minimum_wheel_load(result)),
    )
    for name, job in jobs:
        try:
            rows = job()  # one row, or a list (the horizontal rotation and radius)
            table.rows.extend(rows if isinstance(rows, list) else [rows])
        except NotEvaluated as exc:
            table.skipped.append((name, str(exc)))
    return table
