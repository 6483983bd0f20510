"""Scenario files: bridge, tracks, trains, irregularity, analysis and output in one TOML file.

Every key is documented in ``docs/scenario.md``.  The whole file is read and checked before any
computation: an unknown key, a wrong type, a negative mass, a train model that does not exist or
an output section off the bridge is refused with one message naming the file and the key.

>>> sc = Scenario.from_file("examples/double_track_viaduct.toml")     # doctest: +SKIP
>>> faster = sc.with_speed(300.0)                                     # doctest: +SKIP
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from vbi3d.config import InputError, Table, check_name, load_toml
from vbi3d.model import Analysis, Output, TrackSetup, TrainRun
from vbi3d.units import kmh_to_ms

__all__ = ["Scenario", "Output"]


@dataclass(frozen=True)
class Scenario:
    """A parsed, validated scenario. Variations are copies (:meth:`with_speed`)."""

    bridge: object
    tracks: tuple
    runs: tuple
    analysis: Analysis
    output: Output
    source: str = "<dict>"
    data: dict = field(default_factory=dict, repr=False, compare=False)

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_file(cls, path: str | Path) -> Scenario:
        return cls.from_dict(load_toml(path), source=str(path))

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>", *, bridge=None) -> Scenario:
        """Parse a scenario; ``bridge`` (a ModalBridge) skips building the bridge again."""
        root = Table(copy.deepcopy(data), source, "", schema="scenario")
        return _parse(root, data, bridge)

    @classmethod
    def load(cls, scenario) -> Scenario:
        """A Scenario from a path, a dict or a Scenario."""
        if isinstance(scenario, Scenario):
            return scenario
        if isinstance(scenario, dict):
            return cls.from_dict(scenario)
        return cls.from_file(scenario)

    # -- variations --------------------------------------------------------------------------
    def with_speed(self, speed_kmh: float, train: int | None = None) -> Scenario:
        """The same scenario with every train (or train number ``train``) at ``speed_kmh``.

        The scenario's ``data`` follows, so a copy re-read from it (a sweep worker) is the same."""
        runs = tuple(
            replace(r, speed=kmh_to_ms(speed_kmh)) if train in (None, i) else r
            for i, r in enumerate(self.runs)
        )
        data = copy.deepcopy(self.data)
        trains = data.get("train", [])
        for i, t in enumerate(trains if isinstance(trains, list) else [trains]):
            if train in (None, i):
                t["speed_kmh"] = float(speed_kmh)
        sc = replace(self, runs=runs, data=data)
        if not speed_kmh > 0 or not np.isfinite(speed_kmh):
            raise InputError(self.source, "train", f"speed {speed_kmh!r} km/h: expected a "
                                                   "positive finite speed")
        from vbi3d.budget import check_budget

        check_budget(sc, self._wavelengths())
        return sc

    def _wavelengths(self) -> dict:
        # the tracks' shortest irregularity wavelengths [m] (before the run builds profiles)
        out = {}
        for t in self.tracks:
            irr = t.irregularity
            lam = getattr(irr, "min_wavelength", None)
            if lam is None and isinstance(irr, _IrregularityFactory):
                lam = getattr(irr(*self.bridge.x_range), "min_wavelength", None)
            if lam is not None:
                out[t.name] = float(lam)
        return out

    def with_analysis(self, **changes) -> Scenario:
        """The same scenario with other ``[analysis]`` options (attribute names of
        :class:`~vbi3d.model.Analysis`, e.g. ``interaction="moving-load"``).

        The scenario is read again from its updated ``data`` (with the bridge already solved),
        because some options change what is built: ``dimension = "2d"`` keeps the vertical modes
        and builds the vehicles' vertical-plane models."""
        unknown = set(changes) - set(_ANALYSIS_KEYS)
        if unknown:
            raise TypeError(f"unknown analysis option(s): {', '.join(sorted(unknown))}")
        if not self.data:
            if "dimension" in changes:
                raise ValueError("a scenario not read from a file or dict cannot change dimension")
            return replace(self, analysis=replace(self.analysis, **changes))
        data = copy.deepcopy(self.data)
        table = data.setdefault("analysis", {})
        for attr, value in changes.items():
            if value is None:
                table.pop(_ANALYSIS_KEYS[attr], None)
            else:
                table[_ANALYSIS_KEYS[attr]] = value
        bridge = self.bridge if self.analysis.dimension == "3d" else None
        sc = Scenario.from_dict(data, self.source, bridge=bridge)
        speeds = {i: r.speed for i, r in enumerate(self.runs)}
        runs = tuple(replace(r, speed=speeds.get(i, r.speed)) for i, r in enumerate(sc.runs))
        return replace(sc, runs=runs)


