"""The layout of every file vbi3d reads that is not a TOML table: results files (HDF5 written
by ``vbi3d run``), study folders (``vbi3d sweep``) and mode files (FE eigen-solutions).

Data only, like the TOML schema (:mod:`vbi3d.schema`, which writes both into
``docs/schema.md``).  The readers take their expectations from here: :func:`vbi3d.solve.result.
validate` the datasets a command reads, their shapes and units; the study readers
(:mod:`vbi3d.post.sweep`, :mod:`vbi3d.post.envelope`) the keys of ``study.json`` and of a case
record and the units of the envelope's column names; the mode readers (:mod:`vbi3d.io.table`,
:mod:`vbi3d.io.uff`, :mod:`vbi3d.io.meshio_modes`) their column, array, dataset and point-data
names.

An entry's path is a dataset (``bridge/modal/q``), a file attribute (``@status``), a group
attribute (``vehicles/<train>/<car>@name``), a key (``scenario_hash``), a column or an array
name; ``<...>`` stands for any name (a section, a line, a mode number k).  Shapes are written
in symbols: n time steps, m modes, w vertical wheel inputs, l lateral wheel inputs, g lateral
contact springs, s stations and e segments of a deck line, N nodes, M modes of a mode file.
Units are SI (``km/h`` aside); ``1`` is a pure number or a value without a unit (a name).
This module imports no other module.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Entry", "FileKind", "FILES", "COMPONENTS", "COLUMN_UNITS", "MODE_PREFIXES",
           "file_kind", "file_kinds", "entry", "entries", "required", "dims"]


@dataclass(frozen=True)
class Entry:
    """One dataset, attribute, key, column or array of a file.

    ``what`` says which of these it is; ``kind`` its values (``float``, ``int``, ``bool``,
    ``str``, ``json`` (text holding JSON), ``object``); ``shape`` in symbols (``"(n, m)"``,
    ``"()"`` one value, ``""`` not an array); ``required`` True when a reader refuses a file
    without it, or the path of the entry whose presence makes it required; ``written`` when the
    command that writes the file writes it (``"always"``, a condition; ``""`` for a file vbi3d
    does not write); ``checked`` whether the reader refuses another unit than ``unit``;
    ``aliases`` other names read the same; ``choices`` the values accepted."""

    path: str
    what: str
    kind: str
    shape: str = ""
    unit: str = ""
    doc: str = ""
    required: bool | str = False
    written: str = ""
    checked: bool = False
    aliases: tuple[str, ...] = ()
    choices: tuple = ()


@dataclass(frozen=True)
class FileKind:
    """A kind of file: its name (``vbi3d keys <name>``), title, a line on what it is, where it
    lies (``files``), the file extensions its reader claims, its entries and the rules that are
    not one entry (``notes``)."""

    name: str
    title: str
    doc: str
    entries: tuple[Entry, ...]
    files: str = ""
    extensions: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()


def _ds(path, kind, shape, unit, doc, required=False, written="always", checked=False):
    return Entry(path, "dataset", kind, shape, unit, doc, required, written, checked)


def _at(path, kind, doc, unit="", required=False, written="always", choices=()):
    return Entry(path, "attribute", kind, "", unit, doc, required, written, choices=choices)


_SEC = "bridge/sections/<section>"
_SHAPES = "bridge/shapes/<line>"
_SHAPE_UNIT = "m/(kg^0.5 m)"  # a shape per unit modal coordinate
_ROT_SHAPE_UNIT = "rad/(kg^0.5 m)"
_VEH = "vehicles/<train>/<car>"
_3D = "3D runs with lateral wheel inputs"

RESULTS = FileKind(
    "results", "Results file (HDF5)",
    "the time histories of a run, written by 'vbi3d run'; every dataset has a units "
    "attribute (\"1\": a pure number, or a file written without units, taken as SI)", (
        _ds("time", "float", "(n,)", "s", "time of each kept step: finite and increasing, "
            "n >= 1", True, checked=True),
        _ds("bridge/modal/q", "float", "(n, m)", "kg^0.5 m", "modal coordinates (shapes of "
            "unit modal mass)", checked=True),
        _ds("bridge/modal/qd", "float", "(n, m)", "kg^0.5 m/s", "modal velocities"),
        _ds("bridge/modal/qa", "float", "(n, m)", "kg^0.5 m/s2", "modal accelerations",
            checked=True),
        _ds("bridge/modal/frequencies_hz", "float", "(m,)", "Hz", "natural frequencies",
            checked=True),
        _ds("bridge/modal/damping_ratio", "float", "(m,)", "1", "modal damping ratios"),
        _ds("bridge/modal/types", "str", "(m,)", "1", "mode type (vertical, lateral, "
            "torsional, ...)"),
        _ds(f"{_SHAPES}/x_m", "float", "(s,)", "m", "stations of a deck line (ends and thirds "
            "of each segment)"),
        _ds(f"{_SHAPES}/z", "float", "(m, s)", _SHAPE_UNIT, "vertical shapes at the stations"),
        _ds(f"{_SHAPES}/y", "float", "(m, s)", _SHAPE_UNIT, "lateral shapes at the stations"),
        _ds(f"{_SHAPES}/rx", "float", "(m, s)", _ROT_SHAPE_UNIT, "twist at the stations"),
        _ds(f"{_SHAPES}/x0_m", "float", "(e,)", "m", "start of each segment of the line"),
        _ds(f"{_SHAPES}/length_m", "float", "(e,)", "m", "length of each segment"),
        _ds(f"{_SHAPES}/coef_z", "float", "(m, e, 4)", _SHAPE_UNIT, "cubic coefficients of "
            "z in xi = (x - x0)/length, powers 0..3"),
        _ds(f"{_SHAPES}/coef_y", "float", "(m, e, 4)", _SHAPE_UNIT, "cubic coefficients of y"),
        _ds(f"{_SHAPES}/coef_rx", "float", "(m, e, 4)", _ROT_SHAPE_UNIT, "polynomial "
            "coefficients of rx"),
        _ds("bridge/tracks/<track>/line", "str", "()", "1", "the deck line the track lies on"),
        _ds("bridge/tracks/<track>/eccentricity_m", "float", "()", "m", "offset e of the track "
            "from its line: rail z = u_z + e rx"),
        _ds("bridge/tracks/<track>/height_m", "float", "()", "m", "height h of the rail above "
            "its line: rail y = u_y - h rx"),
        Entry("bridge/sections", "group", "", "", "", "the output sections: at least one",
              True, "always"),
        _ds(f"{_SEC}/uz", "float", "(n,)", "m", "vertical displacement of the deck axis",
            True, checked=True),
        _ds(f"{_SEC}/uy", "float", "(n,)", "m", "lateral displacement", True, checked=True),
        _ds(f"{_SEC}/rx", "float", "(n,)", "rad", "twist", True, checked=True),
        _ds(f"{_SEC}/az", "float", "(n,)", "m/s2", "vertical acceleration", True,
            checked=True),
        _ds(f"{_SEC}/ay", "float", "(n,)", "m/s2", "lateral acceleration", True, checked=True),
        _ds(f"{_SEC}/arx", "float", "(n,)", "rad/s2", "angular acceleration about x", True,
            checked=True),
        _ds(f"{_SEC}/x_m", "float", "()", "m", "position of the section (one value)", True),
        Entry("vehicles", "group", "", "", "", "the vehicle units, by train and car "
              "(empty for moving loads)", False, "always"),
        _ds(f"{_VEH}/displacement/<dof>", "float", "(n,)", "m or rad", "a DOF's displacement "
            "(rad for roll, pitch, yaw, rx, ry, rz)", written="units with DOFs (not moving "
            "loads)"),
        _ds(f"{_VEH}/acceleration/<dof>", "float", "(n,)", "m/s2 or rad/s2", "a DOF's "
            "acceleration", written="units with DOFs (not moving loads)"),
        _at(f"{_VEH}@name", "str", "the vehicle model's display name",
            written="units with DOFs"),
        _at(f"{_VEH}@train", "str", "the train's name", written="units with DOFs"),
        _at(f"{_VEH}@position", "int", "position of the unit in its train, from the front "
            "(1-based)", written="units with DOFs"),
        _ds("contact/vertical", "float", "(n, w)", "N", "wheel load on the rail, + downward",
            checked=True),
        _ds("contact/static_vertical", "float", "(w,)", "N", "static wheel load",
            "contact/vertical", checked=True),
        _ds("contact/wheel_names", "str", "(w,)", "1", "wheel names: unit id and rail input "
            "(train1/car05/axle2.left.z)"),
        _ds("contact/lifted", "bool", "(n, w)", "1", "wheel off the rail (for rail-following "
            "wheels: load in tension)"),
        _ds("contact/gap", "float", "(n, w)", "m", "wheel-rail gap (> 0 lifted)"),
        _ds("contact/x", "float", "(n, w)", "m", "position of each wheel along the bridge"),
        _ds("contact/rail_following", "bool", "(w,)", "1", "wheels of rail-following "
            "wheelsets"),
        _ds("contact/lateral", "float", "(n, l)", "N", "lateral force on the rail, + to the "
            "train's left", written=_3D),
        _ds("contact/lateral_names", "str", "(l,)", "1", "names of the lateral inputs",
            written=_3D),
        _ds("contact/lateral_gap", "float", "(n, g)", "m", "wheel - rail lateral displacement "
            "at lateral contact springs (wheelset DOFs)", written=_3D),
        _ds("solver/iterations", "int", "(n,)", "1", "wheel-rail iterations of each step"),
        _at("@status", "str", "how the run ended", required=True,
            choices=("finished", "failed", "interrupted")),
        _at("@message", "str", "why a run failed (empty when finished)"),
        _at("@dt_s", "float", "the time step (1 s when absent)", "s"),
        _at("@interaction", "str", "the analysis's interaction (vbi, moving-load)"),
        _at("@dimension", "str", "2d or 3d"),
        _at("@coupling", "str", "the analysis's wheel-rail coupling"),
        _at("@warnings", "json", "the run's warnings (a JSON array)"),
        _at("@scenario_source", "str", "the scenario file", written="runs of a scenario"),
        _at("@scenario", "json", "the scenario's data (a JSON object)",
            written="runs of a scenario"),
        _at("@vbi3d_version", "str", "the vbi3d version that wrote the file"),
        _at("@created_utc", "str", "when (ISO 8601, UTC, to the second)"),
        _at("@scenario_sha256", "str", "SHA-256 of the scenario's data as canonical JSON "
            "(empty without a scenario)"),
        _at("@platform", "str", "operating system, Python and numpy versions"),
    ), files="RUN.h5 (vbi3d run -o), STUDY/cases/<case>.h5 (vbi3d sweep --keep-histories)",
    extensions=(".h5",),
    notes=("A dataset of 4096 values or more is gzip-compressed (byte-shuffled, level 4).",
           "load() refuses a file (one line naming the file and the dataset) that lacks a "
           "required entry, has a time history whose first dimension is not n, NaN or "
           "infinity in a float dataset, a unit other than the one listed for a checked "
           "entry, qd or qa with other modes than q, frequencies_hz not m, a contact history "
           "or static_vertical not w wheels, @scenario or @warnings that is not JSON, or "
           "@dt_s not > 0."))

# -- study folders ---------------------------------------------------------------------------
COLUMN_UNITS = (
    ("_rad_s2", "rad/s2"), ("_m_s2", "m/s2"), ("_kmh", "km/h"), ("_rad", "rad"),
    ("_N", "N"), ("_m", "m"), ("_s", "s"), ("_1", "1"),
)
"""The ending of an envelope column's name and the unit it stands for (longest first): the
last dotted part of a name ends with its unit (``x10m.max_abs_az_m_s2``: m/s2; ``_1`` a pure
number); a name without one of these endings has no unit (a label)."""


def _key(path, kind, doc, unit="", required=False, written="always", shape=""):
    return Entry(path, "key", kind, shape, unit, doc, required, written)


def _col(path, kind, unit, doc, written="always"):
    return Entry(path, "column", kind, "(cases,)", unit, doc, False, written)


STUDY = FileKind(
    "study", "Study file (study.json)",
    "what a study folder of 'vbi3d sweep' was run with (JSON object)", (
        _key("format", "str", 'the layout: "vbi3d-sweep/1"'),
        _key("scenario_hash", "str", "SHA-256 of what decides a case's result but its speed "
             "(and seed): a resumed sweep refuses another scenario", required=True),
        _key("scenario_source", "str", "the scenario file"),
        _key("seeds", "bool", "a seed study (cases of speed and seed)"),
        _key("scenario", "object", "the scenario's data"),
        _key("static.<section>.x_m", "float", "position of the section", "m"),
        _key("static.<section>.uz_m", "float", "maximum static downward deflection (the DAF's "
             "denominator)", "m"),
        _key("static.<section>.distance_m", "float", "distance run by the train at that "
             "maximum", "m"),
    ), files="STUDY/study.json", extensions=(".json",))

CASE = FileKind(
    "study.case", "Case record (cases/<case>.json)",
    "one finished case of a study, written last (its presence is the proof the case is done)", (
        _key("speed_kmh", "float", "the train speed", "km/h", required=True),
        _key("seed", "int", "the irregularity seed (null in a speed sweep)"),
        _key("scenario_hash", "str", "the study's scenario hash (a record of another hash is "
             "computed again)", required=True),
        _key("row", "object", "the case's envelope row (its columns below)", required=True),
        _key("summary", "object", "the run's summary (maxima per section and vehicle, wheel "
             "loads, iterations) and its checks' governing values"),
        _key("wall_s", "float", "wall time of the case", "s"),
        _key("worker", "object", "the process that ran it: pid, blas_threads, os_threads, "
             "cpu_s"),
    ), files="STUDY/cases/v<speed>.json, STUDY/cases/v<speed>_s<seed>.json (speed in km/h, "
             "e.g. v250.0_s1)", extensions=(".json",))

ENVELOPE = FileKind(
    "study.envelope", "Envelope (envelope.csv, envelope.h5)",
    "one row per finished case; CSV: a row of names, a row of units, then the rows (7 "
    "significant digits); HDF5: a dataset per column with its units attribute", (
        Entry("speed_kmh", "column", "float", "(cases,)", "km/h", "the train speed (the plot "
              "and report commands refuse an envelope without it)", True, "always"),
        _col("seed", "int", "", "the irregularity seed", "seed studies"),
        _col("status", "str", "", "how the run ended (finished, failed)"),
        _col("<section>.max_down_uz_m", "float", "m", "maximum downward deflection"),
        _col("<section>.max_abs_uy_m", "float", "m", "maximum lateral displacement"),
        _col("<section>.max_abs_rx_rad", "float", "rad", "maximum twist"),
        _col("<section>.max_abs_az_m_s2", "float", "m/s2", "peak vertical acceleration "
             "(unfiltered)"),
        _col("<section>.max_abs_ay_m_s2", "float", "m/s2", "peak lateral acceleration"),
        _col("<section>.daf_1", "float", "1", "dynamic amplification: max_down_uz_m over the "
             "static deflection (study.json static)"),
        _col("body.max_abs_az_m_s2", "float", "m/s2", "peak vertical car-body acceleration "
             "over the cars"),
        _col("body.max_abs_ay_m_s2", "float", "m/s2", "peak lateral car-body acceleration"),
        _col("min_wheel_load_ratio_1", "float", "1", "smallest wheel load over the static"),
        _col("max_wheel_unloading_1", "float", "1", "largest 1 - wheel load / static"),
        _col("wheel_lift_time_s", "float", "s", "time with a wheel lifted"),
        _col("max_wheel_lift_m", "float", "m", "largest wheel lift"),
        _col("max_wheel_rail_lateral_m", "float", "m", "largest wheel - rail lateral "
             "displacement"),
        _col("check.<check>_<unit>", "float", "from the name", "a check's governing value "
             "('vbi3d check' defaults; the name's ending is its unit)"),
        Entry("@columns", "attribute", "json", "", "", "the column names in order (HDF5)",
              False, "always"),
        Entry("@scenario_hash", "attribute", "str", "", "", "the study's scenario hash (HDF5)",
              False, "always"),
        Entry("@static", "attribute", "json", "", "", "the static response (HDF5)", False,
              "always"),
        Entry("@scenario_source", "attribute", "str", "", "", "the scenario file (HDF5)",
              False, "always"),
        *(Entry(f"@{k}", "attribute", "str", "", "", f"{doc} (HDF5)", False, "always")
          for k, doc in (("vbi3d_version", "the vbi3d version that wrote the file"),
                         ("created_utc", "when (ISO 8601, UTC, to the second)"),
                         ("scenario_sha256", "the study's scenario hash"),
                         ("platform", "operating system, Python and numpy versions"))),
    ), files="STUDY/envelope.csv, STUDY/envelope.h5", extensions=(".csv", ".h5"),
    notes=("A column's unit is the ending of its name: " + ", ".join(
        f"`{s}` {u}" for s, u in COLUMN_UNITS) + "; a name without one of them is a label.",
           "Seed studies also write stats.csv/.h5: speed_kmh, n_seeds_1 (samples of the "
           "speed), and for every numeric column c but speed_kmh and seed, c.mean and "
           "c.p<percentile> (the unfavourable percentile: from below for names starting "
           "min_), with c's unit; HDF5 attribute percentile."))

# -- mode files ------------------------------------------------------------------------------
COMPONENTS = ("ux", "uy", "uz", "rx", "ry", "rz")
"""Order of a node's shape components (the frame's DOF order): translations [m], rotations
[rad] per unit modal coordinate."""

MODE_PREFIXES = ("mode", "eigenmode", "eigen_mode", "phi")
"""Names of a mode-shape point data of a mesh file: one of these, an optional separator (space,
``_`` or ``-``) and the mode number, case-insensitive (``mode_3``, ``Mode3``, ``eigenmode-3``);
``_rotation`` (or ``_rotations``) after it names its rotations."""

_ANY = "the mode file, as [bridge.modes] file (format from the extension unless format = ...)"
_FE_UNITS = ("Lengths and masses are in the FE model's units, as [bridge.modes] length_unit and "
             "mass_unit (or length_scale) say; the units listed are those of a model in m and kg.")

MODES_CSV = FileKind(
    "modes.csv", "Mode file: CSV table",
    "comma separated, one header row, one row per node; comment lines (#) of the form "
    "'key = v1, v2, ...' give frequencies_hz and modal_masses_kg, other comments are ignored", (
        Entry("node", "column", "int", "(N,)", "", "FE node number", True,
              aliases=("node_id", "id")),
        Entry("x", "column", "float", "(N,)", "m", "node coordinate x", True),
        Entry("y", "column", "float", "(N,)", "m", "node coordinate y", True),
        Entry("z", "column", "float", "(N,)", "m", "node coordinate z", True),
        Entry("ux_<k>", "column", "float", "(N,)", "m", "translation of mode k (a translation "
              "column left out reads as zero; at least one mode column)"),
        Entry("uy_<k>", "column", "float", "(N,)", "m", "translation of mode k"),
        Entry("uz_<k>", "column", "float", "(N,)", "m", "translation of mode k"),
        Entry("rx_<k>", "column", "float", "(N,)", "rad", "rotation of mode k (rx, ry, rz for "
              "every mode or for none)"),
        Entry("ry_<k>", "column", "float", "(N,)", "rad", "rotation of mode k"),
        Entry("rz_<k>", "column", "float", "(N,)", "rad", "rotation of mode k"),
        Entry("frequencies_hz", "comment", "float", "(M,)", "Hz", "natural frequencies, in "
              "mode-number order"),
        Entry("modal_masses_kg", "comment", "float", "(M,)", "kg", "modal masses (without "
              "them the shapes are taken as mass-normalised)"),
    ), files=_ANY, extensions=(".csv",), notes=(_FE_UNITS,))

MODES_NPZ = FileKind(
    "modes.npz", "Mode file: NPZ archive (numpy.savez)",
    "arrays by name", (
        Entry("node_ids", "array", "int", "(N,)", "", "FE node numbers", True),
        Entry("coordinates", "array", "float", "(N, 3)", "m", "node coordinates", True),
        Entry("shapes", "array", "float", "(N, 3 or 6, M)", "m, rad", "nodal shapes: ux, uy, "
              "uz [m] and rx, ry, rz [rad]", True),
        Entry("frequencies_hz", "array", "float", "(M,)", "Hz", "natural frequencies"),
        Entry("modal_masses_kg", "array", "float", "(M,)", "kg", "modal masses"),
        Entry("mode_numbers", "array", "int", "(M,)", "", "mode numbers (default 1, 2, ...)"),
        Entry("set_<name>", "array", "int", "(nodes,)", "", "node set <name>: its node ids"),
    ), files=_ANY, extensions=(".npz",), notes=(_FE_UNITS,))

MODES_UFF = FileKind(
    "modes.uff", "Mode file: universal file (UFF/UNV)",
    "nodes from dataset 2411 (or 15), one mode per dataset 55 of analysis type 2 (normal "
    "mode); the fields as pyuff names them", (
        Entry("2411.node_nums", "field", "int", "(N,)", "", "node numbers (dataset 2411 or "
              "15)", True, aliases=("15.node_nums",)),
        Entry("2411.x", "field", "float", "(N,)", "m", "node coordinates, in the global "
              "system as written (the displacement systems are not applied)", True,
              aliases=("15.x",)),
        Entry("2411.y", "field", "float", "(N,)", "m", "node coordinate y", True,
              aliases=("15.y",)),
        Entry("2411.z", "field", "float", "(N,)", "m", "node coordinate z", True,
              aliases=("15.z",)),
        Entry("55.analysis_type", "field", "int", "()", "", "2: normal mode (datasets 55 of "
              "other types are not read)", True, choices=(2,)),
        Entry("55.n_data_per_node", "field", "int", "()", "", "values per node: 3 (ux, uy, "
              "uz) or 6 (ux .. rz), the same in every mode", choices=(3, 6)),
        Entry("55.node_nums", "field", "int", "(nodes,)", "", "nodes of the mode (those left "
              "out have zero shape)", True),
        Entry("55.r<c>", "field", "float", "(nodes,)", "m or rad", "component c = 1..3 or "
              "1..6 (ux, uy, uz, rx, ry, rz)", True),
        Entry("55.freq", "field", "float", "()", "Hz", "natural frequency (0: not given)"),
        Entry("55.modal_m", "field", "float", "()", "kg", "modal mass, record 8 field 2 "
              "(0: not given)"),
        Entry("55.mode_n", "field", "int", "()", "", "mode number"),
    ), files=_ANY, extensions=(".uff", ".unv"),
    notes=("Other datasets (dataset 58 function records, 164 units, ...) are not read.",
           _FE_UNITS))

MODES_MESH = FileKind(
    "modes.meshio", "Mode file: any mesh format meshio reads",
    "VTU/VTK, XDMF, Gmsh, Abaqus .inp, Nastran ...: the mesh's points are the nodes, its "
    "point sets and cell sets (the nodes of their cells) the node sets", (
        Entry("mode_<k>", "point data", "float", "(N, 3 or 6)", "m, rad", "shape of mode k: "
              "ux, uy, uz (and rx, ry, rz); names: " + ", ".join(MODE_PREFIXES) + ", a "
              "separator and k, any case", True),
        Entry("mode_<k>_rotation", "point data", "float", "(N, 3)", "rad", "rotations of a "
              "3-component mode_<k>", aliases=("mode_<k>_rotations",)),
        Entry("node_id", "point data", "int", "(N,)", "", "FE node numbers (default 1, 2, ... "
              "in file order)", aliases=("node_ids", "nastran:ref", "node_number")),
        Entry("frequencies_hz", "field data", "float", "(M,)", "Hz", "natural frequencies, in "
              "mode-number order", aliases=("frequencies", "frequency_hz", "freq_hz")),
        Entry("modal_masses_kg", "field data", "float", "(M,)", "kg", "modal masses",
              aliases=("modal_masses", "modal_mass_kg", "generalized_masses")),
    ), files=_ANY + "; the reader of a file whose extension no other reader claims",
    extensions=(),
    notes=(_FE_UNITS, "The readers refuse (one line naming the file) NaN or infinity, frequencies that "
           "are not positive, node ids or mode numbers that appear twice, and shapes that are "
           "not 3 or 6 components per node.",))

FILES: dict[str, FileKind] = {f.name: f for f in (RESULTS, STUDY, CASE, ENVELOPE, MODES_CSV,
                                                  MODES_NPZ, MODES_UFF, MODES_MESH)}
"""Every file kind by name."""


def file_kind(name: str) -> FileKind:
    """The file kind ``name`` (``"results"``, ``"modes.csv"``)."""
    return FILES[name]


def file_kinds(name: str) -> list[FileKind]:
    """The file kinds ``name`` names: itself and those below it (``"modes"``: every mode file,
    ``"study"``: study.json, the case records and the envelope)."""
    return [f for k, f in FILES.items() if k == name or k.startswith(name + ".")]


def entries(kind: str, prefix: str = "", what: str | None = None) -> list[Entry]:
    """The entries of file kind ``kind`` whose path starts with ``prefix`` (of one ``what``)."""
    return [e for e in FILES[kind].entries if e.path.startswith(prefix)
            and (what is None or e.what == what)]


def entry(kind: str, path: str) -> Entry:
    """The entry ``path`` of file kind ``kind`` (a KeyError if it has none)."""
    for e in FILES[kind].entries:
        if e.path == path:
            return e
    raise KeyError(f"{kind}: no entry {path!r}")


def required(kind: str, what: str | None = None) -> list[str]:
    """The paths a reader of ``kind`` refuses a file without (unconditionally), in order."""
    return [e.path for e in entries(kind, what=what) if e.required is True]


def dims(shape: str) -> tuple[str, ...]:
    """The symbols of a shape: ``"(n, m)"`` -> ``("n", "m")``, ``"()"`` -> ``()``."""
    inner = shape.strip().strip("()")
    return tuple(p.strip() for p in inner.split(",") if p.strip())
