"""Results of a run: numpy arrays in a tree that mirrors the HDF5 file.

Layout (every dataset carries a ``units`` attribute)::

    time                                   (n,)  s
    bridge/modal/q, qd, qa                 (n, m) modal coordinates and their rates
    bridge/modal/frequencies_hz, damping_ratio, types
    bridge/shapes/<line>/x_m, z, y, rx    mode shapes (modes, stations) along each deck line
    bridge/sections/<name>/uz, uy, rx      (n,)  deck axis displacements [m, rad]
    bridge/sections/<name>/az, ay, arx     (n,)  accelerations [m/s2, rad/s2]
    vehicles/<train>/<car>/displacement/<dof>  (n,)  [m or rad]; the unit group's attributes:
    vehicles/<train>/<car>/acceleration/<dof>  (n,)  name, train, position (see unit_ids)
    contact/vertical                       (n, wheels) wheel load on the rail, + downward [N]
                                           (a lifted wheel's within 1e-6 of its static load
                                           of zero: 0)
    contact/lateral                        (n, wheels) lateral force on the rail, + to the
                                           train's left [N] (3D only)
    contact/static_vertical, wheel_names (train1/car05/axle2.left.z), lifted, gap,
    rail_following (wheels of rail-following wheelsets: lifted = load in tension)
    contact/lateral_gap                    (n, wheels) wheel - rail lateral displacement at
                                           lateral contact springs [m] (wheelset DOFs)
    solver/iterations                      (n,)

The file's attributes hold the run's status and options, the scenario and its provenance
(:func:`provenance`).  Datasets of 4096 values or more are gzip-compressed, which every HDF5
reader decodes.  The file is written to a temporary name and renamed when complete, so an
interrupted run never leaves a half-written file behind.
"""

from __future__ import annotations

import itertools
import json
import os
import re
from pathlib import Path

import numpy as np

from vbi3d.solve.system import unit_ids

__all__ = ["Result", "load", "car_bodies", "provenance", "scenario_sha256", "unit_ids"]

_ROT = ("roll", "pitch", "yaw", "rx", "ry", "rz")
_IMAGES = itertools.count()  # names of the in-memory files of to_hdf5
_CAR_BODY = re.compile(r"^(body\d*)\.(x|y|z|roll|pitch|yaw)$")
_LIFTED_ZERO = 1e-6  # a lifted wheel's load within this share of its static load is zero


def car_bodies(vehicles: dict, _prefix: str = "") -> dict:
    """Car-body accelerations of a result's vehicles: ``{"<unit>/<body>": {"z": a, "y": a, ...}}``,
    e.g. ``"train1/car05/body"``.

    ``vehicles`` is the result's ``vehicles`` tree: trains holding units (``train1/car05``), a
    unit being a dict with ``acceleration`` (and ``displacement``).  A car body is a body named
    ``body`` (single cars) or ``body<N>`` (the N-th body of an articulated group)."""
    out: dict = {}
    for key, v in vehicles.items():
        if not isinstance(v, dict):
            continue
        if "acceleration" not in v and "displacement" not in v:  # a train: its units below
            out.update(car_bodies(v, f"{_prefix}{key}/"))
            continue
        for dof, a in v.get("acceleration", {}).items():
            m = _CAR_BODY.match(dof)
            if m:
                out.setdefault(f"{_prefix}{key}/{m.group(1)}", {})[m.group(2)] = \
                    np.asarray(a, float)
    return out


def scenario_sha256(data) -> str:
    """SHA-256 (hex) of a scenario's data as canonical JSON (sorted keys, no spaces): the same
    for the same scenario, whether read from a file or given as a dict."""
    import hashlib

    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def provenance(scenario=None) -> dict:
    """What made a result: ``vbi3d_version``, ``created_utc`` (ISO 8601, UTC, to the second),
    ``scenario_sha256`` (:func:`scenario_sha256` of the scenario's data; "" without one) and
    ``platform`` (operating system, Python and numpy versions)."""
    import platform
    from datetime import datetime, timezone

    from vbi3d.version import __version__

    return {
        "vbi3d_version": __version__,
        "created_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "scenario_sha256": scenario_sha256(scenario.data) if scenario is not None else "",
        "platform": f"{platform.platform()}; Python {platform.python_version()}; "
                    f"numpy {np.__version__}",
    }


