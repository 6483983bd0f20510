"""The HSLM-A study of EN 1991-2 6.4.6.1.1 and Annex E: the ten universal trains over the speeds.

For each universal train A1 ... A10 the scenario is run with its trains replaced by that one
HSLM-A train as moving loads (EN 1991-2 Table E.1, Figure 6.12), on the track and in the
direction of the scenario's first train, and swept over the speeds with
:func:`vbi3d.post.sweep.sweep`.  A study is a folder::

    STUDY/A1/ ... STUDY/A10/     one speed sweep per train (resumable study folders)
    STUDY/hslm_envelope.csv      per speed: the largest value over the trains and its train
    STUDY/hslm_summary.json      the checks over the envelope, the governing train and speed
                                 of each quantity, the limits, utilisations and the verdict

The values are those every case of a sweep keeps: the governing value of ``vbi3d check``'s
deck acceleration (EN 1990 A2.4.4.2.1, along each track over the whole deck, modes up to each
member's f_max) and of its dynamic effect (1 + phi'_dyn + phi''/2) y_stat of the train at the
members' mid-spans, and the output sections' deflection, DAF and acceleration.  The checks over
the envelope: the deck acceleration against 3.5 m/s^2 (ballasted) or 5 m/s^2 (direct
fastening), and EN 1991-2 6.4.6.5 (3), the HSLM's dynamic effect against Phi x LM71 at mid-span
(the smallest over the members, conservative where members differ).  A quantity no case could
evaluate is listed as not evaluated, with the reason, never as passed.

>>> study = hslm_study("bridge.toml", range(150, 425, 5), "hslm")     # doctest: +SKIP
>>> print(study.table.format())                                        # doctest: +SKIP
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vbi3d.config import InputError
from vbi3d.post.envelope import Envelope
from vbi3d.post.verdict import CheckTable, make_row
from vbi3d.vehicle.train import HSLM_A

__all__ = ["TRAINS", "HslmStudy", "hslm_scenario", "hslm_study", "hslm_trains", "plot_hslm"]

#: the universal trains of EN 1991-2 Annex E, Table E.1
TRAINS = tuple(HSLM_A)
ENVELOPE_CSV = "hslm_envelope.csv"
SUMMARY_JSON = "hslm_summary.json"
FORMAT = "vbi3d-hslm/1"

ACCELERATION = "check.deck_vertical_acceleration_m_s2"
DYNAMIC = "check.dynamic_effect_vs_lm71_x_phi_m"
_SECTION_ENDINGS = (".max_down_uz_m", ".daf_1", ".max_abs_az_m_s2")


@dataclass
class HslmStudy:
    """What :func:`hslm_study` found.

    Attributes
    ----------
    folder : Path
    trains : tuple of str
        The trains of the study ("A1", ...).
    envelope : Envelope
        Per speed [km/h]: each quantity's largest value over the trains (``<column>``) and the
        train that gives it (``<column>.train``); ``trains_missing`` lists the trains without a
        finished case at that speed.
    envelopes : dict
        Train -> its own study's :class:`Envelope`.
    table : CheckTable
        The checks over the envelope (deck acceleration, dynamic effect vs Phi x LM71).
    summary : dict
        The JSON summary (``hslm_summary.json``).
    computed : dict
        Train -> cases computed by this call (0 for a train whose cases were all done).
    errors : dict
        Train -> the message of its sweep's failed cases (empty when none failed).
    """

    folder: Path
    trains: tuple
    envelope: Envelope
    envelopes: dict
    table: CheckTable
    summary: dict
    computed: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)


# -- inputs ------------------------------------------------------------------------------------
def hslm_trains(trains) -> tuple:
    """Train names normalised ("a5", "HSLM-A5", 5 -> "A5"), in the order given, each once;
    an unknown or empty list is an :class:`InputError`."""
    if isinstance(trains, str):
        trains = [t for t in trains.split(",") if t.strip()]
    out = []
    for t in trains:
        key = f"A{t}" if isinstance(t, int) else str(t).strip().upper().removeprefix("HSLM-")
        if key not in HSLM_A:
            raise InputError("", "trains", f"no HSLM-A train {t!r}: expected names among "
                                           f"{', '.join(TRAINS)} (EN 1991-2 Table E.1)")
        if key not in out:
            out.append(key)
    if not out:
        raise InputError("", "trains", f"no train given: expected names among {', '.join(TRAINS)}")
    return tuple(out)


def _speeds(speeds_kmh) -> list:
    try:
        speeds = [float(v) for v in np.atleast_1d(np.asarray(list(speeds_kmh), float))]
    except (TypeError, ValueError):
        raise InputError("", "speeds_kmh", f"expected speeds [km/h], got {speeds_kmh!r}") from None
    if not speeds:
        raise InputError("", "speeds_kmh", "no speed given: expected one or more speeds > 0 "
                                           "[km/h]")
    bad = [v for v in speeds if not 0 < v < math.inf]
    if bad:
        raise InputError("", "speeds_kmh", f"speeds are > 0 km/h and finite, got {bad[0]:g}")
    return speeds


def hslm_scenario(scenario, train: str):
    """The scenario with its trains replaced by HSLM ``train`` as moving loads, on the track
    and in the direction of its first train (``[analysis] interaction = "moving-load"``; the
    bridge already solved is reused)."""
    from vbi3d.scenario import Scenario

    sc = Scenario.load(scenario)
    if not sc.data:
        raise InputError(sc.source, "train", "the HSLM study needs a scenario read from a file "
                                             "or a dict (its trains are replaced)")
    (key,) = hslm_trains([train])
    first = sc.runs[0]
    data = copy.deepcopy(sc.data)
    data["train"] = [{"name": f"HSLM-{key}", "model": f"hslm-{key.lower()}",
                      "track": first.track, "direction": int(first.direction),
                      "speed_kmh": float(first.speed * 3.6)}]
    data.setdefault("analysis", {})["interaction"] = "moving-load"
    return Scenario.from_dict(data, sc.source, bridge=sc.bridge)


# -- the study ---------------------------------------------------------------------------------
def hslm_study(scenario, speeds_kmh, folder, *, trains=TRAINS, track_type: str = "ballasted",
               workers: int | None = None, scheduler: str | None = None,
               progress: bool = False, force: bool = False,
               keep_histories: bool = False) -> HslmStudy:
    """Sweep every HSLM-A train over the speeds and check the envelope over the trains.

    Parameters
    ----------
    scenario : str, Path, dict or Scenario
        The bridge, tracks and analysis; its trains are replaced, one HSLM-A train at a time,
        by the universal train as moving loads (EN 1991-2 6.4.6.1.1, Annex E) on the track and
        in the direction of its first train.
    speeds_kmh : iterable of float
        Train speeds [km/h] (EN 1991-2 6.4.6.2: up to 1.2 x the maximum line speed, in steps
        that catch the resonance peaks).
    folder : str or Path
        The study folder: ``folder/A1/`` ... each a resumable sweep (a second call computes only
        the missing cases), then ``hslm_envelope.csv`` and ``hslm_summary.json``.
    trains : iterable of str
        Universal trains (default all ten, "A1" ... "A10").
    track_type : str
        "ballasted" (3.5 m/s^2) or "direct" (5 m/s^2): EN 1990 A2.4.4.2.1.
    workers, scheduler, progress, force, keep_histories
        As in :func:`vbi3d.post.sweep.sweep`, for each train's sweep.

    Returns
    -------
    HslmStudy
        Also when some cases failed: their trains are in ``errors`` and the verdict says the
        study is incomplete (run again to compute only those).
    """
    from vbi3d.post.deck import DECK_ACCELERATION_LIMITS, dynamic_effect_limit
    from vbi3d.post.sweep import SweepError, sweep
    from vbi3d.scenario import Scenario

    trains = hslm_trains(trains)
    speeds = _speeds(speeds_kmh)
    if track_type not in DECK_ACCELERATION_LIMITS:
        raise InputError("", "track_type", f"expected one of "
                                           f"{', '.join(DECK_ACCELERATION_LIMITS)}, got "
                                           f"{track_type!r}")
    sc = Scenario.load(scenario)
    folder = Path(folder)
    envelopes, computed, errors, first = {}, {}, {}, None
    for train in trains:
        sc_t = hslm_scenario(sc, train)
        first = first or sc_t
        count = [0]

        def on_case(case, row, count=count):
            count[0] += 1

        try:
            envelopes[train] = sweep(sc_t, speeds, folder=folder / train, workers=workers,
                                     scheduler=scheduler, progress=progress, force=force,
                                     keep_histories=keep_histories, on_case=on_case)
        except SweepError as exc:
            errors[train] = str(exc)
            envelopes[train] = _read_envelope(folder / train)
        computed[train] = count[0]
    env = envelope_over_trains(envelopes)
    table = _checks(env, trains, track_type, dynamic_effect_limit(first), _acceleration_reason(first))
    for train, msg in errors.items():
        table.notes.append(f"HSLM-{train}: {msg}")
    summary = _summary(env, trains, track_type, table)
    if len(env):
        env.to_csv(folder / ENVELOPE_CSV)
    from vbi3d.post.sweep import _write_text

    _write_text(folder / SUMMARY_JSON, json.dumps(summary, indent=1, allow_nan=False,
                                                  default=_json_float))
    return HslmStudy(folder, trains, env, envelopes, table, summary, computed, errors)


def _read_envelope(folder: Path) -> Envelope:
    try:
        return Envelope.read_study(folder)
    except InputError:  # no case finished
        return Envelope({})


def _quantities(envelopes: dict) -> list:
    """Envelope columns of the study: the checks' deck acceleration and dynamic effect, then
    the sections' deflection, DAF and acceleration, in the order the sweeps write them."""
    names: list = []
    for env in envelopes.values():
        names += [c for c in env.names if c not in names]
    checks = [c for c in (ACCELERATION, DYNAMIC) if c in names]
    return checks + [c for c in names if c.endswith(_SECTION_ENDINGS)
                     and not c.startswith(("check.", "body."))]