MAX_SPEED_KMH = 600.0
"""Speeds above this are accepted with a warning [km/h]."""
MAX_ECCENTRICITY = 10.0
"""Track eccentricities above this are accepted with a warning [m]."""

# Analysis attribute -> its key in the [analysis] table
_ANALYSIS_KEYS = {
    "interaction": "interaction", "dimension": "dimension", "dt": "dt_s",
    "free_vibration": "free_vibration_s", "approach": "approach_m", "beta": "newmark_beta",
    "gamma": "newmark_gamma", "coupling": "coupling", "tolerance": "tolerance",
    "max_iterations": "max_iterations", "steps_per_period": "steps_per_period",
}


def _parse(root: Table, data: dict, bridge) -> Scenario:
    from vbi3d.bridge.config import bridge_from_table

    source = root.source
    a = root.table("analysis", {})
    # defaults and bounds: vbi3d/schema.py, "scenario:analysis"
    analysis = Analysis(
        interaction=a.str("interaction"),
        dimension=a.str("dimension"),
        dt=a.float("dt_s"),
        free_vibration=a.float("free_vibration_s"),
        approach=a.float("approach_m"),
        beta=a.float("newmark_beta"),
        gamma=a.float("newmark_gamma"),
        coupling=a.str("coupling"),
        tolerance=a.float("tolerance"),
        max_iterations=a.int("max_iterations"),
        steps_per_period=a.int("steps_per_period"),
    )
    a.finish()
    if analysis.tolerance >= 1e-3:
        a.warn("tolerance", f"{analysis.tolerance:g} stops the wheel-rail iteration while the "
                            "forces still change by 0.1 % or more (default 1e-8)")
    if analysis.beta < analysis.gamma / 2.0:
        a.warn("newmark_beta", f"beta = {analysis.beta:g} < gamma / 2 = {analysis.gamma / 2:g}: "
                               "the Newmark scheme is only conditionally stable; a run that "
                               "diverges stops with status failed")

    if bridge is None:
        bridge = bridge_from_table(root.table("bridge"))
    else:
        root.any("bridge", None)
    if analysis.dimension == "2d":
        # vertical plane: bending modes only (imported modes of unknown type are kept)
        keep = np.array([t in ("vertical", "unknown") for t in bridge.types], dtype=bool)
        if not keep.any():
            raise root.error("analysis", 'dimension = "2d" but the bridge has no vertical mode')
        bridge = bridge.select(keep)
    x0, x1 = bridge.x_range

    tracks, wavelengths, explicit = _tracks(root, bridge, x0, x1)
    runs = _trains(root, tracks, analysis)
    from vbi3d.track.structure import with_default_structures

    # cars with wheelset DOFs run on a track structure unless the track says otherwise
    tracks = with_default_structures(tracks, runs, analysis.interaction, [e[0] for e in explicit],
                                     source, [e[1] for e in explicit])

    out = root.table("output", {})
    sections = out.floats("sections_m", [0.5 * (x0 + x1)])
    for i, x in enumerate(sections):
        if not (x0 - 1e-9 <= x <= x1 + 1e-9):
            raise out.error("sections_m", f"item {i}: x = {x} m is off the bridge "
                                          f"(deck from {x0} to {x1} m)")
    names = out.strs("section_names", [f"x{x:g}m" for x in sections])
    if len(names) != len(sections):
        raise out.error("section_names", f"expected {len(sections)} names, got {len(names)}")
    _unique_names(out, "section_names", names, "section name")
    out.finish()
    root.finish()
    sc = Scenario(bridge, tuple(tracks), tuple(runs), analysis,
                  Output(tuple(sections), tuple(names)), source, data)
    from vbi3d.budget import check_budget

    check_budget(sc, wavelengths)
    return sc