def _dof_unit(name: str, rate: str = "") -> str:
    base = "rad" if name.split(".")[-1] in _ROT else "m"
    return base + rate


class Result:
    """Time histories of a run.

    Attributes
    ----------
    data : dict
        Nested dict of numpy arrays (see the module docstring).
    units : dict
        ``"group/dataset" -> unit`` for every dataset.
    attrs : dict
        Run metadata: ``status`` ("finished" or "failed"), ``message``, ``dt_s``, the scenario,
        and its provenance (``vbi3d_version``, ``created_utc``, ``scenario_sha256``,
        ``platform``; see :func:`provenance`).
    group_attrs : dict
        ``"group/path" -> {attribute: value}``: what describes a group, e.g. a vehicle unit's
        display name (``vehicles/train1/car05`` -> ``{"name": "ICE 3 trailer car", ...}``).
    source : str
        The file the result was read from (:func:`load`); "" for a result in memory.  Errors
        about what the result lacks name it.
    """

    def __init__(self, data: dict, units: dict, attrs: dict, group_attrs: dict | None = None):
        self.data, self.units, self.attrs = data, units, attrs
        self.group_attrs = group_attrs if group_attrs is not None else {}
        self.source = ""

    # -- access ------------------------------------------------------------------------------
    def __getitem__(self, path: str):
        node = self.data
        for part in path.strip("/").split("/"):
            node = node[part]
        return node

    @property
    def time(self) -> np.ndarray:
        return self.data["time"]

    @property
    def status(self) -> str:
        return self.attrs.get("status", "")

    @property
    def message(self) -> str:
        return self.attrs.get("message", "")

    @property
    def success(self) -> bool:
        return self.status == "finished"

    @property
    def sections(self) -> dict:
        return self.data["bridge"]["sections"]

    @property
    def vehicles(self) -> dict:
        """The vehicle units by id: ``{"train1/car05": {"displacement": {dof: array}, "acceleration":
        {...}}}`` (the same arrays as ``result["vehicles/train1/car05"]``); display names in
        :attr:`group_attrs` (``"vehicles/train1/car05"``)."""
        out = {}
        for train, cars in self.data.get("vehicles", {}).items():
            if "acceleration" in cars or "displacement" in cars:  # a file of vbi3d < 0.2
                out[train] = cars
            else:
                out.update({f"{train}/{car}": unit for car, unit in cars.items()})
        return out

    @property
    def provenance(self) -> dict:
        """``vbi3d_version``, ``created_utc``, ``scenario_sha256``, ``platform`` (see
        :func:`provenance`); "" for what an older file does not hold."""
        return {k: self.attrs.get(k, "") for k in
                ("vbi3d_version", "created_utc", "scenario_sha256", "platform")}

    # -- summary -----------------------------------------------------------------------------
    def summary(self) -> dict:
        """Maxima per section and vehicle, minimum wheel-load ratio, iterations per step."""
        out = {"status": self.status, "sections": {}, "vehicles": {}}
        for name, s in self.sections.items():
            out["sections"][name] = {
                "x_m": float(s["x_m"]),
                "max_down_uz_m": float(-np.min(s["uz"], initial=0.0)),
                "max_abs_uz_m": float(np.max(np.abs(s["uz"]), initial=0.0)),
                "max_abs_uy_m": float(np.max(np.abs(s["uy"]), initial=0.0)),
                "max_abs_rx_rad": float(np.max(np.abs(s["rx"]), initial=0.0)),
                "max_abs_az_m_s2": float(np.max(np.abs(s["az"]), initial=0.0)),
                "max_abs_ay_m_s2": float(np.max(np.abs(s["ay"]), initial=0.0)),
            }
        for name, acc in car_bodies(self.vehicles).items():
            row = {f"max_abs_body_a{c}_m_s2": float(np.max(np.abs(acc[c]), initial=0.0))
                   for c in ("z", "y") if c in acc}
            if row:
                out["vehicles"][name] = row
        c = self.data.get("contact", {})
        if "vertical" in c and c["vertical"].size:
            static = np.asarray(c["static_vertical"])
            ok = static > 0
            ratio = (c["vertical"] / static if ok.all()
                     else np.take(c["vertical"], np.flatnonzero(ok), axis=1) / static[ok])
            low = np.min(ratio) if ratio.size else None
            out["min_wheel_load_ratio"] = None if low is None else float(low)
            # max(1 - ratio) = 1 - min(ratio): rounding keeps the order
            out["max_wheel_unloading"] = None if low is None else float(1.0 - low)
            if "lateral_gap" in c and np.asarray(c["lateral_gap"]).size:
                out["max_wheel_rail_lateral_m"] = float(np.max(np.abs(c["lateral_gap"])))
            if "lifted" in c:
                lifted = np.asarray(c["lifted"])
                out["wheel_lift_steps"] = int(lifted.any(axis=1).sum())
                gap = np.asarray(c["gap"])
                out["max_lift_m"] = float(np.max(np.where(lifted, gap, 0.0), initial=0.0))
                following = np.asarray(c.get("rail_following", np.zeros(lifted.shape[1], bool)))
                tension = lifted[:, following]
                if tension.any():
                    q = np.asarray(c["vertical"])[:, following]
                    out["wheel_tension_steps"] = int(tension.any(axis=1).sum())
                    out["wheel_lift_advice"] = (
                        f"rail-following wheels went to tension in {out['wheel_tension_steps']}"
                        f" steps (down to {q.min() / 1e3:.1f} kN): a wheel that would lift, "
                        "which these wheelsets cannot; use wheelsets = \"dofs\" (wheels on "
                        "one-sided Hertz contacts) to follow it")
        it = self.data["solver"]["iterations"][1:]
        out["iterations_per_step"] = float(it.mean()) if it.size else 0.0
        out["max_iterations"] = int(it.max()) if it.size else 0
        return out

    # -- other tools -----------------------------------------------------------------------
    def to_dataframe(self, table: str = "sections"):
        """A table of time histories as a pandas DataFrame indexed by time, units in
        ``df.attrs["units"]`` (pandas needed); see :func:`vbi3d.solve.tables.to_dataframe`."""
        from vbi3d.solve.tables import to_dataframe

        return to_dataframe(self, table)

    def to_xarray(self):
        """Every time history as an ``xarray.Dataset`` with ``units`` attributes (xarray needed);
        see :func:`vbi3d.solve.tables.to_xarray`."""
        from vbi3d.solve.tables import to_xarray

        return to_xarray(self)

    def to_csv(self, folder, *, sep: str = ",", decimal: str = ".") -> list:
        """CSV files of the time histories (names and units rows); see
        :mod:`vbi3d.post.export` for the files' layout."""
        from vbi3d.solve.tables import write_tables

        return write_tables(self, folder, sep=sep, decimal=decimal)

    # -- files -------------------------------------------------------------------------------
    def to_hdf5(self, path: str | Path) -> Path:
        """Write the result to ``path`` (HDF5), whole or not at all.

        The file is built in memory (HDF5's core driver), then written to a temporary file in
        the same folder and renamed (:func:`vbi3d.solve.output.write_whole`).  A write that
        fails (disk full, quota, file-size limit, permissions) raises
        :class:`~vbi3d.solve.output.OutputError` naming the path and the cause, and leaves no
        file behind; the temporary files of killed writes of ``path`` are removed.  The memory
        needed is about twice the (compressed) file's size."""
        import h5py

        from vbi3d.solve.output import write_whole

        name = f"vbi3d-{os.getpid()}-{next(_IMAGES)}.h5"  # never on disk: backing_store=False
        with h5py.File(name, "w", driver="core", backing_store=False, block_size=1 << 20) as f:
            for k, v in self.attrs.items():
                f.attrs[k] = v if isinstance(v, str | int | float) else json.dumps(v)
            chunks = []
            _write_group(f, self.data, self.units, "", self.group_attrs, chunks)
            _write_chunks(chunks)
            f.flush()
            image = f.id.get_file_image()
        return write_whole(path, image)


