"""Model files in ``models/``: vehicles (``models/vehicles/*.toml``) and trains (``models/trains``).

A **vehicle file** names a template and gives its parameters (SI units, one key per field of the
template's parameter dataclass)::

    name = "ETR500Y passenger car"
    template = "car15"
    source = "Lagoscuro viaduct study (FADLESS), Appendix A"
    [parameters]
    body_mass_kg = 34231.0     # M2, Appendix A

A **train file** lists units, front first::

    name = "ICE-3 eight-car set"
    [[units]]
    vehicle = "ice3-motor-car"   # a vehicle file (name or path)
    count = 1                    # repeat this unit (default 1)
    gap_m = 0.0                  # clear distance from the previous unit [m] (default 0)
    [units.parameters]           # optional overrides of the vehicle's parameters
    front_overhang_m = 4.76

a unit may also be given inline with ``template = "moving_load"`` and ``[units.parameters]``;
or the train is generated: ``generator = "hslm_a"`` with a table ``[hslm_a]`` of ``N``, ``D_m``, ``d_m``,
``P_N``.  Names are matched without case, and ``_`` equals ``-``.
"""

from __future__ import annotations

from pathlib import Path

from vbi3d.config import InputError, Table, load_toml

from .multibody import VehicleModel
from .templates import TEMPLATES, build_vehicle
from .train import Train, hslm_a_units

__all__ = ["MODELS_DIR", "list_models", "load_vehicle", "load_train", "find_model"]

MODELS_DIR = Path(__file__).resolve().parents[1] / "models"
"""The bundled model files (``models/vehicles`` and ``models/trains``).  ``vbi3d/models`` is a
link to the repository's top-level ``models/``, so the files ship inside the package."""


def _norm(name: str) -> str:
    return name.strip().lower().replace("_", "-")


def list_models(kind: str | None = None) -> dict[str, list[str]]:
    """Names of the bundled models: ``{"vehicles": [...], "trains": [...]}``."""
    out = {}
    for k in ("vehicles", "trains"):
        if kind in (None, k):
            folder = MODELS_DIR / k
            out[k] = sorted(p.stem for p in folder.glob("*.toml")) if folder.is_dir() else []
    return out


_MODEL_FILES: dict = {}  # (folder, its mtime) -> {normalised name: path}


def _model_files(folder: Path) -> dict:
    """The model files of a folder by normalised name (read again when the folder changes)."""
    try:
        key = (folder, folder.stat().st_mtime_ns)
    except OSError:
        return {}
    if key not in _MODEL_FILES:
        files = {}
        for f in sorted(folder.glob("*.toml")):
            files.setdefault(_norm(f.stem), f)
        _MODEL_FILES[key] = files
    return _MODEL_FILES[key]


