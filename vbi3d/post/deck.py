"""Deck checks of EN 1990:2002+A1:2005 Annex A2 (A2.4.4.2, A2.4.4.3.2) along each track.

Every check evaluates the modal solution over the whole deck (:mod:`vbi3d.post.deck_model`):

* the run's response: u(x, t) = sum_j q_j(t) phi_j(x) at rail level of each track;
* the clause's static load case LM71 x Phi x alpha (EN 1991-2 6.3.2, 6.4.5.2), solved with the
  same modes quasi-statically (q_j = Q_j / omega_j^2) on the worst arrangement along the
  track's influence line: the four 250 kN axles at 1.6 m at every position, the 80 kN/m where
  it increases the effect, not within 0.8 m of the outer axles;
* the horizontal deformation's nosing force (EN 1991-2 6.5.2), and a line load when given,
  solved in the same way with the lateral shapes.

Limits, sources and which values were not verified against the standards' text:
``docs/checks.md``.
"""

from __future__ import annotations

import math
import re

import numpy as np

from vbi3d.post.deck_model import Deck, grid
from vbi3d.post.signals import lowpass, sample_rate, time_label, train_speed_kmh
from vbi3d.post.verdict import CheckRow, NotEvaluated, make_row

__all__ = [
    "DECK_ACCELERATION_LIMITS",
    "LM71",
    "annex_c_factors",
    "dynamic_factor",
    "TWIST_LIMITS",
    "deck_acceleration",
    "deck_twist",
    "dynamic_factor_phi",
    "dynamic_effect_limit",
    "end_rotation",
    "horizontal_limits",
    "HORIZONTAL_LIMITS",
    "NOSING_FORCE_N",
    "lateral_deformation",
    "lateral_static",
    "lateral_frequency",
    "lm71_extreme",
    "lm71_midspan_deflections",
    "lm71_twist",
    "passenger_comfort_deflection",
    "twist_limit",
    "vertical_deflection",
]

#: EN 1990 A2.4.4.2.1: peak deck acceleration [m/s^2], recommended values
DECK_ACCELERATION_LIMITS = {"ballasted": 3.5, "direct": 5.0}
#: EN 1990 A2.4.4.2.2: twist over 3 m [m] by speed (upper speed [km/h], limit)
TWIST_LIMITS = ((120.0, 4.5e-3), (200.0, 3.0e-3), (math.inf, 1.5e-3))
#: EN 1991-2 6.3.2 Load Model 71: axles [N], their spacing [m], distributed load [N/m] and its
#: clearance from the outer axles [m]
LM71 = {"axle_N": 250e3, "axles": 4, "spacing_m": 1.6, "udl_N_per_m": 80e3, "clear_m": 0.8}


_fs = sample_rate
_t = time_label


def _modal(result, key: str) -> np.ndarray:
    return np.asarray(result.data["bridge"]["modal"][key], float)


def _peak(coords: np.ndarray, blocks: list, shapes, chunk: int = 1024) -> tuple:
    """max |coords @ S| over steps and points: (value, step k, point i), the first (k, i) in
    row-major order among equal values, as np.argmax over the whole product gives.

    ``coords`` (steps, modes): the modal coordinates.  ``blocks`` (:meth:`DeckTrack.blocks`):
    runs of the points with the modes that may be non-zero there; ``shapes(slice, modes)``
    gives S for those rows and columns.  Every other mode's shape is exactly 0 at the run's
    points, so the product there needs only the run's modes (the same sum of the same
    non-zero terms).  Only the steps that may hold the peak are multiplied out
    (:func:`_steps_to_search`), ``chunk`` at a time, so that each product stays in the
    cache."""
    best = None
    n = coords.shape[0]
    for sl, modes in blocks:
        n_pts = sl.stop - sl.start
        if not modes.size or not n_pts:
            cand = [(0.0, 0, 0)] if n and n_pts else []
        else:
            c = np.take(coords, modes, axis=1)  # (steps, the run's modes), contiguous
            sh = shapes(sl, modes)
            steps = _steps_to_search(c, sh, -np.inf if best is None else best[0])
            cand = []
            for k0 in range(0, n if steps is None else steps.size, chunk):
                if steps is None:
                    k_of = np.arange(k0, min(k0 + chunk, n))
                    v = c[k0:k0 + chunk] @ sh
                else:
                    k_of = steps[k0:k0 + chunk]
                    v = np.take(c, k_of, axis=0) @ sh
                np.abs(v, out=v)
                k, i = divmod(int(np.argmax(v)), n_pts)
                cand.append((float(v[k, i]), int(k_of[k]), i))
        for val, k, i in cand:
            if best is None or val > best[0] or (val == best[0] and k < best[1]):
                best = (val, k, i + sl.start)
    if best is None:
        raise ValueError("no steps or no points: nothing to take the largest of")
    return best


def _steps_to_search(c: np.ndarray, sh: np.ndarray, floor: float, probe: int = 32):
    """The steps (sorted) at which max_i |(c @ sh)[k, i]| may reach the larger of ``floor``
    and the peak over the ``probe`` steps of largest bound; None: every step.

    b_k = min(sum_j |c_kj| max_i |sh_ji|, |c_k|_2 max_i |sh_i|_2) bounds |c @ sh| at step k
    from above; a step whose bound (widened by 1e-9, far beyond the sums' rounding) is below
    a value that the product reaches elsewhere cannot hold the peak, nor equal it, so leaving
    it out changes neither the peak nor where it is.  A bound that is not a number keeps its
    step."""
    n = c.shape[0]
    if n <= 4 * probe:
        return None
    a = np.abs(sh)
    bound = np.minimum(np.abs(c) @ a.max(axis=1),
                       np.sqrt(np.einsum("kj,kj->k", c, c))
                       * float(np.sqrt(np.einsum("ji,ji->i", sh, sh).max())))
    top = np.argpartition(bound, -probe)[-probe:]
    low = max(floor, float(np.abs(np.take(c, top, axis=0) @ sh).max()))
    steps = np.flatnonzero(~(bound * (1.0 + 1e-9) < low))
    return None if steps.size > n // 2 else steps


def _member_points(m, step: float) -> np.ndarray:
    """Points of a member; the last just inside it (at a joint x1 is the next span's)."""
    x = grid(m.x0, m.x1, step)
    x[-1] = m.x1 - 1e-9 * m.length
    return x