def _write_group(group, tree: dict, units: dict, prefix: str, group_attrs: dict | None,
                 chunks: list) -> None:
    """Write ``tree`` under ``group``: a dataset per array with its ``units`` attribute, a group per
    dict (with its attributes from ``group_attrs``, keyed by path).

    Time histories are gzip-compressed (byte-shuffled, level 4): gzip is built into every HDF5
    library, so h5dump, HDFView, MATLAB's ``h5read`` and netCDF readers open the file without
    plug-ins (LZF is registered only by h5py).  Their datasets are made here with their chunks
    (as h5py chooses them) and filters; the chunks themselves are appended to ``chunks``, for
    :func:`_write_chunks` to compress and write."""
    import h5py

    for key, value in tree.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            sub = group.create_group(key)
            for name, v in (group_attrs or {}).get(path, {}).items():
                sub.attrs[name] = v
            _write_group(sub, value, units, path + "/", group_attrs, chunks)
            continue
        arr = np.asarray(value)
        if arr.dtype.kind in "UO":
            ds = group.create_dataset(key, data=arr.astype(object), dtype=h5py.string_dtype())
        elif arr.size >= 4096:
            arr = np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("="))
            ds = group.create_dataset(key, shape=arr.shape, dtype=arr.dtype, chunks=True,
                                      compression="gzip", compression_opts=4, shuffle=True)
            chunks.extend(_chunks_of(ds, arr))
        else:
            ds = group.create_dataset(key, data=arr)
        ds.attrs["units"] = units.get(path, "1")


