"""Results of a run: numpy arrays in a tree that mirrors the HDF5 file.

Layout (every dataset carries a ``units`` attribute)::

    time                                   (n,)  s
    bridge/modal/q, qd, qa                 (n, m) modal coordinates and their rates
    bridge/modal/frequencies_hz, damping_ratio, types
    bridge/shapes/<line>/x_m, z, y, rx    mode shapes (modes, stations) along each deck line
    bridge/sections/<name>/uz, uy, rx      (n,)  deck axis displacements [m, rad]
    bridge/sections/<name>/az, ay, arx     (n,)  accelerations [m/s2, rad/s2]
    vehicles/<unit>/displacement/<dof>     (n,)  [m or rad]
    vehicles/<unit>/acceleration/<dof>     (n,)  [m/s2 or rad/s2]
    contact/vertical                       (n, wheels) wheel load on the rail, + downward [N]
    contact/lateral                        (n, wheels) lateral force on the rail, + to the
                                           train's left [N] (3D only)
    contact/static_vertical, wheel_names, lifted, gap
    contact/lateral_gap                    (n, wheels) wheel - rail lateral displacement at
                                           lateral contact springs [m] (wheelset DOFs)
    solver/iterations                      (n,)

The file is written to a temporary name and renamed when complete, so an interrupted run never
leaves a half-written file behind.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["Result", "load", "car_bodies"]

_ROT = ("roll", "pitch", "yaw", "rx", "ry", "rz")
_CAR_BODY = re.compile(r"^(body\d*)\.(x|y|z|roll|pitch|yaw)$")


def car_bodies(vehicles: dict) -> dict:
    """Car-body accelerations of a result's vehicles: ``{"<unit>/<body>": {"z": a, "y": a, ...}}``.

    A car body is a body named ``body`` (single cars) or ``body<N>`` (the N-th body of an
    articulated group)."""
    out: dict = {}
    for unit, v in vehicles.items():
        for dof, a in v.get("acceleration", {}).items():
            m = _CAR_BODY.match(dof)
            if m:
                out.setdefault(f"{unit}/{m.group(1)}", {})[m.group(2)] = np.asarray(a, float)
    return out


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
        Run metadata: ``status`` ("finished" or "failed"), ``message``, ``dt_s``, the scenario.
    """

    def __init__(self, data: dict, units: dict, attrs: dict):
        self.data, self.units, self.attrs = data, units, attrs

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
        return self.data.get("vehicles", {})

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
            ratio = c["vertical"][:, ok] / static[ok]
            out["min_wheel_load_ratio"] = float(np.min(ratio)) if ratio.size else None
            out["max_wheel_unloading"] = (
                float(np.max(1.0 - ratio)) if ratio.size else None
            )
            if "lateral_gap" in c and np.asarray(c["lateral_gap"]).size:
                out["max_wheel_rail_lateral_m"] = float(np.max(np.abs(c["lateral_gap"])))
            if "lifted" in c:
                lifted = np.asarray(c["lifted"])
                out["wheel_lift_steps"] = int(lifted.any(axis=1).sum())
                gap = np.asarray(c["gap"])
                out["max_lift_m"] = float(np.max(np.where(lifted, gap, 0.0), initial=0.0))
        it = self.data["solver"]["iterations"][1:]
        out["iterations_per_step"] = float(it.mean()) if it.size else 0.0
        out["max_iterations"] = int(it.max()) if it.size else 0
        return out

    # -- files -------------------------------------------------------------------------------
    def to_hdf5(self, path: str | Path) -> Path:
        """Write the result (atomically: temporary file, then rename)."""
        import h5py

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".part", dir=path.parent)
        os.close(fd)
        try:
            with h5py.File(tmp, "w") as f:
                for k, v in self.attrs.items():
                    f.attrs[k] = v if isinstance(v, str | int | float) else json.dumps(v)
                _write_group(f, self.data, self.units, "")
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        return path