def envelope_over_trains(envelopes: dict) -> Envelope:
    """Per speed, each quantity's largest value over the trains' study envelopes and the train
    that gives it (the first of equal values); ``trains_missing``: trains without a finished
    case at that speed (';'-separated)."""
    speeds = sorted({float(v) for e in envelopes.values() if len(e) for v in e["speed_kmh"]})
    cols = _quantities(envelopes)
    rows = []
    for v in speeds:
        row: dict = {"speed_kmh": v}
        at = {}
        for train, e in envelopes.items():
            if len(e):
                hit = np.flatnonzero(np.asarray(e["speed_kmh"], float) == v)
                if hit.size:
                    at[train] = int(hit[0])
        for c in cols:
            best, who = math.nan, ""
            for train, i in at.items():
                if c in envelopes[train]:
                    y = float(envelopes[train][c][i])
                    if math.isfinite(y) and not y <= best:
                        best, who = y, train
            row[c], row[f"{c}.train"] = best, who
        row["trains_missing"] = ";".join(t for t in envelopes if t not in at)
        rows.append(row)
    units = {f"{c}.train": "" for c in cols} | {"trains_missing": ""}
    return Envelope.from_rows(rows, units=units)


def _acceleration_reason(sc) -> str:
    """Why the deck acceleration of this scenario's deck is not evaluated, in the words of
    :func:`vbi3d.post.deck.deck_acceleration` (asked with zero accelerations: its reasons are
    about the modes, not the run), or "" when it would be evaluated or the deck is unknown."""
    from types import SimpleNamespace

    from vbi3d.post.deck import deck_acceleration
    from vbi3d.post.deck_model import deck_of_scenario
    from vbi3d.post.verdict import NotEvaluated

    if sc is None:
        return ""
    try:
        deck = deck_of_scenario(sc)
        qa = np.zeros((2, deck.frequencies.size))
        still = SimpleNamespace(data={"bridge": {"modal": {"qa": qa}}}, time=np.array([0, 1e-3]),
                                attrs={"dt_s": 1e-3, "dimension": sc.analysis.dimension})
        deck_acceleration(still, deck)
    except NotEvaluated as exc:
        return str(exc)
    except Exception:  # a deck the deck model cannot describe: the general reason only
        return ""
    return ""