def _chunks_of(ds, arr: np.ndarray):
    """(dataset, offset, block) for every chunk of ``ds``, the block as HDF5 stores it: the
    chunk's full shape (zeros past the array's edge)."""
    shape = ds.chunks
    for offset in itertools.product(*(range(0, n, c) for n, c in zip(arr.shape, shape,
                                                                      strict=True))):
        part = arr[tuple(slice(o, o + c) for o, c in zip(offset, shape, strict=True))]
        if part.shape != shape:
            full = np.zeros(shape, dtype=arr.dtype)
            full[tuple(slice(0, n) for n in part.shape)] = part
            part = full
        yield ds, offset, part


def _filtered(block: np.ndarray) -> bytes:
    """A chunk through HDF5's shuffle and deflate filters (level 4): byte k of every element,
    for k = 0, 1, ..., then zlib's stream of those bytes."""
    import zlib

    raw = np.ascontiguousarray(block).view(np.uint8).reshape(-1, block.dtype.itemsize)
    return zlib.compress(np.ascontiguousarray(raw.T).tobytes(), 4)


COMPRESS_THREADS = 0
"""Threads that compress a results file's chunks (0: the machine's cores, at most 4)."""


def _write_chunks(chunks: list) -> None:
    """Compress the chunks on the machine's cores (zlib releases the GIL: the quick start's
    87 MB of histories in half the time on two cores) and write each as it is (HDF5's direct
    chunk write, the filters' output byte for byte: any HDF5 reader decodes it)."""
    from concurrent.futures import ThreadPoolExecutor

    def write(compressed):
        for (ds, offset, _), raw in zip(chunks, compressed, strict=True):
            ds.id.write_direct_chunk(offset, raw)

    workers = COMPRESS_THREADS or min(4, os.cpu_count() or 1)
    blocks = (block for _, _, block in chunks)
    if workers > 1 and len(chunks) > 1:
        with ThreadPoolExecutor(workers) as pool:  # (each written as it comes, in order)
            write(pool.map(_filtered, blocks, chunksize=16))
    else:
        write(map(_filtered, blocks))