def _unique_names(t: Table, key: str, names, what: str) -> None:
    """Names that become HDF5 group or file names: path-safe and each once."""
    seen = set()
    for name in names:
        check_name(t.source, t.path, key, name, what)
        if name in seen:
            raise t.error(key, f"{what} {name!r} is given twice")
        seen.add(name)


def _tracks(root: Table, bridge, x0: float, x1: float) -> list[TrackSetup]:
    from vbi3d.track import irregularity_from_table
    from vbi3d.track.structure import structure_of_track

    irr_table = root.table("irregularity", None)
    if irr_table is not None:
        irr_table._used.update(irr_table.data)  # checked per track below
    tables = root.tables("track", None) or [Table({"name": "T1"}, root.source, "track #1",
                                                         schema="scenario")]
    tracks, wavelengths, explicit = [], {}, []
    for t in tables:
        name = check_name(t.source, t.path, "name", t.str("name", f"T{len(tracks) + 1}"),
                          "track name")
        if any(tr.name == name for tr in tracks):
            raise t.error("name", f"duplicate track name {name!r}")
        line = t.str("line", name if name in bridge.lines else None)
        e = t.float("eccentricity_m")
        if abs(e) > MAX_ECCENTRICITY:
            t.warn("eccentricity_m", f"{e:g} m from the line: the model has no deck width, but "
                                     f"a track more than {MAX_ECCENTRICITY:g} m off the axis is "
                                     "beyond the decks of four tracks 4.5 m apart")
        try:
            line_obj = bridge.track(e, t.float("height_m"), line=line,
                                    rail_length=t.float("rail_length_m"))
        except KeyError as exc:
            raise t.error("line", str(exc.args[0])) from None
        own = t.table("irregularity", None)
        irr_src = own if own is not None else irr_table
        irr = None
        if irr_src is not None:
            # Check the table now (errors before the run); the engine builds the profile over
            # the extent its wheels actually cover, so each train starts on a tapered track.
            checked = irregularity_from_table(_copy(irr_src), x0 - 1000.0, x1 + 1000.0)
            wavelengths[name] = float(getattr(checked, "min_wavelength", np.inf))
            irr = _IrregularityFactory(irr_src)
        structure = structure_of_track(t, x1 - x0)  # rails, sleepers, ballast (or None)
        explicit.append(("structure" in t.data or t.data.get("rail_length_m", 0) > 0, t.path))
        t.finish()
        tracks.append(TrackSetup(name, line_obj, irr, structure=structure))
    return tracks, wavelengths, explicit


def _copy(t: Table) -> Table:
    return Table(copy.deepcopy(t.data), t.source, t.path, schema=t.schema)


@dataclass(frozen=True)
class _IrregularityFactory:
    """Builds a scenario's irregularity over the extent the engine asks for."""

    table: Table

    def __call__(self, x_start: float, x_end: float):
        from vbi3d.track import irregularity_from_table

        return irregularity_from_table(_copy(self.table), x_start, x_end)


