"""The deck as a results file describes it: modes, tracks on the deck, members.

Everything the deck checks evaluate comes from the modal coordinates of the run and the exact
piecewise-cubic mode shapes stored with them (``bridge/shapes/<line>/coef_*``), so the checks
see the whole deck along every track, not only the output sections.  A track at eccentricity
e [m] and rail height h [m] moves z = u_z + e theta_x, y = u_y - h theta_x (EN 1990 A2.4.4.2.1
asks for the deck acceleration "along each track").

Members (EN 1990 A2.4.4.2.1: "the member being considered") are the simply supported spans of
a ``[bridge.beam]`` with ``continuous = false``, each its own member; a continuous girder, or a
bridge whose scenario gives no spans, is one member.  A mode belongs to a member in proportion
to the share of its vertical (or, for lateral modes, lateral) shape energy int phi^2 dx that lies
in the member; modes of equal frequency are counted together, so that the two identical modes of
two identical spans count once for each span.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from vbi3d.bridge.line import ModeLine
from vbi3d.post.verdict import NotEvaluated

__all__ = ["Deck", "DeckTrack", "Member", "deck_of", "deck_of_scenario", "grid"]

#: the line quantities of each rail-level shape of a track
_PARTS = {"z": ("z", "rx"), "y": ("y", "rx"), "rx": ("rx",)}


@dataclass(frozen=True)
class DeckTrack:
    """A track on a line of the deck (e, h in m)."""

    name: str
    line: ModeLine
    eccentricity: float = 0.0
    height: float = 0.0

    def shapes(self, x, quantity: str = "z", derivative: int = 0, modes=None) -> np.ndarray:
        """Rail-level shapes (modes, len(x)): ``z`` = z + e rx, ``y`` = y - h rx, ``rx``; with
        ``modes`` (indices) only those rows."""
        ev = self.line.evaluate
        if quantity == "z":
            return (ev(x, "z", derivative, modes)
                    + self.eccentricity * ev(x, "rx", derivative, modes))
        if quantity == "y":
            return ev(x, "y", derivative, modes) - self.height * ev(x, "rx", derivative, modes)
        return ev(x, quantity, derivative, modes)

    def modes_on(self, lo: float, hi: float, quantity: str = "z") -> np.ndarray:
        """Indices of the modes whose rail-level ``quantity`` may be non-zero on [lo, hi] [m]
        (:meth:`ModeLine.modes_on`); every other mode's shape is exactly 0 there."""
        return self.line.modes_on(lo, hi, _PARTS[quantity])

    def blocks(self, x, quantity: str = "z", cuts=(), reach: float = 0.0) -> list:
        """The sorted points x cut at ``cuts`` [m] into runs, each with the modes that may be
        non-zero over it (and ``reach`` [m] beyond its last point): [(slice, modes)].  A sum
        over modes at the points of a run needs only its modes: on a bridge of simply
        supported spans, with the span ends among the cuts, those of one span (or two)."""
        x = np.asarray(x, float)
        edges = np.unique(np.concatenate([[0, x.size], np.searchsorted(x, np.asarray(
            cuts, float))]))
        return [(slice(a, b), self.modes_on(float(x[a]), float(x[b - 1]) + reach, quantity))
                for a, b in zip(edges[:-1], edges[1:], strict=True) if b > a]


@dataclass(frozen=True)
class Member:
    """One member of the deck: x0..x1 [m], its vertical frequencies [Hz] (sorted, each
    mode of the member once) and lowest lateral frequency [Hz] (nan when none was computed)."""

    name: str
    x0: float
    x1: float
    vertical_hz: tuple
    lateral_hz: float
    continuous_spans: int = 1

    @property
    def length(self) -> float:
        return self.x1 - self.x0

    def fmax(self) -> tuple[float, str]:
        """EN 1990 A2.4.4.2.1: max(30 Hz, 1.5 f0, f3) [Hz] and which term governs."""
        f = self.vertical_hz
        terms = [(30.0, "30 Hz")]
        if f:
            terms.append((1.5 * f[0], f"1.5 f0 = 1.5 x {f[0]:.4g} Hz"))
        if len(f) >= 3:
            terms.append((f[2], f"f3 = {f[2]:.4g} Hz"))
        value, how = max(terms, key=lambda t: t[0])
        return float(value), how