def load(path: str | Path) -> Result:
    """Read a result file written by :meth:`Result.to_hdf5`.

    The layout is checked on open (:func:`validate`): a file that is not HDF5, or lacks a
    dataset a command reads, or has one of the wrong length or unit, is an
    :class:`~vbi3d.config.InputError` naming the file and the dataset."""
    import h5py

    from vbi3d.config import InputError

    path = Path(path)
    if path.is_dir():
        raise InputError(str(path), "", "is a folder, expected a results file (HDF5) written "
                                        "by 'vbi3d run'")
    if not path.is_file():
        raise InputError(str(path), "", "result file not found")
    units: dict = {}
    group_attrs: dict = {}

    def read(group, prefix):
        out = {}
        for key, item in group.items():
            p = f"{prefix}{key}"
            if isinstance(item, h5py.Group):
                out[key] = read(item, p + "/")
                if item.attrs:  # e.g. a vehicle unit's display name
                    group_attrs[p] = {k: (v.decode() if isinstance(v, bytes) else v)
                                      for k, v in item.attrs.items()}
            else:
                value = item[()]
                if item.dtype.kind == "O":
                    value = np.array([v.decode() if isinstance(v, bytes) else v
                                      for v in np.atleast_1d(value)])
                out[key] = value
                unit = item.attrs.get("units", "1")
                units[p] = unit.decode() if isinstance(unit, bytes) else str(unit)
        return out

    try:
        with h5py.File(path, "r") as f:
            data = read(f, "")
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    except OSError as exc:
        raise InputError(str(path), "", f"not a vbi3d results file: not readable as HDF5 "
                                        f"({exc})") from None
    result = Result(data, units, attrs, group_attrs)
    result.source = str(path)
    validate(result, str(path))
    return result


def _layout():
    """What :func:`validate` expects, from the results file's schema
    (:data:`vbi3d.schema_files.RESULTS`): the unit of every dataset whose unit is checked, by
    path, with the section histories apart (by name, in order), and the accepted statuses."""
    from vbi3d import schema_files as sf

    sec = "bridge/sections/<section>/"
    checked = [e for e in sf.entries("results", what="dataset") if e.checked]
    units = {e.path: e.unit for e in checked if "<" not in e.path}
    sections = {e.path[len(sec):]: e.unit for e in checked if e.path.startswith(sec)}
    dims = [(re.compile(re.sub(r"<[^>]+>", "[^/]+", e.path)), sf.dims(e.shape))
            for e in sf.entries("results", what="dataset")]
    like = {shape: [e.path for e in sf.entries("results", what="dataset")
                    if sf.dims(e.shape) == shape and e.path != first]
            for shape, first in ((("n", "m"), "bridge/modal/q"), (("n", "w"), "contact/vertical"))}
    return (units, sections, sf.entry("results", "@status").choices, dims, like[("n", "m")],
            like[("n", "w")])


# dataset -> its unit, for the datasets every command may read (checked on load); the
# accepted statuses; the symbols of each dataset's shape (("n", "m") for (n, m)); the other
# modal histories (n, m) and wheel histories (n, w)
_UNITS, _SECTION_UNITS, _STATUSES, _DIMS, _MODAL, _WHEELS = _layout()


def _ndim_rows(key: str, n: int | None) -> tuple[int, int | None]:
    """The rank of dataset ``key`` and its length (n for a time history, else None)."""
    d = next(d for pattern, d in _DIMS if pattern.fullmatch(key))
    return len(d), (n if d[:1] == ("n",) else None)