def _trains(root: Table, tracks, analysis: Analysis) -> list[TrainRun]:
    from vbi3d.vehicle.library import load_train
    from vbi3d.vehicle.templates import build_vehicle
    from vbi3d.vehicle.train import Train

    tables = root.tables("train", None)
    if not tables:
        raise root.error("train", "at least one [[train]] is required")
    names = [t.name for t in tracks]
    runs = []
    for i, t in enumerate(tables):
        if "model" not in t and "axle_positions_m" not in t:
            # neither: name a misspelt key ("did you mean"), else say that "model" is missing
            try:
                t.floats("axle_positions_m")
            except InputError as exc:
                if "did you mean" in str(exc):
                    raise
            t.str("model")
        track = t.str("track", names[0] if len(names) == 1 else None)
        if track is None:
            raise t.error("track", f"is required when there are several tracks ({', '.join(names)})")
        if track not in names:
            raise t.error("track", f"no track {track!r} (tracks: {', '.join(names)})")
        speed = t.float("speed_kmh")
        if speed > MAX_SPEED_KMH:
            t.warn("speed_kmh", f"{speed:g} km/h is above {MAX_SPEED_KMH:g} km/h, beyond any "
                                "railway in service (the vehicle models were not built for it)")
        direction = t.int("direction")
        if direction not in (1, -1):
            raise t.error("direction", f"expected 1 or -1, got {direction}")
        name = check_name(t.source, t.path, "name", t.str("name", f"train{i + 1}"),
                          "train name")
        if any(r.name == name for r in runs):
            raise t.error("name", f"duplicate train name {name!r} (each [[train]] needs its own)")
        params = t.table("parameters", None)
        dimension = analysis.dimension
        if "model" in t:
            model = t.str("model")
            if model.endswith(".toml"):  # a model file: relative to the scenario file
                model = str(t.path_("model"))
                if not Path(model).is_file():
                    raise t.error("model", f"model file {model} not found")
            if "axle_loads_N" in t or "axle_positions_m" in t:
                raise t.error("model", "give a model or inline axle_positions_m / axle_loads_N, "
                                       "not both")
            try:
                train = load_train(model, parameters=params.data if params else None,
                                   dimension=dimension)
            except InputError as exc:
                key = _override_key(exc, params)
                if key is not None:  # a bad override: name the scenario file and its key
                    raise params.error(key[0], f"{key[1]} (model {model!r})") from None
                if exc.source:
                    raise
                raise t.error("model", str(exc).lstrip(": ")) from None
            if params is not None:
                params._used.update(params.data)
        else:
            pos = t.floats("axle_positions_m")
            loads = t.floats("axle_loads_N", length=len(pos))
            if params is not None:
                raise t.error("parameters", "parameters are for models; an inline train takes "
                                            "axle_positions_m and axle_loads_N only")
            unit = build_vehicle("moving_load", {"axle_loads_N": loads, "axle_offsets_m": pos},
                                 dimension=dimension, name="loads")
            train = Train(name, (unit,))
        _check_axles(t, train)
        runs.append(TrainRun(
            train=train, track=track, speed=kmh_to_ms(speed), direction=direction,
            entry_time=t.float("entry_time_s"),
            hunting_amplitude=t.float("hunting_amplitude_m"),
            hunting_wavelength=t.float("hunting_wavelength_m"),
            hunting_seed=t.int("hunting_seed"),
            name=name,
        ))
        t.finish()
    return runs


def _check_axles(t: Table, train) -> None:
    """Axles listed front to back must lie front to back, a distinct place each: axles that
    coincide or cross (an HSLM model file with D_m <= d_m puts one bogie inside the next; an
    inline train gives a position twice) are refused."""
    if "model" not in t:  # inline loads: any order, but each at its own place
        x = np.sort(np.asarray(train.axle_positions, dtype=float))
        if x.size > 1 and np.diff(x).min() < 1e-6:
            k = int(np.argmin(np.diff(x)))
            raise t.error("axle_positions_m", f"two axles at {x[k]:g} m: each axle needs its "
                                              "own position")
        return
    for unit in train.units:
        x = np.asarray(unit.axle_offsets, dtype=float)
        bad = np.flatnonzero(np.diff(x) < 1e-6)
        if bad.size:
            k = int(bad[0])
            raise t.error("model", f"{unit.name}: axle {k + 2} at {x[k + 1]:g} m is not behind "
                                   f"axle {k + 1} at {x[k]:g} m: the axles overlap (for an HSLM "
                                   "train the coach length D_m must exceed the bogie axle "
                                   "spacing d_m)")


def _override_key(exc: InputError, params: Table | None):
    """(key, message) when a model's error is about a key the scenario overrides."""
    import re

    m = re.search(r'key "([^"]+)": (.*)$', str(exc), re.S)
    if params is None or m is None or m.group(1) not in params.data:
        return None
    return m.group(1), m.group(2)