@dataclass(frozen=True)
class Deck:
    frequencies: np.ndarray
    types: tuple
    tracks: dict
    members: tuple
    members_how: str

    @property
    def omega2(self) -> np.ndarray:
        return (2.0 * np.pi * self.frequencies) ** 2

    @property
    def x_range(self) -> tuple[float, float]:
        return (min(t.line.x_start for t in self.tracks.values()),
                max(t.line.x_end for t in self.tracks.values()))


def grid(x0: float, x1: float, step: float, extra=()) -> np.ndarray:
    """Points from x0 to x1 at most ``step`` apart, with the ``extra`` points that fall inside."""
    n = max(2, int(np.ceil((x1 - x0) / step)) + 1)
    pts = np.concatenate([np.linspace(x0, x1, n), [p for p in extra if x0 <= p <= x1]])
    return np.unique(pts)


def _scenario(result) -> dict:
    sc = result.attrs.get("scenario")
    if not sc:
        return {}
    try:
        return json.loads(sc) if isinstance(sc, str) else dict(sc)
    except (TypeError, ValueError):
        return {}


def _lines(result) -> dict:
    shapes = result.data.get("bridge", {}).get("shapes", {})
    lines = {}
    for name, s in shapes.items():
        if not all(k in s for k in ("x0_m", "length_m", "coef_z", "coef_y", "coef_rx")):
            continue
        lines[name] = ModeLine(np.asarray(s["x0_m"], float), np.asarray(s["length_m"], float),
                               {q: np.asarray(s[f"coef_{q}"], float) for q in ("z", "y", "rx")})
    return lines


def _tracks(result, lines: dict) -> dict:
    stored = result.data.get("bridge", {}).get("tracks", {})
    if stored:
        items = [(name, str(np.atleast_1d(t["line"])[0]), float(t["eccentricity_m"]),
                  float(t["height_m"])) for name, t in stored.items()]
    else:  # older files: the scenario's [[track]] tables
        default = "axis" if "axis" in lines else next(iter(lines))
        items = [(t.get("name", f"T{i + 1}"), t.get("line", default),
                  float(t.get("eccentricity_m", 0.0)), float(t.get("height_m", 0.0)))
                 for i, t in enumerate(_scenario(result).get("track", [{"name": "T1"}]))]
    return {n: DeckTrack(n, lines[ln], e, h) for n, ln, e, h in items if ln in lines}


def _member_edges(scenario: dict, x0: float, x1: float, members_m) -> tuple[list, str, int]:
    if members_m is not None:
        edges = sorted(float(x) for x in members_m)
        return list(zip(edges[:-1], edges[1:], strict=True)), "members given", 1
    beam = scenario.get("bridge", {}).get("beam", {})
    spans = beam.get("spans_m")
    if spans:
        ends = np.concatenate([[0.0], np.cumsum(np.asarray(spans, float))])
        if beam.get("continuous", False):
            return ([(float(ends[0]), float(ends[-1]))],
                    f"one continuous girder over {len(spans)} spans", len(spans))
        return (list(zip(ends[:-1].tolist(), ends[1:].tolist(), strict=True)),
                "simply supported spans, each its own member", 1)
    return [(x0, x1)], "one member, the whole deck (the scenario gives no spans)", 1


_SHARES: dict = {}  # _shares by the line's content: the same for every case on one bridge


def _shares(line: ModeLine, quantity: str, edges: list, h: float = 0.05) -> np.ndarray:
    """Share (modes, members) of each mode's int phi^2 dx that lies in each member (each sum
    over the modes not zero there, :meth:`ModeLine.modes_on`); kept for an equal line."""
    key = (line.digest, quantity, tuple(tuple(map(float, e)) for e in edges), float(h))
    hit = _SHARES.get(key)
    if hit is None:
        if len(_SHARES) > 64:
            _SHARES.clear()
        hit = _SHARES[key] = _member_shares(line, quantity, edges, h)
    return hit.copy()