# -- deck acceleration ------------------------------------------------------------------------
def deck_acceleration(result, deck: Deck, *, track_type: str = "ballasted",
                      method: str = "modes", limit: float | None = None, step: float = 0.25,
                      order: int = 4) -> CheckRow:
    """Peak vertical deck acceleration along each track, u_z + e theta_x, over every member.

    f_max = max(30 Hz, 1.5 f0, f3) per member (EN 1990 A2.4.4.2.1).  ``method``:

    * ``"modes"`` (default): the modes up to the member's f_max, at full amplitude, which is
      how the clause counts frequencies;
    * ``"lowpass"``: every mode, the acceleration low-passed (zero-phase Butterworth of
      ``order``, -3 dB at f_max; see :func:`vbi3d.post.signals.lowpass`).

    Not evaluated when the computed modes stop below a member's f_max or do not hold its
    third vertical mode: the missing modes would be missing from the value.
    """
    if track_type not in DECK_ACCELERATION_LIMITS:
        raise ValueError(f"track_type must be one of {', '.join(DECK_ACCELERATION_LIMITS)}, "
                         f"got {track_type!r}")
    if method not in ("modes", "lowpass"):
        raise ValueError(f"method must be 'modes' or 'lowpass', got {method!r}")
    qa = _modal(result, "qa")
    f = deck.frequencies
    fs = _fs(result)
    best, per_member, notes = None, [], []
    for m in deck.members:
        fmax, how = m.fmax()
        if len(m.vertical_hz) < 3:
            raise NotEvaluated(f"{m.name}: fewer than three of its vertical modes computed "
                               f"(up to {f.max():.4g} Hz), so f3 and f_max are unknown; "
                               "compute more modes (n_modes or max_frequency_hz)")
        if f.max() < fmax * (1 - 1e-9):
            raise NotEvaluated(f"{m.name}: f_max = {fmax:.4g} Hz ({how}) but the modes stop at "
                               f"{f.max():.4g} Hz; compute modes up to f_max")
        filtered = False
        if method == "modes":
            keep = f <= fmax * (1 + 1e-9)
        else:
            keep = np.ones(f.size, bool)
            filtered = fmax < 0.49 * fs and qa.shape[0]
            if fmax >= 0.49 * fs:
                notes.append(f"{m.name}: f_max {fmax:.4g} Hz above what the time step resolves;"
                             " not filtered")
        x = _member_points(m, step)
        m_best = None
        for tr in deck.tracks.values():
            # the kept modes that are not zero on the member (the filter acts on each mode
            # alone, so filtering only these is the same)
            modes = tr.modes_on(float(x[0]), float(x[-1]), "z")
            modes = modes[keep[modes]]
            a, rows = qa, modes
            if filtered and modes.size:
                a, rows = lowpass(qa[:, modes], fs, fmax, order=order), np.arange(modes.size)
            val, k, i = _peak(a, [(slice(0, x.size), rows)],
                              lambda sl, _, tr=tr, x=x, modes=modes:
                              tr.shapes(x[sl], "z", modes=modes))
            cand = (val, tr.name, float(x[i]), k)
            m_best = cand if m_best is None or cand[0] > m_best[0] else m_best
        per_member.append(f"{m.name}: {m_best[0]:.3g} m/s2 (f_max {fmax:.4g} Hz, {how}, "
                          f"{int(keep.sum())} modes)")
        if best is None or m_best[0] > best[0][0]:
            best = (m_best, m, fmax)
    (val, track, x, k), m, fmax = best
    if str(result.attrs.get("dimension", "3d")) == "2d" and any(
            t.eccentricity for t in deck.tracks.values()):
        notes.append("a 2D run: the deck's torsion under the train is not in the response, so "
                     "the acceleration at an eccentric track lacks e theta_x")
    lim = DECK_ACCELERATION_LIMITS[track_type] if limit is None else limit
    filt = ("modes up to f_max" if method == "modes"
            else f"all modes, zero-phase Butterworth low-pass of order {order}, -3 dB at f_max")
    return make_row(
        "deck vertical acceleration", val, lim, "m/s2",
        where=f"track {track}, x = {x:.2f} m ({m.name}), {_t(result, k)}",
        source=f"EN 1990 A2.4.4.2.1, {track_type} track" if limit is None else "user limit",
        note="; ".join([f"u_z + e theta_x along every track, {filt}; {deck.members_how}"]
                       + per_member + notes))


# -- twist ------------------------------------------------------------------------------------
def twist_limit(speed_kmh: float) -> float:
    """EN 1990 A2.4.4.2.2 deck twist limit over 3 m [m] for a speed [km/h]."""
    for v, t in TWIST_LIMITS:
        if speed_kmh <= v:
            return t
    return TWIST_LIMITS[-1][1]


def _twist_windows(tr, base: float, step: float) -> np.ndarray:
    """Window starts over the whole deck, from base before the start to the end: the rotation
    is zero off the deck, so windows over the deck ends and over joints are included; with the
    segment ends and the ends less the base among them, a twist linear in x between nodes
    (frame elements) is maximised exactly."""
    line = tr.line
    nodes = np.concatenate([line.x0, line.x0 + line.length])
    return grid(line.x_start - base, line.x_end, step, np.concatenate([nodes, nodes - base]))


def _twist_shapes(tr, x, base: float, gauge: float, modes=None) -> np.ndarray:
    """Change of cross level over [x, x + base] per unit modal coordinate (modes, len(x))."""
    return gauge * (tr.shapes(x + base, "rx", modes=modes) - tr.shapes(x, "rx", modes=modes))


def _torsion_in(result, deck: Deck, *, run: bool) -> None:
    """Raise NotEvaluated where twist cannot be seen: a 2D run, or modes without torsion."""
    if run and str(result.attrs.get("dimension", "3d")) == "2d":
        raise NotEvaluated("a 2D run: the deck's torsion under the train is not in the model")
    if not any(np.any(t.line.coef["rx"]) for t in deck.tracks.values()):
        raise NotEvaluated("the modes of the run have no torsion (rx is zero along every track)")


def _speed_limit(result, speed_kmh):
    v = train_speed_kmh(result) if speed_kmh is None else speed_kmh
    if v is None:
        return twist_limit(math.inf), "speed unknown: V > 200 km/h assumed", math.inf
    return twist_limit(v), f"V = {v:g} km/h", v