def _write_group(group, tree: dict, units: dict, prefix: str) -> None:
    for key, value in tree.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            _write_group(group.create_group(key), value, units, path + "/")
            continue
        arr = np.asarray(value)
        if arr.dtype.kind in "UO":
            import h5py

            ds = group.create_dataset(key, data=arr.astype(object), dtype=h5py.string_dtype())
        elif arr.size >= 4096:  # time histories: byte-shuffled LZF, fast and lossless
            ds = group.create_dataset(key, data=arr, compression="lzf", shuffle=True)
        else:
            ds = group.create_dataset(key, data=arr)
        ds.attrs["units"] = units.get(path, "1")


def load(path: str | Path) -> Result:
    """Read a result file written by :meth:`Result.to_hdf5`."""
    import h5py

    path = Path(path)
    if not path.is_file():
        from vbi3d.config import InputError

        raise InputError(str(path), "", "result file not found")
    units: dict = {}

    def read(group, prefix):
        out = {}
        for key, item in group.items():
            p = f"{prefix}{key}"
            if isinstance(item, h5py.Group):
                out[key] = read(item, p + "/")
            else:
                value = item[()]
                if item.dtype.kind == "O":
                    value = np.array([v.decode() if isinstance(v, bytes) else v
                                      for v in np.atleast_1d(value)])
                out[key] = value
                units[p] = item.attrs.get("units", "1")
        return out

    with h5py.File(path, "r") as f:
        data = read(f, "")
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    return Result(data, units, attrs)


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
    # the shapes themselves, sampled along every line (ends and thirds of each segment), so a
    # results file describes the deformed deck without the model that made it
    shapes = {}
    for line_name, line in bridge.lines.items():
        xs = np.unique(np.concatenate([line.x0 + f * line.length for f in (0.0, 1 / 3, 2 / 3, 1.0)]))
        shapes[line_name] = {"x_m": xs, **{q: line.evaluate(xs, q) for q in ("z", "y", "rx")}}
        units[f"bridge/shapes/{line_name}/x_m"] = "m"
        for q in ("z", "y"):
            units[f"bridge/shapes/{line_name}/{q}"] = "m/(kg^0.5 m)"
        units[f"bridge/shapes/{line_name}/rx"] = "rad/(kg^0.5 m)"
    data["bridge"]["shapes"] = shapes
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

    vehicles = {}
    for k, unit in enumerate(system.units):
        if not unit.model.n_dofs or system.analysis.interaction == "moving-load":
            continue  # moving loads: the vehicles are not integrated
        run = system.runs[unit.run]
        key = f"{run.name}.{unit.model.name}#{k + 1}".replace("/", "_")
        disp, acc = {}, {}
        for j, dof in zip(unit.dofs, unit.model.dof_names, strict=True):
            disp[dof] = raw.u[:n, j]
            acc[dof] = raw.ua[:n, j]
            units[f"vehicles/{key}/displacement/{dof}"] = _dof_unit(dof)
            units[f"vehicles/{key}/acceleration/{dof}"] = _dof_unit(dof, "/s2")
        vehicles[key] = {"displacement": disp, "acceleration": acc}
    data["vehicles"] = vehicles

    vert = system.input_vertical
    static = np.concatenate([u.static_forces for u in system.units])
    order = np.concatenate([u.inputs for u in system.units])
    static_all = np.empty(system.n_inputs)
    static_all[order] = static
    names_all = np.array(system.input_names)
    contact = {
        "vertical": -raw.P[:n][:, vert],
        "static_vertical": -static_all[vert],
        "wheel_names": names_all[vert],
        "x": system.x[:n][:, vert],
        "lifted": raw.lifted[:n][:, vert],
        "gap": raw.gap[:n][:, vert],
    }
    units.update({"contact/vertical": "N", "contact/static_vertical": "N", "contact/x": "m",
                  "contact/gap": "m"})
    if (~vert).any():
        contact["lateral"] = raw.P[:n][:, ~vert]
        contact["lateral_names"] = names_all[~vert]
        # wheel - rail lateral displacement at lateral contact springs (wheelset DOFs)
        springs = np.zeros(system.n_inputs, dtype=bool)
        for unit in system.units:
            springs[unit.inputs[unit.model.contact_inputs]] = True
        contact["lateral_gap"] = raw.gap[:n][:, ~vert & springs]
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
    return Result(data, units, attrs)