def _peak(env: Envelope, col: str):
    y = np.asarray(env[col], float)
    i = int(np.nanargmax(y))
    return float(y[i]), str(env[f"{col}.train"][i]), float(env["speed_kmh"][i])


def _checks(env: Envelope, trains, track_type: str, dynamic_limit,
            acceleration_reason: str = "") -> CheckTable:
    from vbi3d.post.deck import DECK_ACCELERATION_LIMITS

    missing = ([str(m) for m in env["trains_missing"] if str(m)] if len(env) else ["all"])
    table = CheckTable(run_finished=not missing)
    if missing:
        table.notes.append("incomplete: some trains have no finished case at some speeds (see "
                           "trains_missing in the envelope); run the study again to compute "
                           "only those")

    def column(col: str):
        return col in env and np.isfinite(np.asarray(env[col], float)).any()

    why = ("no case has a value: 'vbi3d check' could not evaluate it for any case (keep the "
           "histories, 'vbi3d sweep --keep-histories', and run 'vbi3d check' on a case for the "
           "reason; e.g. modes that stop below f_max = max(30 Hz, 1.5 f0, f3))")
    def without(col: str) -> str:
        n = int(np.sum(~np.isfinite(np.asarray(env[col], float))))
        return f"; {n} of {len(env)} speeds where no train has a value" if n else ""

    name = "deck vertical acceleration, HSLM-A"
    if column(ACCELERATION):
        v, train, speed = _peak(env, ACCELERATION)
        table.rows.append(make_row(
            name, v, DECK_ACCELERATION_LIMITS[track_type], "m/s2",
            where=f"HSLM-{train} at {speed:g} km/h",
            source=f"EN 1990 A2.4.4.2.1, {track_type} track; HSLM-A, EN 1991-2 6.4.6.1.1",
            note=f"the largest of 'vbi3d check' over {len(trains)} trains and {len(env)} speeds"
                 + without(ACCELERATION)))
    else:
        table.skipped.append((name, acceleration_reason or why))
    name = "dynamic effect vs LM71 x Phi, HSLM-A"
    if not column(DYNAMIC):
        table.skipped.append((name, why))
    elif dynamic_limit is None:
        table.skipped.append((name, "Phi x LM71 at mid-span could not be computed from the "
                                    "scenario's deck"))
    else:
        v, train, speed = _peak(env, DYNAMIC)
        table.rows.append(make_row(
            name, v, dynamic_limit[0], "m", where=f"HSLM-{train} at {speed:g} km/h",
            source=f"EN 1991-2 6.4.6.5 (3): (1 + phi'_dyn + phi''/2) x HSLM <= {dynamic_limit[1]}",
            note="the case's governing member's value against the smallest Phi x LM71 over the "
                 "members (conservative where members differ); a failure means the dynamic "
                 "analysis, not LM71 x Phi, governs the design" + without(DYNAMIC)))
    return table