def deck_twist(result, deck: Deck, *, speed_kmh: float | None = None, gauge: float = 1.435,
               base: float = 3.0, limit: float | None = None, step: float = 0.25) -> CheckRow:
    """Largest change of cross level over any ``base`` [m] of each track during the run.

    t(x, t) = s |theta(x + 3) - theta(x)|, theta the deck rotation at the track, s = ``gauge``
    [m] (1.435 m standard gauge), over the whole deck, joints and deck ends included.
    """
    _torsion_in(result, deck, run=True)
    q = _modal(result, "q")
    ends = [e for m in deck.members for e in (m.x0, m.x1, m.x0 - base, m.x1 - base)]
    best = None
    for tr in deck.tracks.values():
        x = _twist_windows(tr, base, step)
        val, k, i = _peak(q, tr.blocks(x, "rx", ends, base),
                          lambda sl, modes, tr=tr, x=x: _twist_shapes(tr, x[sl], base, gauge,
                                                                      modes))
        if best is None or val > best[0]:
            best = (val, tr.name, float(x[i]), k)
    val, track, x, k = best
    lim, vtxt, _ = _speed_limit(result, speed_kmh)
    return make_row(
        "deck twist over 3 m, the run", val, lim if limit is None else limit, "m",
        where=f"track {track}, x = {x:.2f}-{x + base:.2f} m, {_t(result, k)}",
        source=(f"EN 1990 A2.4.4.2.2, {vtxt}" if limit is None else "user limit"),
        note=f"gauge s = {gauge:g} m; from the modal displacements over the whole deck")


# -- LM71 x Phi (static) ----------------------------------------------------------------------
def dynamic_factor_phi(length: float, maintenance: str = "standard") -> float:
    """EN 1991-2 6.4.5.2: Phi_2 (carefully maintained) or Phi_3 (standard) track."""
    r = math.sqrt(length) - 0.2
    if maintenance == "careful":
        return min(max(1.44 / r + 0.82, 1.0), 1.67)
    if maintenance == "standard":
        return min(max(2.16 / r + 0.73, 1.0), 2.0)
    raise ValueError(f"maintenance must be 'careful' or 'standard', got {maintenance!r}")


def _l_phi(m) -> tuple[float, str]:
    """Determinant length of a member (EN 1991-2 Table 6.2): the span of a simply supported
    member; k L_m for a continuous girder of n spans, k = 1.2, 1.3, 1.4, 1.5 for n = 2, 3, 4,
    >= 5."""
    n = m.continuous_spans
    if n <= 1:
        return m.length, f"L_Phi = {m.length:g} m (span)"
    k = {2: 1.2, 3: 1.3, 4: 1.4}.get(n, 1.5)
    lm = m.length / n
    return k * lm, f"L_Phi = {k:g} x {lm:g} m (continuous, {n} spans)"


def lm71_extreme(influence: np.ndarray, h: float, *, signs=(1.0, -1.0)) -> tuple:
    """Largest effect of LM71 (unfactored) on each row of an influence matrix.

    ``influence`` (n_effects, n_x): effect of a unit downward force at points h [m] apart along
    the track, zero off the deck (the grid must reach a group length beyond each deck end).
    Returns (value (n_effects,), index of the group's start (n_effects,), sign) for the largest
    of the effect and (with sign -1) of its opposite.
    """
    lm = LM71
    span_n = int(round((2 * lm["clear_m"] + (lm["axles"] - 1) * lm["spacing_m"]) / h))
    offs = [int(round((lm["clear_m"] + j * lm["spacing_m"]) / h)) for j in range(lm["axles"])]
    best_v = np.full(influence.shape[0], -np.inf)
    best_i = np.zeros(influence.shape[0], int)
    best_s = np.ones(influence.shape[0])
    idx = np.arange(influence.shape[1] - span_n)
    for s in signs:
        g = s * influence
        pos = np.maximum(g, 0.0)
        c = np.concatenate([np.zeros((g.shape[0], 1)),
                            np.cumsum(0.5 * (pos[:, 1:] + pos[:, :-1]) * h, axis=1)], axis=1)
        udl = lm["udl_N_per_m"] * (c[:, -1:] - (c[:, idx + span_n] - c[:, idx]))
        axles = lm["axle_N"] * sum(g[:, idx + o] for o in offs)
        eff = udl + axles
        i = np.argmax(eff, axis=1)
        v = eff[np.arange(eff.shape[0]), i]
        better = v > best_v
        best_v[better], best_i[better], best_s[better] = v[better], idx[i[better]], s
    return best_v, best_i, best_s


def _load_grid(deck: Deck, h: float) -> np.ndarray:
    x0, x1 = deck.x_range
    reach = 2 * LM71["clear_m"] + (LM71["axles"] - 1) * LM71["spacing_m"] + h
    return np.arange(x0 - reach, x1 + reach + 0.5 * h, h)


def _influence(deck: Deck, effect: np.ndarray, loaded, xl: np.ndarray) -> np.ndarray:
    """(n_effects, n_loads): effect per unit downward force on track ``loaded`` at xl, from the
    static modal response q_j = Q_j / omega_j^2 (Q_j = -phi_j(xl) for a unit downward force)."""
    return -(effect.T / deck.omega2) @ loaded.shapes(xl, "z")


# The LM71 cases are static: the same for every case of a sweep over speeds or irregularity
# seeds on one bridge, and most of a case's checks' time.  They are kept per process, keyed by
# the content of the deck (frequencies, mode shapes along each track, eccentricities) and of
# the effect, so that a new results file of the same bridge finds them.
_STATIC: dict = {}
_DECK_KEYS: dict = {}


def _deck_key(deck: Deck) -> str:
    import hashlib

    hit = _DECK_KEYS.get(id(deck))
    if hit is not None and hit[0] is deck:
        return hit[1]
    h = hashlib.sha1(np.ascontiguousarray(deck.frequencies, float).tobytes())
    for name in sorted(deck.tracks):
        t = deck.tracks[name]
        h.update(f"{name}:{t.eccentricity!r}:{t.height!r}:{t.line.digest}".encode())
    if len(_DECK_KEYS) > 64:
        _DECK_KEYS.clear()
    _DECK_KEYS[id(deck)] = (deck, h.hexdigest())
    return _DECK_KEYS[id(deck)][1]


def _lm71_static(deck: Deck, effect: np.ndarray, loaded, xl: np.ndarray, h: float,
                 signs=(1.0, -1.0)) -> tuple:
    """:func:`lm71_extreme` of :func:`_influence` (the same result), kept for the next call
    with the same deck, effect, loaded track and load grid."""
    import hashlib

    effect = np.ascontiguousarray(effect, float)
    key = (loaded.name, effect.shape, hashlib.sha1(effect.tobytes()).hexdigest(),
           float(xl[0]), float(xl[-1]), len(xl), float(h), tuple(float(s) for s in signs))
    return _kept(deck, key, lambda: lm71_extreme(_influence(deck, effect, loaded, xl), h,
                                                 signs=signs))