def _member_shares(line: ModeLine, quantity: str, edges: list, h: float) -> np.ndarray:
    x = grid(line.x_start, line.x_end, h)
    w = np.gradient(x)  # trapezoid-like weights
    total = np.zeros(line.n_modes)
    out = np.zeros((line.n_modes, len(edges)))
    cuts = np.searchsorted(x, sorted({e for ab in edges for e in ab}))
    bounds = np.unique(np.concatenate([[0, x.size], cuts]))
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):  # disjoint runs of x
        modes = line.modes_on(float(x[a]), float(x[b - 1]), (quantity,))
        f2 = line.evaluate(x[a:b], quantity, modes=modes) ** 2
        total[modes] += f2 @ w[a:b]
    for k, (a, b) in enumerate(edges):
        m = (x >= a) & (x <= b)
        modes = line.modes_on(a, b, (quantity,))
        out[modes, k] = (line.evaluate(x[m], quantity, modes=modes) ** 2) @ w[m]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total[:, None] > 0, out / total[:, None], 0.0)


def _member_frequencies(freq, share, rel: float = 1e-4) -> tuple:
    """Frequencies of one member: equal frequencies grouped, each group counted as the
    rounded sum of its modes' shares in the member."""
    order = np.argsort(freq)
    out, i = [], 0
    while i < order.size:
        j = i + 1
        while j < order.size and freq[order[j]] <= freq[order[i]] * (1 + rel):
            j += 1
        count = int(round(float(np.sum(share[order[i:j]]))))
        out += [float(freq[order[i]])] * count
        i = j
    return tuple(out)


def deck_of(result, *, members_m=None) -> Deck:
    """The deck of a results file; raises :class:`NotEvaluated` when the file lacks the shapes."""
    modal = result.data.get("bridge", {}).get("modal", {})
    freq = np.asarray(modal.get("frequencies_hz", []), float)
    if not freq.size or "q" not in modal:
        raise NotEvaluated("the results file has no modal coordinates")
    lines = _lines(result)
    if not lines:
        raise NotEvaluated("the results file has no mode-shape coefficients along the deck "
                           "(bridge/shapes/<line>/coef_*): written by an older vbi3d; run the "
                           "scenario again")
    tracks = _tracks(result, lines)
    if not tracks:
        raise NotEvaluated("no track of the scenario lies on a line of the stored shapes")
    types = tuple(str(t) for t in modal.get("types", ["unknown"] * freq.size))
    return _deck(freq, types, lines, tracks, _scenario(result), members_m)


def deck_of_scenario(scenario, *, members_m=None) -> Deck:
    """The deck of a :class:`~vbi3d.scenario.Scenario` (its bridge's modes and tracks)."""
    b = scenario.bridge
    tracks = {t.name: DeckTrack(t.name, b.lines[t.line.name], t.line.eccentricity,
                                t.line.height)
              for t in scenario.tracks if getattr(t.line, "name", "") in b.lines}
    return _deck(np.asarray(b.frequencies, float), tuple(b.types), dict(b.lines), tracks,
                 dict(scenario.data or {}), members_m)


def _deck(freq, types, lines, tracks, scenario: dict, members_m) -> Deck:
    ref = lines["axis"] if "axis" in lines else next(iter(tracks.values())).line
    edges, how, n_spans = _member_edges(scenario, ref.x_start, ref.x_end, members_m)
    vert = np.array([t == "vertical" for t in types])
    if not vert.any():  # imported modes without types: every mode counts
        vert = np.array([t in ("unknown", "coupled", "") for t in types])
    lat = np.array([t == "lateral" for t in types])
    sz, sy = _shares(ref, "z", edges), _shares(ref, "y", edges)
    members = []
    for k, (a, b) in enumerate(edges):
        fv = _member_frequencies(freq[vert], sz[vert, k])
        fl = _member_frequencies(freq[lat], sy[lat, k])
        name = f"span {k + 1} ({a:g}-{b:g} m)" if len(edges) > 1 else f"deck ({a:g}-{b:g} m)"
        members.append(Member(name, a, b, fv, fl[0] if fl else float("nan"), n_spans))
    return Deck(freq, types, tracks, tuple(members), how)
