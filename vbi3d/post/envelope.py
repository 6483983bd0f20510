"""Envelopes of a speed sweep: one row per case, one column per quantity, each named with its unit.

A column name ends with its unit (``x10m.max_down_uz_m``, ``x10m.max_abs_az_m_s2``,
``x10m.daf_1``: ``_1`` marks a dimensionless number); the units are also kept in
:attr:`Envelope.units` and as the ``units`` attribute of every HDF5 dataset.  pandas is not
needed: an :class:`Envelope` is a dict of equal-length numpy columns.

The dynamic amplification factor (DAF) of a section is the case's maximum downward deflection
over the *static* maximum downward deflection of the same section, computed by
:func:`static_response` from the modal bridge directly (no crawl-speed run):

    u_static(x_s; s) = sum_n phi_n(x_s) Q_n(s) / omega_n^2,   Q_n(s) = sum_i psi_n(x_i(s)) P_i,

with the train's static axle (wheel) loads P_i at the positions x_i(s) they have after running a
distance s, and the maximum taken over s on a fine grid.  The same modes as the dynamic run are
used, so modal truncation cancels in the ratio.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from vbi3d.schema_files import COLUMN_UNITS

__all__ = ["Envelope", "envelope_row", "seed_statistics", "static_response", "unit_of"]

# Column-name endings and the units they stand for (longest first): the study's schema
_SUFFIX_UNITS = COLUMN_UNITS

# Quantities where small is unfavourable: their percentile is taken from below.
LOWER_IS_WORSE = ("min_",)


def unit_of(name: str) -> str:
    """The unit a column name ends with (``"x10m.max_abs_az_m_s2"`` -> ``"m/s2"``); "" if none."""
    base = name.split(".")[-1]
    for suffix, unit in _SUFFIX_UNITS:
        if base.endswith(suffix):
            return unit
    return ""


class Envelope:
    """A table of sweep results: equal-length numpy columns, each with a unit.

    Attributes
    ----------
    columns : dict[str, ndarray]
        Column name -> values (float, int or str), in display order.
    units : dict[str, str]
        Column name -> unit (``"m"``, ``"m/s2"``, ``"km/h"``, ``"1"``; ``""`` for labels).
    attrs : dict
        Study metadata (scenario hash, static response, percentile, ...).

    Example
    -------
    >>> env = Envelope({"speed_kmh": np.array([100.0, 200.0]), "x10m.max_down_uz_m": np.array([1e-3, 2e-3])})
    >>> env.peak("x10m.max_down_uz_m")["speed_kmh"]
    200.0
    """

    stats: Envelope | None = None
    """Seed statistics of a seed study (set by :func:`vbi3d.post.sweep.sweep`), else None."""

    def __init__(self, columns: dict, units: dict | None = None, attrs: dict | None = None):
        self.columns = {k: np.asarray(v) for k, v in columns.items()}
        lengths = {k: len(v) for k, v in self.columns.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"columns differ in length: {lengths}")
        self.units = {k: (units or {}).get(k, unit_of(k)) for k in self.columns}
        self.attrs = dict(attrs or {})

    # -- access ------------------------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        return list(self.columns)

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name]
        except KeyError:
            raise KeyError(f"no column {name!r} (columns: {', '.join(self.columns)})") from None

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def row(self, i: int) -> dict:
        """Row ``i`` as a dict of Python scalars."""
        return {k: v[i].item() for k, v in self.columns.items()}

    def rows(self) -> list[dict]:
        return [self.row(i) for i in range(len(self))]

    def peak(self, name: str) -> dict:
        """The row where column ``name`` is largest (NaN ignored)."""
        return self.row(int(np.nanargmax(self[name])))

    def to_structured(self) -> np.ndarray:
        """The table as a numpy structured array (one field per column)."""
        dtype = [(k, v.dtype) for k, v in self.columns.items()]
        out = np.empty(len(self), dtype=dtype)
        for k, v in self.columns.items():
            out[k] = v
        return out

    @classmethod
    def from_rows(cls, rows: list[dict], units: dict | None = None,
                  attrs: dict | None = None) -> Envelope:
        """A table from rows (dicts); a key missing from a row is NaN (or "" for text)."""
        names: list[str] = []
        for r in rows:
            names += [k for k in r if k not in names]
        cols = {}
        for k in names:
            values = [r.get(k) for r in rows]
            if all(isinstance(v, str) or v is None for v in values):
                cols[k] = np.array(["" if v is None else v for v in values], dtype=str)
            elif all(isinstance(v, int | np.integer) and not isinstance(v, bool) for v in values):
                cols[k] = np.array(values, dtype=np.int64)
            else:
                cols[k] = np.array([np.nan if v is None else float(v) for v in values])
        return cls(cols, units, attrs)

    # -- files -------------------------------------------------------------------------------
    def to_csv(self, path: str | Path) -> Path:
        """Write a CSV file: a row of column names, a row of their units (SI; ``1`` for a
        dimensionless number), then the rows; floats with 7 significant digits (the full values
        are in the HDF5 file)."""
        path = Path(path)

        def write(f):
            w = csv.writer(f, lineterminator="\n")
            w.writerow(self.names)
            w.writerow([self.units[k] for k in self.names])
            for i in range(len(self)):
                w.writerow([_fmt(v[i]) for v in self.columns.values()])

        _atomic(path, write, "w")
        return path

    @classmethod
    def read_csv(cls, path: str | Path) -> Envelope:
        """Read a file written by :meth:`to_csv` (units from its units row, else from the
        column names).  A file that is not such a table (not UTF-8 text, no header, a blank or
        repeated column name, a row longer or shorter than the header) is an
        :class:`~vbi3d.config.InputError` naming the file and the line."""
        import io

        from vbi3d.config import InputError, read_text

        path = Path(path)
        text = read_text(path, "envelope table (CSV)")
        what = "a table written by 'vbi3d sweep'"
        try:
            rows = [(i, r) for i, r in enumerate(csv.reader(io.StringIO(text, newline="")), 1)
                    if r]
        except csv.Error as exc:
            raise InputError(str(path), "", f"not CSV text ({exc}): expected {what}") from None
        if not rows:
            raise InputError(str(path), "", f"empty: expected {what}, with a header row")
        header = rows[0][1]
        blank = [j + 1 for j, k in enumerate(header) if not k.strip()]
        if blank:
            raise InputError(str(path), "", f"line {rows[0][0]}: column {blank[0]} has no name: "
                                            f"expected {what}, with a header row")
        twice = sorted({k for k in header if header.count(k) > 1})
        if twice:
            raise InputError(str(path), "", f"line {rows[0][0]}: column {twice[0]!r} appears "
                                            "more than once")
        for i, r in rows[1:]:
            if len(r) != len(header):
                raise InputError(str(path), "", f"line {i} has {len(r)} values, the header "
                                                f"{len(header)}")
        body = [r for _, r in rows[1:]]
        units = None
        if body and all(c == unit_of(k) or not _is_number(c)  # the units row (vbi3d >= 0.2)
                        for c, k in zip(body[0], header, strict=True)):
            units, body = dict(zip(header, body[0], strict=True)), body[1:]
        cols = {k: _parse_column([r[j] for r in body]) for j, k in enumerate(header)}
        return cls(cols, units)

    @classmethod
    def read_study(cls, folder: str | Path) -> Envelope:
        """The envelope of a sweep folder (``STUDY/envelope.csv``); a clear error if it is not
        one."""
        from vbi3d.config import InputError

        csv = Path(folder) / "envelope.csv"
        if not csv.is_file():
            raise InputError(str(folder), "", "no envelope.csv: not a study folder written by "
                                              "'vbi3d sweep'")
        return cls.read_csv(csv)

    def to_hdf5(self, path: str | Path) -> Path:
        """Write an HDF5 file: one dataset per column with a ``units`` attribute; the file's
        attributes hold :attr:`attrs` and the provenance (:func:`vbi3d.solve.result.provenance`;
        ``scenario_sha256`` is the study's scenario hash)."""
        import json

        import h5py

        from vbi3d.solve.result import provenance

        path = Path(path)

        def write(tmp):
            with h5py.File(tmp, "w") as f:
                f.attrs["columns"] = json.dumps(self.names)
                # provenance, as in every vbi3d HDF5 file; a study's hash is its scenario's
                prov = provenance()
                prov["scenario_sha256"] = str(self.attrs.get("scenario_hash", ""))
                for k, v in {**prov, **self.attrs}.items():
                    f.attrs[k] = v if isinstance(v, str | int | float) else json.dumps(v)
                for k, v in self.columns.items():
                    if v.dtype.kind in "UO":
                        ds = f.create_dataset(k, data=v.astype(object),
                                              dtype=h5py.string_dtype())
                    else:
                        ds = f.create_dataset(k, data=v)
                    ds.attrs["units"] = self.units[k]

        _atomic(path, write, None)
        return path

    @classmethod
    def read_hdf5(cls, path: str | Path) -> Envelope:
        """Read a file written by :meth:`to_hdf5`; one without its ``columns`` attribute is an
        :class:`~vbi3d.config.InputError` naming the file."""
        import json

        import h5py

        from vbi3d.config import InputError

        with h5py.File(path, "r") as f:
            if "columns" not in f.attrs:  # the column order (schema_files.ENVELOPE @columns)
                raise InputError(str(path), "columns", "attribute missing: not an envelope "
                                                       "written by 'vbi3d sweep'")
            names = json.loads(f.attrs["columns"])
            cols, units = {}, {}
            for k in names:
                v = f[k][()]
                if f[k].dtype.kind == "O":
                    v = np.array([x.decode() if isinstance(x, bytes) else x for x in v], dtype=str)
                cols[k] = v
                units[k] = f[k].attrs.get("units", "")
            attrs = {k: v for k, v in f.attrs.items() if k != "columns"}
        return cls(cols, units, attrs)

    def __repr__(self) -> str:
        return f"Envelope({len(self)} rows: {', '.join(self.names[:6])}{', ...' if len(self.names) > 6 else ''})"


def _fmt(v) -> str:
    if isinstance(v, np.floating | float):
        return "nan" if math.isnan(v) else f"{float(v):.7g}"
    return str(v)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _parse_column(raw: list[str]) -> np.ndarray:
    try:
        return np.array([int(x) for x in raw], dtype=np.int64)
    except ValueError:
        pass
    try:
        return np.array([float(x) for x in raw])
    except ValueError:
        return np.array(raw, dtype=str)


def _atomic(path: Path, write, mode) -> None:
    """Write ``path`` through a temporary file in the same folder, then rename it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".part", dir=path.parent)
    try:
        if mode is None:
            os.close(fd)
            write(tmp)
        else:
            with os.fdopen(fd, mode, newline="") as f:
                write(f)
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


# -- rows ------------------------------------------------------------------------------------
def envelope_row(summary: dict, static: dict | None = None, *, dt: float | None = None) -> dict:
    """One envelope row (without speed and seed) from :meth:`vbi3d.solve.result.Result.summary`.

    Parameters
    ----------
    summary : dict
        The case's ``Result.summary()``.
    static : dict, optional
        :func:`static_response` of the study: section name -> {"uz_m": ...}; gives the DAF.
    dt : float, optional
        Time step of the run [s]: turns the count of steps with a lifted wheel into a time.
    """
    row: dict = {"status": summary.get("status", "")}
    for name, s in summary.get("sections", {}).items():
        down = s["max_down_uz_m"]
        row[f"{name}.max_down_uz_m"] = down
        row[f"{name}.max_abs_uy_m"] = s["max_abs_uy_m"]
        row[f"{name}.max_abs_rx_rad"] = s["max_abs_rx_rad"]
        row[f"{name}.max_abs_az_m_s2"] = s["max_abs_az_m_s2"]
        row[f"{name}.max_abs_ay_m_s2"] = s["max_abs_ay_m_s2"]
        st = (static or {}).get(name, {}).get("uz_m")
        row[f"{name}.daf_1"] = down / st if st and st > 0 else math.nan
    veh = summary.get("vehicles", {})
    for comp in ("z", "y"):
        values = [v[f"max_abs_body_a{comp}_m_s2"] for v in veh.values()
                  if f"max_abs_body_a{comp}_m_s2" in v]
        row[f"body.max_abs_a{comp}_m_s2"] = max(values) if values else math.nan
    ratio = summary.get("min_wheel_load_ratio")
    row["min_wheel_load_ratio_1"] = math.nan if ratio is None else ratio
    unl = summary.get("max_wheel_unloading")
    row["max_wheel_unloading_1"] = math.nan if unl is None else unl
    steps = summary.get("wheel_lift_steps", 0) or 0
    row["wheel_lift_time_s"] = steps * dt if dt else math.nan
    row["max_wheel_lift_m"] = summary.get("max_lift_m", 0.0) or 0.0
    lat = summary.get("max_wheel_rail_lateral_m")
    row["max_wheel_rail_lateral_m"] = math.nan if lat is None else lat
    for name, (value, unit) in summary.get("checks", {}).items():
        row[f"check.{_slug(name)}_{_unit_suffix(unit)}"] = value
    return row


def _slug(name: str) -> str:
    """'derailment quotient Y/Q' -> 'derailment_quotient_y_q' (a column-name stem)."""
    out = "".join(c.lower() if c.isalnum() else "_" for c in name)
    return "_".join(p for p in out.split("_") if p)


def _unit_suffix(unit: str) -> str:
    return {"1": "1", "m/s2": "m_s2", "m/s^2": "m_s2", "N": "N", "m": "m", "rad": "rad"}.get(
        unit, _slug(unit) or "1")


def seed_statistics(env: Envelope, percentile: float = 95.0) -> Envelope:
    """Mean and percentile over the seeds of each speed.

    Every numeric column ``c`` other than ``speed_kmh`` and ``seed`` gives ``c.mean`` and
    ``c.p<percentile>``.  The percentile is the unfavourable one: the upper ``percentile`` for
    maxima, the lower ``100 - percentile`` for columns whose name starts with ``min_`` (e.g. the
    minimum wheel-load ratio).  ``n_seeds_1`` counts the samples of each speed.
    """
    if not 0.0 <= percentile <= 100.0:
        raise ValueError(f"percentile must be within 0-100, got {percentile}")
    speeds = env["speed_kmh"]
    order = np.unique(speeds)
    tag = f"p{percentile:g}"
    rows = []
    for v in order:
        sel = speeds == v
        row: dict = {"speed_kmh": float(v), "n_seeds_1": int(sel.sum())}
        for k, col in env.columns.items():
            if k in ("speed_kmh", "seed") or col.dtype.kind not in "fiu":
                continue
            x = col[sel].astype(float)
            ok = x[~np.isnan(x)]
            low = k.split(".")[-1].startswith(LOWER_IS_WORSE)
            q = 100.0 - percentile if low else percentile
            row[f"{k}.mean"] = float(ok.mean()) if ok.size else math.nan
            row[f"{k}.{tag}"] = float(np.percentile(ok, q)) if ok.size else math.nan
        rows.append(row)
    units = {}
    for k in rows[0] if rows else ():
        base = k.rsplit(".", 1)[0] if k.endswith((".mean", f".{tag}")) else k
        units[k] = env.units.get(base, unit_of(base))
    return Envelope.from_rows(rows, units, {"percentile": percentile})


# -- static response -------------------------------------------------------------------------
def static_response(scenario, *, ds: float | None = None) -> dict:
    """Maximum static downward deflection of each output section under the scenario's trains.

    The static response of the modal bridge, ``sum_n phi_n(x_s) Q_n / omega_n^2``, to the
    trains' static wheel loads (see the module docstring), maximised over the distance s run by
    the trains; the trains are placed as in a run and all advance by s.

    Parameters
    ----------
    scenario : Scenario
    ds : float, optional
        Step of the position grid [m]; default: deck length / 2000, at most 0.05 m.

    Returns
    -------
    dict
        Section name -> ``{"x_m", "uz_m" (max downward static deflection, >= 0) [m],
        "distance_m" (distance run at that maximum) [m]}``.
    """
    from vbi3d.solve.system import build_system

    sc = scenario
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    bridge = system.bridge
    x0_deck, x1_deck = bridge.x_range
    if ds is None:
        ds = min(0.05, (x1_deck - x0_deck) / 2000.0)
    static = np.zeros(system.n_inputs)
    for unit in system.units:
        static[unit.inputs] = unit.static_forces
    vert = system.input_vertical & (static != 0.0)
    x_start = system.x[0]
    direction = np.sign(system.input_vx)
    # distance until every wheel has left the deck
    reach = np.where(direction > 0, x1_deck - x_start, x_start - x0_deck)
    s = np.arange(0.0, float(np.max(reach[vert], initial=0.0)) + ds, ds)
    omega2 = np.asarray(bridge.omega, dtype=float) ** 2
    axis = bridge.track()
    names, xs = sc.output.section_names, sc.output.sections
    phi = np.stack([axis.shapes([x]).z[:, 0] for x in xs], axis=0)  # (sections, m)
    best = np.zeros(len(xs))
    at = np.zeros(len(xs))
    chunk = max(1, 200_000 // max(1, int(vert.sum()) * bridge.n_modes))
    for j0 in range(0, len(s), chunk):
        sj = s[j0:j0 + chunk]
        Q = np.zeros((bridge.n_modes, len(sj)))
        for k, track in enumerate(system.tracks):
            sel = np.flatnonzero(vert & (system.input_track == k))
            if not sel.size:
                continue
            xw = x_start[sel][None, :] + direction[sel][None, :] * sj[:, None]  # (c, w)
            line = track.line.line
            z = line.evaluate(xw.ravel(), "z").reshape(-1, *xw.shape)
            rx = line.evaluate(xw.ravel(), "rx").reshape(-1, *xw.shape)
            psi = system.input_sign[sel] * (z + system.input_weight[sel] * rx)  # (m, c, w)
            Q += psi @ static[sel]
        uz = phi @ (Q / omega2[:, None])  # (sections, c); static loads are negative (down)
        down = -uz
        i = np.argmax(down, axis=1)
        val = down[np.arange(len(xs)), i]
        better = val > best
        best[better] = val[better]
        at[better] = sj[i[better]]
    return {n: {"x_m": float(x), "uz_m": float(b), "distance_m": float(a)}
            for n, x, b, a in zip(names, xs, best, at, strict=True)}