def _phi(deck: Deck, maintenance: str, members=None) -> tuple[float, str]:
    vals = [(dynamic_factor_phi(_l_phi(m)[0], maintenance), _l_phi(m)[1])
            for m in (members or deck.members)]
    phi, how = max(vals)
    name = "Phi_2" if maintenance == "careful" else "Phi_3"
    return phi, f"{name} = {phi:.3f} ({how})"


def lm71_twist(result, deck: Deck, *, speed_kmh: float | None = None, gauge: float = 1.435,
               base: float = 3.0, alpha: float = 1.0, maintenance: str = "standard",
               h: float = 0.1, step: float = 0.25) -> CheckRow:
    """Deck twist over 3 m under LM71 x Phi x alpha, static, each track loaded in turn
    (EN 1990 A2.4.4.2.2); Phi of the shortest determinant length (the largest)."""
    _torsion_in(result, deck, run=False)
    xl = _load_grid(deck, h)
    phi, phi_how = _phi(deck, maintenance)
    best = None
    for tr in deck.tracks.values():
        xw = _twist_windows(tr, base, step)
        made: dict = {}  # the twist shapes, evaluated once if a loaded track is not kept

        def effect(tr=tr, xw=xw, made=made):
            if "e" not in made:
                made["e"] = _twist_shapes(tr, xw, base, gauge)
            return made["e"]

        for loaded in deck.tracks.values():
            key = ("lm71 twist", tr.name, loaded.name, float(base), float(gauge), float(step),
                   float(h))
            v, i = _kept(deck, key, lambda loaded=loaded, effect=effect:
                         _lm71_static(deck, effect(), loaded, xl, h)[:2])
            j = int(np.argmax(v))
            if best is None or v[j] > best[0]:
                best = (float(v[j]), tr.name, float(xw[j]), loaded.name, float(xl[i[j]]))
    val, track, x, loaded, xg = best
    lim, vtxt, _ = _speed_limit(result, speed_kmh)
    return make_row(
        "deck twist over 3 m, LM71 x Phi", val * phi * alpha, lim, "m",
        where=f"track {track}, x = {x:.2f}-{x + base:.2f} m; LM71 on track {loaded}, axles "
              f"from x = {xg + LM71['clear_m']:.1f} m",
        source=f"EN 1990 A2.4.4.2.2, {vtxt}; load EN 1991-2 6.3.2 x {phi_how}, "
               f"alpha = {alpha:g}",
        note=f"static, from the {deck.frequencies.size} modes of the run (q = Q/omega^2); one "
             f"track loaded at a time; gauge s = {gauge:g} m")


def _kept(deck: Deck, key: tuple, compute):
    """compute() of a static case on the deck, kept with the static cases under the deck's
    content and ``key`` for the next call: a tuple, its arrays returned as copies."""
    key = (_deck_key(deck), *key)
    hit = _STATIC.get(key)
    if hit is None:
        if len(_STATIC) > 512:
            _STATIC.clear()
        hit = _STATIC[key] = tuple(compute())
    return tuple(np.array(a, copy=True) if isinstance(a, np.ndarray) else a for a in hit)


def _lm71_deflection(deck: Deck, m, h: float, step: float):
    """Largest downward rail deflection of member m under unfactored LM71 on its own track
    (track, x, value [m]); kept with the static cases (the same for the vertical deflection
    and the comfort deflection, and for every case on one bridge)."""
    def compute():
        xl = _load_grid(deck, h)
        x = _member_points(m, step)
        best = None
        for tr in deck.tracks.values():
            v, _, _ = _lm71_static(deck, -tr.shapes(x, "z"), tr, xl, h, signs=(1.0,))
            j = int(np.argmax(v))
            if best is None or v[j] > best[2]:
                best = (tr.name, float(x[j]), float(v[j]))
        return best

    return _kept(deck, ("deflection", float(m.x0), float(m.x1), float(h), float(step)),
                 compute)


def vertical_deflection(result, deck: Deck, *, alpha: float = 1.0,
                        maintenance: str = "standard", h: float = 0.1,
                        step: float = 0.25) -> CheckRow:
    """Largest vertical deflection along any track under LM71 x Phi x alpha vs L/600
    (EN 1990 A2.4.4.2.3), each member against its own span; utilisation governs."""
    best = None
    for m in deck.members:
        phi, how = _phi(deck, maintenance, [m])
        tr, x, d = _lm71_deflection(deck, m, h, step)
        cand = (d * phi * alpha / (m.length / 600.0), d * phi * alpha, m.length / 600.0, m, tr,
                x, how)
        best = cand if best is None or cand[0] > best[0] else best
    _, val, lim, m, tr, x, how = best
    return make_row("vertical deflection, LM71 x Phi", val, lim, "m",
                    where=f"track {tr}, x = {x:.2f} m ({m.name})",
                    source=f"EN 1990 A2.4.4.2.3: L/600; load EN 1991-2 6.3.2 x {how}, "
                           f"alpha = {alpha:g}",
                    note="static, from the modes of the run; each track loaded in turn")


def passenger_comfort_deflection(result, deck: Deck, *, l_over_delta: float | None = None,
                                 maintenance: str = "standard", h: float = 0.1,
                                 step: float = 0.25) -> CheckRow:
    """Deflection-based comfort criterion of EN 1990 A2.4.4.3.2: delta under LM71 x Phi
    (alpha = 1) against L/delta read from Figure A2.3 for the span and speed (given by the
    user: the figure's curves are not held by vbi3d)."""
    rows = []
    for m in deck.members:
        phi, how = _phi(deck, maintenance, [m])
        tr, x, d = _lm71_deflection(deck, m, h, step)
        rows.append((d * phi, m, tr, x, how))
    d, m, tr, x, how = max(rows, key=lambda r: r[0] / r[1].length)
    if l_over_delta is None:
        raise NotEvaluated(
            f"the limit L/delta of EN 1990 A2.4.4.3.2 Figure A2.3 (for the span, the speed, the "
            f"number of spans and the comfort level) is not held by vbi3d: read it from the "
            f"figure and give it (--l-over-delta); here delta = {1e3 * d:.3g} mm, L/delta = "
            f"{m.length / d:.0f} ({m.name}, LM71 x {how})")
    return make_row("comfort deflection delta (LM71 x Phi)", d, m.length / l_over_delta, "m",
                    where=f"track {tr}, x = {x:.2f} m ({m.name})",
                    source=f"EN 1990 A2.4.4.3.2, L/delta = {l_over_delta:g} from Figure A2.3 "
                           "(user)",
                    note=f"static, {how}, alpha = 1")