def _summary(env: Envelope, trains, track_type: str, table: CheckTable) -> dict:
    governing = {}
    for c in [c for c in env.names if f"{c}.train" in env.columns]:
        if np.isfinite(np.asarray(env[c], float)).any():
            v, train, speed = _peak(env, c)
            governing[c] = {"value": v, "unit": env.units.get(c, ""), "train": train,
                            "speed_kmh": speed}
    checks = []
    for r in table.rows:
        d = r.to_dict()
        d["train"], _, rest = r.where.removeprefix("HSLM-").partition(" at ")
        d["speed_kmh"] = float(rest.split()[0])
        checks.append(d)
    return {"format": FORMAT, "trains": list(trains),
            "speeds_kmh": [float(v) for v in env["speed_kmh"]] if len(env) else [],
            "track_type": track_type, "passed": table.passed, "verdict": table.verdict,
            "checks": checks,
            "not_evaluated": [{"name": n, "reason": w} for n, w in table.skipped],
            "governing": governing, "notes": list(table.notes)}


def _json_float(v):
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"not JSON: {type(v).__name__}")


def format_governing(study: HslmStudy) -> str:
    """One line per quantity: its largest value over the trains and speeds, and where."""
    from vbi3d.post.verdict import display

    lines = [f"{'quantity':<44} {'value':>10} {'unit':<5} {'train':>6} {'at [km/h]':>10}"]
    for c, g in study.summary["governing"].items():
        k, unit = display(g["unit"])
        lines.append(f"{c:<44} {k * g['value']:10.4g} {unit:<5} {g['train']:>6} "
                     f"{g['speed_kmh']:10g}")
    return "\n".join(lines)


# -- plot --------------------------------------------------------------------------------------
def plot_hslm(study: HslmStudy, path, *, column: str = ACCELERATION) -> Path:
    """``column`` (default the deck acceleration) vs speed for every train, their envelope and,
    for the acceleration, the limit line; a PNG (matplotlib, Agg)."""
    from vbi3d.post.plots import _finish, _pyplot, _save

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    env = study.envelope
    if len(env) and column in env:  # underneath: the governing train's line stays visible
        ax.plot(env["speed_kmh"], env[column], "-", color="0.75", lw=5.0, label="envelope")
    for train, env in study.envelopes.items():
        if len(env) and column in env:
            order = np.argsort(np.asarray(env["speed_kmh"], float))
            ax.plot(np.asarray(env["speed_kmh"], float)[order],
                    np.asarray(env[column], float)[order], ".-", lw=0.9, ms=3,
                    label=f"HSLM-{train}")
    rows = [r for r in study.table.rows if column == ACCELERATION and "acceleration" in r.name]
    for r in rows:
        ax.axhline(r.limit, color="#b00", ls="--", lw=1.0,
                   label=f"limit {r.limit:g} m/s2 ({r.source.split(';')[0]})")
    ax.set_ylabel("deck acceleration [m/s2]" if column == ACCELERATION else column)
    ax.legend(fontsize=7, ncol=2, loc="best")
    _finish(fig, np.array([[ax]]), "train speed [km/h]", "HSLM-A envelope (EN 1991-2 Annex E)")
    return _save(fig, path)
