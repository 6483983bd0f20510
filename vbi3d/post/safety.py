"""Running safety on the wheel-rail forces of a run: Y/Q, sum Y, dQ/Q0, wheel lift.

Q is the wheel load on the rail (``contact/vertical``, + down), Q0 the static wheel load, Y the
lateral force on the rail (``contact/lateral``, 3D runs), P0 the static axle load.  Sliding means
are taken over a length of track (window = length / V in time) on complete windows only.
Limits and sources: ``docs/checks.md``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from vbi3d.post.signals import sample_rate, time_label, train_speed_kmh
from vbi3d.post.verdict import CheckRow, NotEvaluated, make_row

__all__ = ["derailment_quotient", "lateral_axle_force", "minimum_wheel_load", "nadal_limit",
           "sliding_mean", "wheel_lift", "wheel_unloading"]


def nadal_limit(flange_angle_deg: float = 70.0, friction: float = 0.36) -> float:
    """Nadal's flange-climbing limit (Y/Q)_lim = (tan g - mu) / (1 + mu tan g) [-]."""
    tg = math.tan(math.radians(flange_angle_deg))
    return (tg - friction) / (1.0 + friction * tg)


_t = time_label
_fs = sample_rate


def _wheels(result, lateral: bool = True):
    """Q (n, w), Q0 (w,), names and Y (n, w) in the same order (None in 2D, or without
    ``lateral``)."""
    if result.attrs.get("interaction") == "moving-load":
        raise NotEvaluated("a moving-load run: the wheel forces are the static axle loads")
    c = result.data.get("contact", {}) or {}
    if "vertical" not in c or not np.size(c["vertical"]):
        raise NotEvaluated("the results file has no wheel loads (contact/vertical)")
    q = np.asarray(c["vertical"], float)
    q0 = np.asarray(c.get("static_vertical", np.full(q.shape[1], np.nan)), float)
    names = [str(n) for n in c.get("wheel_names", [f"wheel{i + 1}" for i in range(q.shape[1])])]
    y = None
    if lateral and "lateral" in c and np.size(c["lateral"]) and "lateral_names" in c:
        lat = np.asarray(c["lateral"], float)
        index = {str(n): i for i, n in enumerate(c["lateral_names"])}
        cols = [index.get(n[:-2] + ".y") if n.endswith(".z") else None for n in names]
        has = [j for j, i in enumerate(cols) if i is not None]
        if len(has) == len(cols):  # every wheel's lateral force: one gather
            y = np.take(lat, cols, axis=1)
        elif has:
            y = np.full_like(q, np.nan)
            y[:, has] = np.take(lat, [cols[j] for j in has], axis=1)
    return q, q0, names, y


def sliding_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Mean over n consecutive steps along axis 0, complete windows only, each value placed
    at its window's centre (the ends, where no complete window fits, hold the nearest one)."""
    x = np.asarray(x, float)
    if n <= 1 or x.shape[0] < n:
        return x
    c = np.empty((x.shape[0] + 1,) + x.shape[1:])
    c[0] = 0.0
    np.cumsum(x, axis=0, out=c[1:])
    lead, k = (n - 1) // 2, x.shape[0] - n + 1  # k complete windows
    out = np.empty_like(c[1:])
    m = out[lead:lead + k]
    np.subtract(c[n:], c[:-n], out=m)
    m /= n
    out[:lead] = m[0]
    out[lead + k:] = m[-1]
    return out


def _window_steps(result, window_m: float | None) -> tuple[int, str]:
    """Steps of a sliding mean over ``window_m`` of track at the run's speed, and how it was
    taken.  Without the speed a mean cannot be placed on the track: the instantaneous peak is
    taken instead, which bounds every sliding mean of the same signal from above."""
    if not window_m:
        return 1, "instantaneous peak"
    v = train_speed_kmh(result)
    if not v:
        return 1, (f"instantaneous peak: a {window_m:g} m sliding mean needs the train speed, "
                   "which the results file does not give (the peak bounds the mean from above)")
    n = max(1, int(round(window_m / (v / 3.6) * _fs(result))))
    return n, f"{window_m:g} m sliding mean ({n} steps at {v:g} km/h)"