def end_rotation(result, deck: Deck, *, limit: float | None = None,
                 maintenance: str = "standard", alpha: float = 1.0, h: float = 0.1) -> CheckRow:
    """Rotation of the deck ends (about y, the slope of the rail) under LM71 x Phi x alpha.

    EN 1990 A2.4.4.2.3 refers to EN 1991-2 6.5.4 for the limits at deck ends and
    expansion joints; they depend on the track and the joint and are not held by vbi3d:
    give ``limit`` [rad] to evaluate the check."""
    xl = _load_grid(deck, h)
    best = None
    for m in deck.members:
        phi, how = _phi(deck, maintenance, [m])
        ends = np.array([m.x0 + 1e-9 * m.length, m.x1 - 1e-9 * m.length])
        for tr in deck.tracks.values():
            eff = tr.shapes(ends, "z", 1)
            v, _, _ = _lm71_static(deck, eff, tr, xl, h)
            j = int(np.argmax(v))
            cand = (float(v[j]) * phi * alpha, tr.name, float(ends[j]), m, how)
            best = cand if best is None or cand[0] > best[0] else best
    val, tr, x, m, how = best
    if limit is None:
        raise NotEvaluated(f"the end-rotation limits of EN 1991-2 6.5.4 (EN 1990 A2.4.4.2.3) "
                           f"depend on the track and the expansion joint and are not held "
                           f"by vbi3d; give --end-rotation-limit; here theta = {1e3 * val:.3g} "
                           f"mrad at x = {x:.2f} m, track {tr} (LM71 x {how})")
    return make_row("deck end rotation, LM71 x Phi", val, limit, "rad",
                    where=f"track {tr}, x = {x:.2f} m ({m.name})",
                    source="EN 1990 A2.4.4.2.3, EN 1991-2 6.5.4; limit given by the user",
                    note=f"static, {how}, alpha = {alpha:g}")


def lateral_frequency(result, deck: Deck, *, limit: float = 1.2) -> CheckRow:
    """First lateral natural frequency of each member >= 1.2 Hz (EN 1990 A2.4.4.2.4)."""
    if str(result.attrs.get("dimension", "3d")) == "2d":
        raise NotEvaluated("a 2D run: the lateral modes are not in the model")
    if not any(t == "lateral" for t in deck.types):
        raise NotEvaluated("no mode of the run is typed lateral (imported modes without types, "
                           "or a model without lateral freedom)")
    top = float(deck.frequencies.max())
    vals = [(m.lateral_hz if math.isfinite(m.lateral_hz) else top, m) for m in deck.members]
    f, m = min(vals, key=lambda v: v[0])
    note = "" if math.isfinite(m.lateral_hz) else (f"no lateral mode of {m.name} below "
                                                    f"{top:.4g} Hz: the value is a lower bound")
    return make_row("first lateral frequency f_h0", f, limit, "Hz", where=m.name,
                    source="EN 1990 A2.4.4.2.4", note=note, bound="lower")


#: EN 1991-2 6.5.2: characteristic nosing force Q_sk [N] (x alpha), horizontal at the top of
#: the rail, perpendicular to the track
NOSING_FORCE_N = 100e3
#: EN 1990 A2.4.4.2.4, Table A2.8 by speed: (upper speed [km/h], max horizontal rotation alpha
#: [rad], min radius r [m] of a single deck, of a multi-deck bridge)
HORIZONTAL_LIMITS = ((120.0, 0.0035, 1700.0, 3500.0), (200.0, 0.0020, 6000.0, 9500.0),
                     (math.inf, 0.0015, 14000.0, 17500.0))


def horizontal_limits(speed_kmh: float, decks: str = "single") -> tuple[float, float]:
    """EN 1990 Table A2.8 for a speed [km/h]: (max horizontal rotation [rad], min radius [m])
    of a ``"single"`` deck or a ``"multi"``-deck bridge."""
    if decks not in ("single", "multi"):
        raise ValueError(f"decks must be 'single' or 'multi', got {decks!r}")
    for v, a, r1, r2 in HORIZONTAL_LIMITS:
        if speed_kmh <= v:
            return a, (r1 if decks == "single" else r2)
    return HORIZONTAL_LIMITS[-1][1], HORIZONTAL_LIMITS[-1][3 if decks == "multi" else 2]


def _lateral_in(result, deck: Deck) -> None:
    """Raise NotEvaluated where the lateral deformation cannot be seen."""
    if str(result.attrs.get("dimension", "3d")) == "2d":
        raise NotEvaluated("a 2D run: the lateral modes are not in the model")
    if not any(np.any(t.line.coef["y"]) or (t.height and np.any(t.line.coef["rx"]))
               for t in deck.tracks.values()):
        raise NotEvaluated("the modes of the run move no track laterally (y is zero along "
                           "every track)")


def _trapezoid(x: np.ndarray) -> np.ndarray:
    w = np.zeros_like(x)
    d = np.diff(x)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return w


def lateral_static(deck: Deck, x, *, track=None, point_N: float = 0.0,
                   at_m: float | None = None, line_N_per_m: float = 0.0,
                   derivative: int = 0, h: float = 0.1) -> np.ndarray:
    """Static lateral displacement [m] (``derivative=1``: plan slope [rad]) at rail level of
    ``track`` (default the first) at x [m], from every mode of the deck (q_j = Q_j / omega_j^2),
    under a horizontal force ``point_N`` [N] at ``at_m`` [m] and a uniform ``line_N_per_m``
    [N/m] over the whole deck, both at the rail level of the same track, along +y."""
    tr = deck.tracks[track] if track is not None else next(iter(deck.tracks.values()))
    forces = np.zeros(deck.frequencies.size)
    if point_N:
        forces += point_N * tr.shapes(np.array([float(at_m)]), "y")[:, 0]
    if line_N_per_m:
        xl = grid(*deck.x_range, h)
        forces += line_N_per_m * (tr.shapes(xl, "y") @ _trapezoid(xl))
    return (forces / deck.omega2) @ tr.shapes(np.atleast_1d(np.asarray(x, float)), "y",
                                              derivative)