def find_model(name_or_path: str | Path, kind: str | None = None) -> Path:
    """Path of a model file from its name (``models/trains`` first, then ``models/vehicles``)
    or from a path to a ``.toml`` file."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.is_file():
        if not p.is_file():
            raise InputError(str(p), "", "model file not found")
        return p
    kinds = ("trains", "vehicles") if kind is None else (kind,)
    for k in kinds:
        f = _model_files(MODELS_DIR / k).get(_norm(str(name_or_path)))
        if f is not None:
            return f
    known = ", ".join(n for k in kinds for n in list_models(k)[k])
    where = " or ".join(f"models/{k}" for k in kinds)
    raise InputError("", "", f'no model "{name_or_path}" in {where} (known: {known})')


def _vehicle_from_table(t: Table, parameters: dict | None, dimension: str,
                        name: str | None = None) -> VehicleModel:
    title = name or t.str("name", None) or Path(t.source).stem
    t.str("name", None)
    template = t.str("template", choices=sorted(TEMPLATES))
    t.str("source", "")
    t.str("description", "")
    ptab = t.table("parameters", {})
    t.finish()
    if parameters:
        merged = dict(ptab.data)
        merged.update(parameters)
        ptab = Table(merged, f"{t.source} (with overrides {sorted(parameters)})", ptab.path,
                     schema=ptab.schema)
    try:
        return build_vehicle(template, ptab, dimension=dimension, name=title)
    except ValueError as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(t.source, "parameters", str(exc)) from None


def load_vehicle(name_or_path: str | Path, parameters: dict | None = None,
                 dimension: str = "3d") -> VehicleModel:
    """Build the vehicle of a vehicle file (name in ``models/vehicles`` or path).

    ``parameters`` override the file's ``[parameters]`` (same keys, SI units).
    """
    path = find_model(name_or_path, "vehicles")
    t = Table(load_toml(path), str(path), schema="vehicle")
    return _vehicle_from_table(t, parameters, dimension)


def load_train(name_or_path: str | Path, parameters: dict | None = None,
               dimension: str = "3d") -> Train:
    """A :class:`Train` from a train file, or a one-unit train from a vehicle file.

    Parameters
    ----------
    name_or_path : str or Path
        Name in ``models/trains`` or ``models/vehicles`` (``"ice3-8car"``, ``"sprung-mass"``),
        or the path of a ``.toml`` file.
    parameters : dict, optional
        Overrides of the vehicle parameters; for a train file they apply to every unit (each
        unit refuses keys its template does not know).
    dimension : {"3d", "2d"}
        "2d" builds the vertical-plane models (z and pitch; rail inputs ``axleK.z``).
    """
    if dimension not in ("3d", "2d"):
        raise InputError("", "dimension", f'expected "3d" or "2d", got {dimension!r}')
    path = find_model(name_or_path)
    t = Table(load_toml(path), str(path), schema="train")
    if "template" in t:  # a vehicle file
        v = _vehicle_from_table(Table(t.data, t.source, schema="vehicle"), parameters, dimension)
        return Train(v.name, (v,), source=str(path))
    name = t.str("name", path.stem)
    source = t.str("source", "")
    t.str("description", "")
    generator = t.str("generator", None, choices=("hslm_a",))
    units: list[VehicleModel] = []
    gaps: list[float] = []
    if generator == "hslm_a":
        g = t.table("hslm_a")
        N = g.int("N")  # bounds: vbi3d/schema.py, "train:hslm_a"
        D = g.float("D_m")
        d = g.float("d_m")
        P = g.float("P_N")
        g.finish()
        if parameters:
            raise InputError(str(path), "", "an HSLM train has no parameters to override")
        units = hslm_a_units(N, D, d, P, dimension=dimension, name=name)
        gaps = [0.0] * len(units)
    else:
        for u in t.tables("units"):
            vehicle = u.str("vehicle", None)
            template = u.str("template", None, choices=sorted(TEMPLATES))
            uname = u.str("name", None)
            count = u.int("count")  # defaults and bounds: vbi3d/schema.py, "train:units[]"
            gap = u.float("gap_m")
            ptab = u.table("parameters", {})
            u.finish()
            over = dict(ptab.data)
            if parameters:
                over.update(parameters)
            if (vehicle is None) == (template is None):
                raise InputError(u.source, u.path, 'give either "vehicle" (a vehicle file) or '
                                 '"template" (with [parameters]) for each unit')
            if template is not None:
                src = f"{u.source}: {u.path}" + (f" (with overrides {sorted(parameters)})"
                                                  if parameters else "")
                try:
                    model = build_vehicle(template, Table(over, src, "parameters",
                                                          schema=f"parameters.{template}:"),
                                          dimension=dimension, name=uname or template)
                except ValueError as exc:
                    if isinstance(exc, InputError):
                        raise
                    raise InputError(u.source, u.path, str(exc)) from None
            else:
                try:
                    vpath = (find_model(vehicle, "vehicles") if not Path(vehicle).suffix
                             else Path(path).parent / vehicle)
                except InputError as exc:
                    raise InputError(u.source, u.path, f'key "vehicle": {exc}') from None
                vt = Table(load_toml(vpath), str(vpath), schema="vehicle")
                model = _vehicle_from_table(vt, over or None, dimension, name=uname)
            for _ in range(count):
                units.append(model)
                gaps.append(gap)
        if not units:
            raise InputError(str(path), "", 'a train needs [[units]] or generator = "hslm_a"')
        gaps[0] = 0.0
    t.finish()
    return Train(name, tuple(units), tuple(gaps), source=source or str(path))