def validate(result: Result, source: str = "<result>") -> None:
    """Refuse a result whose layout a command cannot evaluate: ``time`` (n,) finite and
    increasing, n >= 1; the modal histories (n, modes); at least one section, each with its six
    histories (n,) and ``x_m``; the contact forces (n, wheels); ``solver/iterations`` (n,);
    the units of those datasets (see the module docstring); a known ``status``."""
    from vbi3d.config import InputError

    def fail(key, message):
        raise InputError(source, key, f"{message} (not a vbi3d results file as 'vbi3d run' "
                                      "writes them)")

    def get(key, ndim=None, rows=None):
        node = result.data
        for part in key.split("/"):
            if not isinstance(node, dict) or part not in node:
                fail(key, "missing")
            node = node[part]
        if ndim is None:
            return node
        if isinstance(node, dict):
            fail(key, "is a group, expected a dataset")
        arr = np.asarray(node)
        if arr.ndim != ndim or (rows is not None and len(arr) != rows):
            want = f"({rows if rows is not None else 'n'}{', ...' * (ndim - 1)})"
            fail(key, f"has shape {arr.shape}, expected {want} like time")
        if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
            fail(key, "holds NaN or infinite values")
        if key in _UNITS:
            unit(key, _UNITS[key])
        return arr

    def arr(key, n=None):  # a dataset of the rank (and, for a history, length) the schema says
        return get(key, *_ndim_rows(key, n))

    def unit(key, expected):  # "1" (or none): a file written without units, taken as SI
        have = result.units.get(key, "1")
        if have not in ("1", expected):
            fail(key, f"has unit {have!r}, expected {expected!r}")

    def has(key):
        node = result.data
        for part in key.split("/"):
            if not isinstance(node, dict) or part not in node:
                return False
            node = node[part]
        return True

    time = arr("time")
    n = len(time)
    if n == 0:
        fail("time", "is empty: the run kept no step")
    if time.dtype.kind not in "fi" or (n > 1 and not np.all(np.diff(time) > 0)):
        fail("time", "must be increasing times [s]")
    status = result.attrs.get("status")
    if status not in _STATUSES:
        fail("status", f"attribute is {status!r}, expected {', '.join(_STATUSES[:-1])} or "
                       f"{_STATUSES[-1]}")
    import json

    for key, kind in (("scenario", dict), ("warnings", list)):  # JSON the commands decode
        text = result.attrs.get(key)
        if text is not None:
            try:
                ok = isinstance(json.loads(text) if isinstance(text, str) else text, kind)
            except json.JSONDecodeError:
                ok = False
            if not ok:
                fail(key, f"attribute is not a JSON {'object' if kind is dict else 'array'}")
    dt = result.attrs.get("dt_s", 1.0)
    if not isinstance(dt, int | float | np.number) or not float(dt) > 0:
        fail("dt_s", f"attribute is {dt}, expected the time step [s]")
    if has("bridge/modal/q"):  # (optional: a file of section histories only is checked too)
        m = arr("bridge/modal/q", n).shape[1]
        for key in _MODAL:
            if has(key) and arr(key, n).shape[1] != m:
                fail(key, f"expected {m} modes like bridge/modal/q")
        if has("bridge/modal/frequencies_hz") and len(arr("bridge/modal/frequencies_hz")) != m:
            fail("bridge/modal/frequencies_hz", f"expected {m} frequencies like bridge/modal/q")
    sections = get("bridge/sections")
    if not isinstance(sections, dict) or not sections:
        fail("bridge/sections", "holds no output section")
    for name in sections:
        base = f"bridge/sections/{name}"
        for key, expected in _SECTION_UNITS.items():
            arr(f"{base}/{key}", n)
            unit(f"{base}/{key}", expected)
        if np.asarray(get(f"{base}/x_m")).size != 1:
            fail(f"{base}/x_m", "expected one position [m]")
    if has("contact/vertical"):
        w = arr("contact/vertical", n).shape[1]
        if len(arr("contact/static_vertical")) != w:
            fail("contact/static_vertical", f"expected {w} wheels like contact/vertical")
        for key in _WHEELS:
            if has(key) and arr(key, n).shape[1] != w:
                fail(key, f"expected {w} wheels like contact/vertical")
    if has("solver/iterations"):
        arr("solver/iterations", n)
    trains = result.data.get("vehicles") or {}
    if not isinstance(trains, dict):
        fail("vehicles", "is a dataset, expected a group of trains")
    for train, cars in trains.items():  # vehicles/<train>/<car>/<group>/<dof> (< 0.2: no car)
        if not isinstance(cars, dict):
            fail(f"vehicles/{train}", "is a dataset, expected a group of cars")
        old = "displacement" in cars or "acceleration" in cars
        for car, groups in ({"": cars} if old else cars).items():
            base = f"vehicles/{train}" + (f"/{car}" if car else "")
            if not isinstance(groups, dict):
                fail(base, "is a dataset, expected a group of histories")
            for group in ("displacement", "acceleration"):
                for dof in groups.get(group) or {}:
                    get(f"{base}/{group}/{dof}", 1, n)