def _lateral_effect(deck: Deck, effect: np.ndarray, loaded, h: float) -> tuple:
    """Per effect (rows of ``effect.T``, per unit lateral modal coordinate): the largest |effect|
    of a unit horizontal force on track ``loaded`` anywhere on the deck, and the effect of a
    unit uniform horizontal load over the whole deck; kept for the next call (see _STATIC)."""
    import hashlib

    effect = np.ascontiguousarray(effect, float)

    def compute():
        xl = grid(*deck.x_range, h)
        infl = (effect.T / deck.omega2) @ loaded.shapes(xl, "y")
        return np.abs(infl).max(axis=1), infl @ _trapezoid(xl)

    key = ("lateral", loaded.name, effect.shape, hashlib.sha1(effect.tobytes()).hexdigest(),
           float(h))
    return _kept(deck, key, compute)


def _member_ends(deck: Deck) -> list:
    """Where the plan angle is checked: (x [m], member before or None, member after or None);
    at a joint of two members, the change of angle between the two decks."""
    ms = sorted(deck.members, key=lambda m: m.x0)
    out = [(ms[0].x0, None, ms[0])]
    for a, b in zip(ms[:-1], ms[1:], strict=True):
        if abs(b.x0 - a.x1) <= 1e-6 * max(a.length, b.length):
            out.append((a.x1, a, b))
        else:
            out += [(a.x1, a, None), (b.x0, None, b)]
    out.append((ms[-1].x1, ms[-1], None))
    return out


def _from_chord(tr, m, x: np.ndarray) -> np.ndarray:
    """Lateral shapes at the points x of member m less their chord between its ends."""
    ph = tr.shapes(x, "y")
    t = (x - m.x0) / m.length
    return ph - (np.outer(ph[:, 0], 1 - t) + np.outer(ph[:, -1], t))


def _slope_shapes(tr, x: float, before, after) -> np.ndarray:
    """Plan angle after the point less the angle before it (modes,): one deck's end angle at
    an abutment, the change of angle between two decks at a joint."""
    s = np.zeros(tr.line.coef["y"].shape[0])
    if after is not None:
        s += tr.shapes(np.array([x + 1e-9 * after.length]), "y", 1)[:, 0]
    if before is not None:
        s -= tr.shapes(np.array([x - 1e-9 * before.length]), "y", 1)[:, 0]
    return s


def lateral_deformation(result, deck: Deck, *, speed_kmh: float | None = None,
                        alpha: float = 1.0, lateral_load_N_per_m: float | None = None,
                        decks: str = "single", h: float = 0.1, step: float = 0.25) -> list:
    """Horizontal rotation and radius of the deck (EN 1990 A2.4.4.2.4, Table A2.8), static.

    Load: the nosing force Q_sk = 100 kN x ``alpha`` of EN 1991-2 6.5.2, horizontal at the top
    of the rail, perpendicular to the track, at the most unfavourable position along the deck,
    one track loaded at a time, plus (when given) a uniform horizontal ``lateral_load_N_per_m``
    [N/m] over the whole deck along the same track, in the same direction (wind on the deck and
    train, centrifugal force: the user's sum).  The response is static, from every mode of the
    run (q_j = Q_j / omega_j^2), at rail level of every track:

    * alpha [rad]: the plan angle of the track at each deck end, and at a joint of two members
      the change of angle between the two decks;
    * r = L^2 / (8 delta_h) [m], delta_h the largest horizontal deflection of a member from the
      chord between its ends, L the member's length; limit for a ``decks = "single"`` deck or a
      ``"multi"``-deck bridge.

    Returns two rows (rotation: upper bound; radius: lower bound).  Wind, centrifugal force and
    temperature are not included unless given as the line load.
    """
    _lateral_in(result, deck)
    if lateral_load_N_per_m is not None and not 0 <= lateral_load_N_per_m < math.inf:
        raise ValueError(f"lateral_load_N_per_m must be >= 0 [N/m], got {lateral_load_N_per_m}")
    qn = NOSING_FORCE_N * alpha
    ql = float(lateral_load_N_per_m or 0.0)
    radius, rot = None, None
    for tr in deck.tracks.values():
        for m in deck.members:
            x = _member_points(m, step)
            for loaded in deck.tracks.values():
                key = ("lateral member", tr.name, loaded.name, float(m.x0), float(m.x1),
                       float(step), float(h))
                worst, line = _kept(deck, key, lambda tr=tr, m=m, x=x, loaded=loaded:
                                    _lateral_effect(deck, _from_chord(tr, m, x), loaded, h))
                d = qn * worst + abs(ql * line)
                j = int(np.argmax(d))
                r = m.length ** 2 / (8 * d[j]) if d[j] > 0 else math.inf
                if radius is None or r < radius[0]:
                    radius = (r, float(d[j]), tr.name, float(x[j]), m, loaded.name)
        for x, before, after in _member_ends(deck):
            for loaded in deck.tracks.values():
                key = ("lateral end", tr.name, loaded.name, float(x),
                       before and (before.x0, before.x1), after and (after.x0, after.x1),
                       float(h))
                worst, line = _kept(deck, key, lambda tr=tr, x=x, b=before, a=after,
                                    loaded=loaded: _lateral_effect(
                                        deck, _slope_shapes(tr, x, b, a)[:, None], loaded, h))
                a = float(qn * worst[0] + abs(ql * line[0]))
                where = (f"joint of {before.name} and {after.name}" if before and after else
                         f"end of {(before or after).name}")
                if rot is None or a > rot[0]:
                    rot = (a, tr.name, x, where, loaded.name)
    if not math.isfinite(radius[0]):
        raise NotEvaluated("the modes of the run give no horizontal deflection of the deck "
                           "under the nosing force")
    v = train_speed_kmh(result) if speed_kmh is None else speed_kmh
    vtxt = "speed unknown: V > 200 km/h assumed" if v is None else f"V = {v:g} km/h"
    a_lim, r_lim = horizontal_limits(math.inf if v is None else v, decks)
    loads = (f"nosing force {qn / 1e3:g} kN (EN 1991-2 6.5.2, {NOSING_FORCE_N / 1e3:g} kN x "
             f"alpha = {alpha:g}) at the worst position")
    loads += (f" + a uniform {ql / 1e3:g} kN/m over the deck (given)" if ql else "")
    n_lat = sum(t == "lateral" for t in deck.types)
    common = (f"static, from the {deck.frequencies.size} modes of the run, {n_lat} of them typed "
              "lateral (q = Q/omega^2); "
              f"loads: {loads}, one track loaded at a time, at rail level; wind, centrifugal "
              "force and temperature are not included"
              + (" except as the given line load" if ql else "") + "; " + _run_lateral(result,
                                                                                       deck))
    src = f"EN 1990 A2.4.4.2.4, Table A2.8, {vtxt}"
    a, track, x, where, loaded = rot
    r, d, rtrack, rx, m, rloaded = radius
    return [
        make_row("deck horizontal rotation", a, a_lim, "rad",
                 where=f"track {track}, x = {x:.2f} m ({where}); load on track {loaded}",
                 source=src, note="plan angle of the track at each deck end, change of angle "
                                  "between the decks at a joint; " + common),
        make_row("deck horizontal radius", r, r_lim, "m",
                 where=f"track {rtrack}, {m.name}, delta_h = {1e3 * d:.3g} mm at x = "
                       f"{rx:.2f} m; load on track {rloaded}",
                 source=f"{src}, {'single deck' if decks == 'single' else 'multi-deck bridge'}",
                 note="r = L^2/(8 delta_h), delta_h from the chord of the member; " + common,
                 bound="lower"),
    ]