def derailment_quotient(result, *, flange_angle_deg: float = 70.0, friction: float = 0.36,
                        limit: float | None = None, window_m: float | None = 2.0) -> CheckRow:
    """Max |Y|/Q per wheel against Nadal's limit (70 deg, 0.36: 1.20).

    The value is (Y/Q)_2m by default: the 2 m sliding mean of Y/Q along the track, as EN 14363
    and UIC 518 define the quotient; ``window_m`` another length [m], None the instantaneous
    peak.
    |Y| is used whatever its sign (the flange side is not identified: conservative); steps with
    Q <= 0 are left out (the wheel-lift and wheel-load checks report them).
    """
    q, _, names, y = _wheels(result)
    if y is None:
        raise NotEvaluated("no lateral wheel forces (contact/lateral): a 2D run")
    n, how = _window_steps(result, window_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(y)
        loaded = q > 0
        np.divide(ratio, q, out=ratio, where=loaded)
        if not loaded.all():
            ratio[~loaded] = 0.0
    ratio = sliding_mean(ratio if np.isfinite(ratio).all() else np.nan_to_num(ratio), n)
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    if limit is None:
        limit = nadal_limit(flange_angle_deg, friction)
        source = (f"Nadal's limit (tan g - mu)/(1 + mu tan g), flange angle g = "
                  f"{flange_angle_deg:g} deg, friction mu = {friction:g} (EN 14363, UIC 518)")
    else:
        source = "user limit"
    return make_row("derailment quotient Y/Q", ratio[k, j], limit, "1",
                    where=f"{names[j]}, {_t(result, k)}", source=source,
                    note=f"{how}; |Y|, the flange side not identified")


def wheel_unloading(result, *, limit: float = 0.6, window_m: float | None = None) -> CheckRow:
    """Max wheel unloading dQ/Q0 = (Q0 - Q)/Q0 per wheel against 0.6."""
    q, q0, names, _ = _wheels(result, lateral=False)
    ok = np.isfinite(q0) & (q0 > 0)
    if not ok.any():
        raise NotEvaluated("no static wheel loads (contact/static_vertical)")
    n, how = _window_steps(result, window_m)
    if ok.all():
        du = sliding_mean((q0 - q) / q0, n)
    else:
        du = sliding_mean((q0[ok] - q[:, ok]) / q0[ok], n)
    k, j = np.unravel_index(int(np.argmax(du)), du.shape)
    return make_row("wheel unloading dQ/Q0", du[k, j], limit, "1",
                    where=f"{np.array(names)[ok][j]}, {_t(result, k)}",
                    source="wheel unloading dQ/Q0 <= 0.6 (UIC 518, EN 14363 practice for "
                           "running safety on bridges)", note=how)


def lateral_axle_force(result, *, alpha: float = 1.0, window_m: float | None = 2.0) -> CheckRow:
    """Max |sum Y| per axle, 2 m sliding mean, against Prud'homme alpha (10 kN + P0/3).

    Axles are the wheel names without ".left.z" / ".right.z"; alpha = 1.0 for locomotives and
    passenger vehicles, 0.85 for freight wagons (EN 14363, UIC 518: (sum Y)_2m).
    """
    q, q0, names, y = _wheels(result)
    if y is None:
        raise NotEvaluated("no lateral wheel forces (contact/lateral): a 2D run")
    axles: dict[str, list[int]] = {}
    for j, name in enumerate(names):
        for side in (".left.z", ".right.z"):
            if name.endswith(side):
                axles.setdefault(name[: -len(side)], []).append(j)
    if not axles:
        raise NotEvaluated("no wheel pairs (…left.z / …right.z) among the wheel names")
    n, how = _window_steps(result, window_m)
    best = None
    first = {axle: i for i, axle in enumerate(axles)}
    gaps = np.isnan(y).any(axis=0)  # wheels without a lateral force at some step
    for size in sorted({len(c) for c in axles.values()}):  # the axles of each wheel count
        group = [(axle, cols) for axle, cols in axles.items() if len(cols) == size]
        idx = np.array([cols for _, cols in group])  # (axles, wheels)
        # sum Y of every axle, the wheels added in order (np.sum of so few adds them so)
        total = np.take(y, idx[:, 0], axis=1)
        for j in range(1, size):
            total += np.take(y, idx[:, j], axis=1)
        # the sliding means of all axles at once: column by column the same sums
        sy = np.abs(sliding_mean(total, n))
        ks = np.argmax(sy, axis=0)
        for a, (axle, cols) in enumerate(group):
            if gaps[cols].any():
                continue
            lim = alpha * (10e3 + float(np.sum(q0[cols])) / 3.0)
            k = int(ks[a])
            cand = (float(sy[k, a]) / lim, float(sy[k, a]), lim, axle, k, first[axle])
            if (best is None or cand[0] > best[0]
                    or (cand[0] == best[0] and cand[5] < best[5])):  # the first axle wins
                best = cand
    if best is None:
        raise NotEvaluated("no axle with lateral forces on both wheels")
    _, val, lim, axle, k, _ = best
    return make_row("lateral axle force (sum Y)_2m", val, lim, "N",
                    where=f"{axle}, {_t(result, k)}",
                    source=f"Prud'homme alpha (10 kN + P0/3), alpha = {alpha:g} (EN 14363, "
                           "UIC 518)", note=how)


def wheel_lift(result, *, limit: float = 0.0) -> CheckRow:
    """Largest lift [m] of a wheel on a contact that may open (``contact/lifted``, ``gap``).

    Default 0: any lift fails (EN 14363's twisted-track test allows 5 mm: ``limit=5e-3``).
    """
    q, _, names, _ = _wheels(result, lateral=False)
    c = result.data["contact"]
    if "lifted" not in c or not np.size(c["lifted"]):
        raise NotEvaluated("the results file has no contact/lifted")
    lifted = np.asarray(c["lifted"], bool)
    gap = np.asarray(c.get("gap", np.zeros(lifted.shape)), float)
    lift = np.where(lifted, np.maximum(gap, 0.0), 0.0)
    steps = int(lifted.any(axis=1).sum())
    source = "no wheel lift (EN 14363 twisted-track test: 5 mm)"
    if not steps:
        return make_row("wheel lift", 0.0, limit, "m", where="no contact opened", source=source)
    k, j = np.unravel_index(int(np.argmax(lift)), lift.shape)
    if lift[k, j] <= 0:  # lifted, but no gap recorded
        k, j = np.unravel_index(int(np.argmax(lifted)), lifted.shape)
    value = float(lift[k, j])
    row = make_row("wheel lift", value, limit, "m", where=f"{names[j]}, {_t(result, k)}",
                   source=source, note=f"{steps} step(s) with a lifted wheel")
    if limit <= 0:  # with limit 0 any lift fails, even one with no gap recorded
        row = replace(row, passed=False)
    return row


def minimum_wheel_load(result) -> CheckRow:
    """Smallest wheel load Q >= 0: a wheel load in tension is a lift.

    A rail-following wheel (no contact spring) is held to the rail by the model, so its load
    can go into tension; a real wheel would lift there and the run beyond is not physical.
    """
    q, q0, names, _ = _wheels(result, lateral=False)
    k, j = np.unravel_index(int(np.argmin(q)), q.shape)
    ratio = q[k, j] / q0[j] if q0[j] > 0 else math.nan
    note = f"Q/Q0 = {ratio:.3g}"
    if q[k, j] < 0:
        note += ("; a wheel load in tension: the wheel lifts, which a wheel that follows the "
                 "rail cannot do in the model, so the run is not valid from the first such step "
                 f"on ({_t(result, int(np.argmax((q < 0).any(axis=1))))})")
    return make_row("wheel load in tension (lift)", q[k, j], 0.0, "N",
                    where=f"{names[j]}, {_t(result, k)}",
                    source="contact condition Q >= 0 (a wheel load in tension is a wheel lift)",
                    note=note, bound="lower")