def build_result(system, raw, scenario=None) -> Result:
    """Assemble a :class:`Result` from the loop's raw arrays."""
    n = raw.steps_done
    bridge = system.bridge
    data: dict = {"time": system.time[:n]}
    units: dict = {"time": "s"}
    data["bridge"] = {
        "modal": {
            "q": raw.q[:n], "qd": raw.qd[:n], "qa": raw.qa[:n],
            "frequencies_hz": np.asarray(bridge.frequencies),
            "damping_ratio": np.asarray(bridge.damping),
            "types": np.array(bridge.types),
        },
        "sections": {},
    }
    units.update({"bridge/modal/q": "kg^0.5 m", "bridge/modal/qd": "kg^0.5 m/s",
                  "bridge/modal/qa": "kg^0.5 m/s2", "bridge/modal/frequencies_hz": "Hz"})
    # the shapes themselves along every line: samples (ends and thirds of each segment) for
    # plots, and the exact piecewise-cubic coefficients in xi = (x - x0)/length for the checks
    # (deck acceleration and twist along each track, over the whole deck), so a results file
    # describes the deformed deck without the model that made it
    shapes = {}
    for line_name, line in bridge.lines.items():
        xs = np.unique(np.concatenate([line.x0 + f * line.length for f in (0.0, 1 / 3, 2 / 3, 1.0)]))
        shapes[line_name] = {"x_m": xs, **{q: line.evaluate(xs, q) for q in ("z", "y", "rx")},
                             "x0_m": np.asarray(line.x0), "length_m": np.asarray(line.length),
                             **{f"coef_{q}": np.asarray(c) for q, c in line.coef.items()}}
        base = f"bridge/shapes/{line_name}/"
        units.update({base + "x_m": "m", base + "x0_m": "m", base + "length_m": "m"})
        for q in ("z", "y"):
            units[base + q] = units[base + f"coef_{q}"] = "m/(kg^0.5 m)"
        units[base + "rx"] = units[base + "coef_rx"] = "rad/(kg^0.5 m)"
    data["bridge"]["shapes"] = shapes
    # where each track lies on its line: rail motion z = u_z + e rx, y = u_y - h rx
    data["bridge"]["tracks"] = {
        t.name: {"line": np.array(t.line.name), "eccentricity_m": np.float64(t.line.eccentricity),
                 "height_m": np.float64(t.line.height)}
        for t in getattr(system, "tracks", ()) if getattr(t.line, "name", "") in bridge.lines}
    for name in data["bridge"]["tracks"]:
        units[f"bridge/tracks/{name}/eccentricity_m"] = units[f"bridge/tracks/{name}/height_m"] = "m"
    axis = bridge.track()
    names = scenario.output.section_names if scenario else ()
    xs = scenario.output.sections if scenario else ()
    for name, x in zip(names, xs, strict=True):
        s = axis.shapes([x])
        sec = {"x_m": np.float64(x)}
        for key, shape, acc in (("uz", s.z, "az"), ("uy", s.y, "ay"), ("rx", s.rx, "arx")):
            sec[key] = raw.q[:n] @ shape[:, 0]
            sec[acc] = raw.qa[:n] @ shape[:, 0]
            rad = key == "rx"
            units[f"bridge/sections/{name}/{key}"] = "rad" if rad else "m"
            units[f"bridge/sections/{name}/{acc}"] = "rad/s2" if rad else "m/s2"
        units[f"bridge/sections/{name}/x_m"] = "m"
        data["bridge"]["sections"][name] = sec

    # vehicle units under path-safe ids (train1/car05), their display names as attributes; the
    # wheels named after the same ids
    vehicles: dict = {}
    group_attrs: dict = {}
    ids = unit_ids(system.runs, system.units)
    names_all = np.array(system.input_names, dtype=object)  # (train1/car05/axle2.left.z)
    for key, unit in zip(ids, system.units, strict=True):
        if not unit.model.n_dofs or system.analysis.interaction == "moving-load":
            continue  # moving loads: the vehicles are not integrated
        group_attrs[f"vehicles/{key}"] = {"name": unit.model.name,
                                          "train": system.runs[unit.run].name,
                                          "position": int(key.rsplit("car", 1)[1])}
        disp, acc = {}, {}
        for j, dof in zip(unit.dofs, unit.model.dof_names, strict=True):
            disp[dof] = raw.u[:n, j]
            acc[dof] = raw.ua[:n, j]
            units[f"vehicles/{key}/displacement/{dof}"] = _dof_unit(dof)
            units[f"vehicles/{key}/acceleration/{dof}"] = _dof_unit(dof, "/s2")
        train, car = key.split("/")
        vehicles.setdefault(train, {})[car] = {"displacement": disp, "acceleration": acc}
    data["vehicles"] = vehicles
    names_all = names_all.astype(str)

    vert = system.input_vertical
    static = np.concatenate([u.static_forces for u in system.units])
    order = np.concatenate([u.inputs for u in system.units])
    static_all = np.empty(system.n_inputs)
    static_all[order] = static
    # a wheel of a rail-following wheelset (car15, 2D cars, wheelsets = "rail") cannot leave
    # the rail: a wheel load in tension is a lift the model does not follow; it is flagged
    following = np.zeros(system.n_inputs, dtype=bool)
    if system.analysis.interaction == "vbi":
        for unit in system.units:
            if unit.model.n_dofs and not unit.model.contacts:
                following[unit.inputs] = True
    iv, il = np.flatnonzero(vert), np.flatnonzero(~vert)

    def cols(a, idx):  # the columns idx of the first n steps (np.take: a fast gather)
        return np.take(a[:n], idx, axis=1)

    load = cols(raw.P, iv)
    np.negative(load, out=load)
    lifted = cols(raw.lifted, iv)
    # a wheel the nonlinear law lifts carries its linear contact's force less the law's
    # correction of it: zero to the law's tolerance (1e-10 of the wheel load), written as zero
    # (the flange's share of a lifted wheel's load, where it bears, is far above 1e-6 Q0)
    load[lifted & (np.abs(load) <= _LIFTED_ZERO * np.abs(static_all[vert]))] = 0.0
    contact = {
        "vertical": load,
        "static_vertical": -static_all[vert],
        "wheel_names": names_all[vert],
        "x": cols(system.x, iv),
        "lifted": lifted | ((load < 0.0) & following[vert]),
        "gap": cols(raw.gap, iv),
        "rail_following": following[vert],
    }
    units.update({"contact/vertical": "N", "contact/static_vertical": "N", "contact/x": "m",
                  "contact/gap": "m"})
    if (~vert).any():
        contact["lateral"] = cols(raw.P, il)
        contact["lateral_names"] = names_all[~vert]
        # wheel - rail lateral displacement at lateral contact springs (wheelset DOFs)
        springs = np.zeros(system.n_inputs, dtype=bool)
        for unit in system.units:
            springs[unit.inputs[unit.model.contact_inputs]] = True
        contact["lateral_gap"] = cols(raw.gap, np.flatnonzero(~vert & springs))
        units["contact/lateral"] = "N"
        units["contact/lateral_gap"] = "m"
    data["contact"] = contact
    data["solver"] = {"iterations": raw.iterations[:n]}
    attrs = {
        "status": raw.status,
        "message": raw.message,
        "dt_s": float(system.newmark.dt),
        "interaction": system.analysis.interaction,
        "dimension": system.analysis.dimension,
        "coupling": system.analysis.coupling,
        "warnings": json.dumps(system.warnings),
    }
    if scenario is not None:
        attrs["scenario_source"] = scenario.source
        attrs["scenario"] = json.dumps(scenario.data, default=str)
    attrs.update(provenance(scenario))
    return Result(data, units, attrs, group_attrs)