def _run_lateral(result, deck: Deck) -> str:
    """The run's own largest lateral deflection along the tracks, for comparison."""
    q = result.data.get("bridge", {}).get("modal", {}).get("q")
    if q is None or not np.size(q):
        return "the run's lateral deflection is not in the file"
    q = np.asarray(q, float)
    best = None
    for m in deck.members:
        x = _member_points(m, 0.5)
        for tr in deck.tracks.values():
            d = 0.0
            if q.shape[0]:
                d = _peak(q, tr.blocks(x, "y"),
                          lambda sl, modes, tr=tr, x=x: tr.shapes(x[sl], "y", modes=modes))[0]
            best = (d, m, tr.name) if best is None or d > best[0] else best
    d, m, tr = best
    return f"the run's own largest lateral deflection: {1e3 * d:.3g} mm (track {tr}, {m.name})"


# -- dynamic factor ---------------------------------------------------------------------------
def annex_c_factors(speed_ms: float, length: float, n0: float) -> tuple[float, float]:
    """EN 1991-2 Annex C: phi' = K/(1 - K + K^4) (K < 0.76, else 1.325), K = v/(2 L n0), and
    phi'' = a/100 [56 exp(-(L/10)^2) + 50 (L n0/80 - 1) exp(-(L/20)^2)] >= 0, a = min(v/22, 1)
    (v in m/s, L = L_Phi in m, n0 in Hz)."""
    k = speed_ms / (2 * length * n0)
    phi1 = k / (1 - k + k**4) if k < 0.76 else 1.325
    a = min(speed_ms / 22.0, 1.0)
    phi2 = a / 100 * (56 * math.exp(-((length / 10) ** 2))
                      + 50 * (length * n0 / 80 - 1) * math.exp(-((length / 20) ** 2)))
    return phi1, max(phi2, 0.0)


def _wheel_tracks(result, deck: Deck) -> list:
    """The track of every wheel, from its train's name (the first part of the wheel name)."""
    from vbi3d.post.deck_model import _scenario

    trains = _scenario(result).get("train", [])
    names = list(deck.tracks)
    by_train = {t.get("name", f"train{i + 1}"): t.get("track", names[0])
                for i, t in enumerate(trains)}
    out = []
    for w in result.data["contact"]["wheel_names"]:
        train = re.split(r"[/.]", str(w), maxsplit=1)[0]
        out.append(by_train.get(train, names[0] if len(names) == 1 else None))
    return out


def dynamic_factor(result, deck: Deck, *, maintenance: str = "standard",
                   spacing: float = 0.05) -> CheckRow:
    """The run's dynamic enhancement of the mid-span deflection against LM71 x Phi
    (EN 1991-2 6.4.6.5 (3)): (1 + phi'_dyn + phi''/2) y_stat <= Phi y_LM71, at the middle of
    every member on the loaded track, with 1 + phi'_dyn = max|y_dyn| / max|y_stat| of the run
    and y_stat from the same train's static wheel loads moving over the deck.  phi''/2 (EN
    1991-2 Annex C) is added for a run on a smooth track (its irregularity is in y_dyn
    otherwise).  A failure means the dynamic effects, not LM71 x Phi, govern the design."""
    c = result.data.get("contact", {}) or {}
    if "x" not in c or "static_vertical" not in c:
        raise NotEvaluated("the results file has no wheel positions and static loads")
    v = train_speed_kmh(result)
    if not v:
        raise NotEvaluated("the train speed is not in the results file")
    tracks = _wheel_tracks(result, deck)
    q = _modal(result, "q")
    xw, q0 = np.asarray(c["x"], float), np.asarray(c["static_vertical"], float)
    smooth = not _scenario_has_irregularity(result)
    xl = _load_grid(deck, 0.1)
    xg = np.arange(deck.x_range[0] - 1.0, deck.x_range[1] + 1.0 + spacing / 2, spacing)
    wheels = {name: _WheelPaths(xw, [j for j, t in enumerate(tracks) if t == name])
              for name in set(tracks) - {None}}
    best = None
    for m in deck.members:
        x_mid = np.array([0.5 * (m.x0 + m.x1)])
        phi, how = _phi(deck, maintenance, [m])
        n0 = m.vertical_hz[0] if m.vertical_hz else float(deck.frequencies[0])
        p1, p2 = annex_c_factors(v / 3.6, _l_phi(m)[0], n0)
        for name in wheels:
            tr = deck.tracks[name]
            sh = tr.shapes(x_mid, "z")[:, 0]
            on = np.flatnonzero(sh)  # the modes seen at mid-span: the others add exact zeros
            y_dyn = float(np.max(np.abs(q[:, on] @ sh[on])))
            # static wheel loads on the output's influence line (zero off the deck, and where
            # none of the modes seen at mid-span moves)
            line = np.zeros(xg.size)
            ext = tr.line.extent(on, ("z", "rx")) if on.size else None
            if ext is not None:
                inside = (xg >= ext[0]) & (xg <= ext[1])
                line[inside] = -(sh[on] / deck.omega2[on]) @ tr.shapes(xg[inside], "z",
                                                                        modes=on)
            y_st = float(np.max(np.abs(wheels[name].static(xg, line, q0))))
            if y_st <= 0:
                continue
            lm71, _, _ = _lm71_static(deck, -sh[:, None], tr, xl, 0.1, signs=(1.0,))
            factor = y_dyn / y_st + (0.5 * p2 if smooth else 0.0)
            cand = (factor * y_st / (phi * lm71[0]), factor * y_st, phi * lm71[0], m, name,
                    y_dyn / y_st - 1, p1, p2, how, factor)
            best = cand if best is None or cand[0] > best[0] else best
    if best is None:
        raise NotEvaluated("no train on a track of the deck")
    _, val, lim, m, name, phid, p1, p2, how, factor = best
    return make_row(
        "dynamic effect vs LM71 x Phi", val, lim, "m",
        where=f"track {name}, mid-span of {m.name}",
        source="EN 1991-2 6.4.6.5 (3): (1 + phi'_dyn + phi''/2) x real train <= Phi x LM71; "
               f"{how}",
        note=(f"phi'_dyn = {phid:.3f} of the run (EN 1991-2 Annex C phi' = {p1:.3f}, valid up to "
              f"200 km/h); phi'' = {p2:.3f} " + ("added as phi''/2 (smooth track)" if smooth else
                                                 "not added: the run's irregularity is in "
                                                 "phi'_dyn") + f"; factor {factor:.3f}; a "
              "failure means the dynamic analysis, not LM71 x Phi, governs the design"))


class _WheelPaths:
    """The positions x (steps, wheels) of some wheels, for sums over them of a function of x
    that is zero outside an interval: each wheel moves along the track (monotonic x), so the
    steps it spends inside are one run, found by bisection."""

    def __init__(self, x: np.ndarray, cols: list):
        x = np.asarray(x, float)
        whole = len(cols) == x.shape[1] and np.array_equal(cols, np.arange(x.shape[1]))
        self.x = np.ascontiguousarray(x if whole else np.take(x, cols, axis=1))
        self.cols = np.asarray(cols, int)
        up = (self.x[1:] >= self.x[:-1]).all(axis=0)
        self.down = np.zeros_like(up)
        if not up.all():
            rest = np.flatnonzero(~up)
            self.down[rest] = (self.x[1:, rest] <= self.x[:-1, rest]).all(axis=0)
        self.other = ~up & ~self.down  # not monotonic: every step

    def _runs(self, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
        """Each wheel's steps a <= k < b with lo < x < hi (every step where not monotonic)."""
        n = self.x.shape[0]
        a = _bisect(self.x, lo, self.down, right=True)
        b = _bisect(self.x, hi, self.down, right=False)
        a[self.down], b[self.down] = n - b[self.down], n - a[self.down]
        a[self.other], b[self.other] = 0, n
        return a, np.maximum(b, a)

    def static(self, xg: np.ndarray, line: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """sum_w q0_w line(x_w(t)) (steps,), line linear between the points xg and zero
        outside them (np.interp), from the steps where line(x_w) may be non-zero only."""
        n, w = self.x.shape
        nz = np.flatnonzero(line)
        if not nz.size:
            return np.zeros(n)
        # line(x) = 0 exactly for x <= lo and for x >= hi
        a, b = self._runs(xg[max(nz[0] - 1, 0)], xg[min(nz[-1] + 1, xg.size - 1)])
        size = b - a
        steps = np.arange(int(size.sum())) + np.repeat(a - (np.cumsum(size) - size), size)
        flat = steps * w + np.repeat(np.arange(w), size)
        vals = np.interp(np.take(self.x, flat), xg, line, left=0.0, right=0.0)
        vals *= np.repeat(q0[self.cols], size)
        return np.bincount(steps, weights=vals, minlength=n)


def _bisect(x: np.ndarray, v: float, reverse: np.ndarray, *, right: bool) -> np.ndarray:
    """np.searchsorted(column, v, "right" or "left") of every column of ``x`` (steps, wheels),
    each rising, or falling where ``reverse`` (then of the column read backwards)."""
    n = x.shape[0]
    lo, hi = np.zeros(x.shape[1], int), np.full(x.shape[1], n)
    idx = np.arange(x.shape[1])
    while True:
        open_ = lo < hi
        if not open_.any():
            return lo
        mid = (lo + hi) // 2
        at = np.minimum(mid, n - 1)
        val = x[np.where(reverse, n - 1 - at, at), idx]
        after = (val <= v) if right else (val < v)  # v lies after mid
        lo = np.where(open_ & after, mid + 1, lo)
        hi = np.where(open_ & ~after, mid, hi)


def lm71_midspan_deflections(deck: Deck, *, maintenance: str = "standard",
                             tracks=None) -> list:
    """Phi x LM71 (alpha = 1) deflection [m] at rail level at the mid-span of every member on
    each of ``tracks`` (default all): [(member, track, value)] — the limits of
    :func:`dynamic_factor` for a study whose cases are not kept."""
    xl = _load_grid(deck, 0.1)
    out = []
    for m in deck.members:
        phi, _ = _phi(deck, maintenance, [m])
        x_mid = np.array([0.5 * (m.x0 + m.x1)])
        for name in tracks or deck.tracks:
            tr = deck.tracks[name]
            sh = tr.shapes(x_mid, "z")
            v, _, _ = _lm71_static(deck, -sh, tr, xl, 0.1, signs=(1.0,))
            out.append((m, name, float(phi * v[0])))
    return out


def _scenario_has_irregularity(result) -> bool:
    from vbi3d.post.deck_model import _scenario

    sc = _scenario(result)
    return bool(sc.get("irregularity")) or any(t.get("irregularity") for t in sc.get("track", []))


def dynamic_effect_limit(sc) -> tuple[float, str] | None:
    """Phi_3 x LM71 at mid-span [m], the smallest over the members and the trains' tracks of
    scenario ``sc``, and its label: the limit of a sweep's dynamic-effect column (EN 1991-2
    6.4.6.5 (3); conservative where members differ), or None (``sc`` None or a reason it is
    not known, or a bridge the deck model cannot describe)."""
    if sc is None or isinstance(sc, str):
        return None
    from vbi3d.post.deck_model import deck_of_scenario

    try:
        deck = deck_of_scenario(sc)
        used = sorted({r.track for r in sc.runs if r.track in deck.tracks}) or None
        m, track, v = min(lm71_midspan_deflections(deck, tracks=used), key=lambda t: t[2])
    except Exception:  # a bridge the deck model cannot describe: no limit
        return None
    return v, f"Phi_3 x LM71 at mid-span of {m.name}, track {track}, EN 1991-2 6.4.6.5 (3)"
