"""The layouts of the files that are not TOML tables (vbi3d/schema_files.py) against the files
vbi3d writes and reads.

Independent answers: the files themselves.  A results file of a real run (3D, a car with
wheelset DOFs, so that every conditional entry is written), a 2-case study folder and the
mode files bundled with the examples hold exactly what the schema declares: every dataset,
attribute, key or column matches an entry, with the entry's unit, value type and shape (the
symbols n, m, w, ... bound once per file); every entry that is always written is there; and a
file with one required entry removed, in turn for each, is refused with one line naming the
file and the entry.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from vbi3d import schema_files as sf
from vbi3d.config import InputError

ROOT = Path(__file__).resolve().parents[1]
BOX = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 5.0, "Iy_m4": 4.0, "Iz_m4": 10.0, "J_m4": 4.0,
       "mass_kg_per_m": 15000.0, "polar_mass_kgm2_per_m": 1.0e5}
KINDS = {"float": "f", "int": "iu", "bool": "b", "str": "OSU"}
ROTATIONS = ("roll", "pitch", "yaw", "rx", "ry", "rz")


def _scenario(interaction="vbi", dimension="3d", train=None) -> dict:
    return {
        "bridge": {"n_modes": 4, "damping_ratio": 0.02, "beam": {
            "spans_m": [10.0], "elements_per_span": 4, "section": BOX}},
        "train": [train or {"model": "ice3-trailer-car", "speed_kmh": 200.0}],
        "analysis": {"interaction": interaction, "dimension": dimension, "dt_s": 2e-3,
                     "free_vibration_s": 0.0, "approach_m": 1.0},
        "output": {"sections_m": [5.0], "section_names": ["mid"]},
    }


def _pattern(path: str, sep: str = "/") -> re.Pattern:
    """An entry's path as a regex: ``<name>`` is one path part (no ``sep``)."""
    parts = re.split(r"(<[^>]+>)", path)
    return re.compile("".join(f"[^{re.escape(sep)}]+" if p.startswith("<") else re.escape(p)
                              for p in parts))


def _match(kind: str, path: str, what=None, sep: str = "/") -> sf.Entry | None:
    hits = [e for e in sf.entries(kind, what=what) if _pattern(e.path, sep).fullmatch(path)]
    return hits[0] if hits else None


# -- results files ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    import warnings

    import vbi3d
    from vbi3d.scenario import Scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the coarse step of this small case is said
        r = vbi3d.run(Scenario.from_dict(_scenario(), "tiny.toml"))
    assert r.success, r.message
    path = tmp_path_factory.mktemp("run") / "run.h5"
    r.to_hdf5(path)
    return path


def _contents(path):
    """(datasets {path: (shape, dtype kind, units)}, groups {path: attrs}, file attrs)."""
    datasets, groups = {}, {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                unit = obj.attrs.get("units", "")
                datasets[name] = (obj.shape, obj.dtype.kind,
                                  unit.decode() if isinstance(unit, bytes) else str(unit))
            else:
                groups[name] = dict(obj.attrs)

        f.visititems(visit)
        attrs = dict(f.attrs)
    return datasets, groups, attrs


def _check_value(kind: str, value, where: str) -> None:
    if kind == "json":
        json.loads(value)
    elif kind == "int":
        assert isinstance(value, int | np.integer), where
    elif kind == "float":
        assert isinstance(value, float | np.floating), where
    elif kind == "str":
        assert isinstance(value, str | bytes), where


def _check_results_layout(path, every_entry: bool) -> None:
    datasets, groups, attrs = _contents(path)
    bound: dict = {}
    seen: set[str] = set()
    problems = []
    for name, (shape, dkind, unit) in sorted(datasets.items()):
        e = _match("results", name, "dataset")
        if e is None:
            problems.append(f"{name}: written, not in the schema")
            continue
        seen.add(e.path)
        units = e.unit.split(" or ")
        if unit not in units:
            problems.append(f"{name}: unit {unit!r}, schema {e.unit!r}")
        if len(units) == 2 and unit != units[name.split(".")[-1] in ROTATIONS]:
            problems.append(f"{name}: unit {unit!r} for this DOF")
        if dkind not in KINDS[e.kind]:
            problems.append(f"{name}: dtype kind {dkind!r}, schema {e.kind}")
        symbols = sf.dims(e.shape)
        if len(symbols) != len(shape):
            problems.append(f"{name}: shape {shape}, schema {e.shape}")
            continue
        for sym, size in zip(symbols, shape, strict=True):
            if sym.isdigit():
                ok = size == int(sym)
            else:  # a line's stations and segments are its own; the rest the file's
                scope = name.rsplit("/", 1)[0] if sym in ("s", "e") else ""
                ok = bound.setdefault((sym, scope), size) == size
            if not ok:
                problems.append(f"{name}: {sym} = {size}, elsewhere {bound[(sym, scope)]}")
    for name, value in attrs.items():
        e = _match("results", f"@{name}", "attribute")
        if e is None:
            problems.append(f"@{name}: written, not in the schema")
            continue
        seen.add(e.path)
        _check_value(e.kind, value, name)
        if e.choices and value not in e.choices:
            problems.append(f"@{name} = {value!r}, schema {e.choices}")
    for group, gattrs in groups.items():
        e = _match("results", group, "group")
        if e is not None:
            seen.add(e.path)
        for name, value in gattrs.items():
            e = _match("results", f"{group}@{name}", "attribute")
            if e is None:
                problems.append(f"{group}@{name}: written, not in the schema")
                continue
            seen.add(e.path)
            _check_value(e.kind, value, f"{group}@{name}")
    assert bound[("n", "")] == datasets["time"][0][0]
    # what is always written (and what is required), for every instance of its parent
    names = set(datasets) | set(groups) | {f"@{a}" for a in attrs} | {
        f"{g}@{a}" for g, ga in groups.items() for a in ga}
    for e in sf.FILES["results"].entries:
        if e.written != "always" and e.required is not True:
            continue
        leaf_sep = "@" if "@" in e.path else "/"
        parent, _, leaf = e.path.rpartition(leaf_sep)
        if "<" in leaf:
            continue  # any name: none needs to be there
        parents = [""] if not parent else [g for g in groups if _pattern(parent).fullmatch(g)]
        if "<" not in parent and parent and parent not in groups:
            parents = []
            problems.append(f"{parent}: missing (for {e.path})")
        for p in parents:
            full = f"{p}{leaf_sep}{leaf}" if p else (leaf if leaf_sep == "/" else f"@{leaf}")
            if full not in names:
                problems.append(f"{full}: missing ({e.path} is always written)")
    if every_entry:  # a run that meets every condition writes every entry
        missing = [e.path for e in sf.FILES["results"].entries if e.path not in seen]
        problems += [f"{p}: in the schema, not written" for p in missing]
    assert not problems, "\n".join(problems)


def test_a_run_writes_exactly_the_results_layout(run_file):
    _check_results_layout(run_file, every_entry=True)


def _required_instances(path) -> list[str]:
    """Every required entry of the results layout, as it is named in the file at ``path``."""
    datasets, groups, _ = _contents(path)
    out = []
    for e in sf.FILES["results"].entries:
        if not e.required:
            continue
        if e.path.startswith("@"):
            out.append(e.path)
        elif "<" in e.path:
            out += sorted(n for n in set(datasets) | set(groups) if _pattern(e.path).fullmatch(n))
        else:
            out.append(e.path)
    return out


def test_a_results_file_without_a_required_entry_is_refused(run_file, tmp_path):
    """Each in turn; static_vertical is required with contact/vertical, which the file has.
    The whole file is read."""
    from vbi3d.solve.result import load

    names = _required_instances(run_file)
    assert {"time", "@status", "bridge/sections", "bridge/sections/mid/arx",
            "contact/static_vertical"} <= set(names)
    for name in names:
        bad = tmp_path / "bad.h5"
        shutil.copy(run_file, bad)
        with h5py.File(bad, "a") as f:
            if name.startswith("@"):
                del f.attrs[name[1:]]
            else:
                del f[name]
        with pytest.raises(InputError) as exc:
            load(bad)
        msg = str(exc.value)
        assert f"[{name.lstrip('@')}]" in msg and str(bad) in msg and "\n" not in msg, msg
    load(run_file)  # the file itself is read


def test_a_wrong_unit_of_a_checked_dataset_is_refused(run_file, tmp_path):
    """Every dataset the schema marks checked is refused with another unit, naming it."""
    from vbi3d.solve.result import load

    datasets, _, _ = _contents(run_file)
    checked = [n for n in datasets if (_match("results", n, "dataset") or sf.Entry(
        "", "", "")).checked]
    assert "time" in checked and "bridge/sections/mid/uz" in checked
    for name in checked:
        bad = tmp_path / "unit.h5"
        shutil.copy(run_file, bad)
        with h5py.File(bad, "a") as f:
            f[name].attrs["units"] = "furlong"
        with pytest.raises(InputError, match=re.escape(f"[{name}] has unit 'furlong'")):
            load(bad)


# -- study folders ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from vbi3d.post.sweep import sweep
    from vbi3d.scenario import Scenario

    d = _scenario("moving-load", "2d", {"axle_positions_m": [0.0, 10.0],
                                         "axle_loads_N": [1.7e5, 1.7e5], "speed_kmh": 100.0})
    folder = tmp_path_factory.mktemp("study")
    sweep(Scenario.from_dict(d, "beam.toml"), [100.0, 120.0], folder=folder, workers=1,
          keep_histories=True)
    return folder, d


def _flat(d: dict, prefix: str = "") -> list[str]:
    """The dotted key paths of a JSON object, down into the objects the schema describes."""
    out = []
    for k, v in d.items():
        out.append(prefix + k)
        if isinstance(v, dict) and prefix + k == "static":
            out += _flat(v, f"{prefix}{k}.")
        elif isinstance(v, dict) and prefix.startswith("static."):
            out += _flat(v, f"{prefix}{k}.")
    return out


def _check_keys(kind: str, record: dict, where: str) -> None:
    keys = _flat(record)
    for k in keys:
        if k == "static" or (k.count(".") == 1 and k.startswith("static.")):
            continue  # objects whose keys are listed below them
        assert _match(kind, k, "key", ".") is not None, f"{where}: {k} not in the schema"
    for e in sf.entries(kind, what="key"):
        if e.written == "always":
            assert any(_pattern(e.path, ".").fullmatch(k) for k in keys), (where, e.path)
    units = {e.path: e.unit for e in sf.entries(kind, what="key")}
    assert units.get("speed_kmh", "km/h") == "km/h"


def test_a_study_folder_holds_exactly_the_study_layout(study):
    from vbi3d.post.envelope import Envelope, unit_of

    folder, _ = study
    meta = json.loads((folder / "study.json").read_text())
    _check_keys("study", meta, "study.json")
    assert meta["static"]["mid"]["uz_m"] > 0
    cases = sorted((folder / "cases").glob("*.json"))
    assert [p.stem for p in cases] == ["v100.0", "v120.0"]
    columns = sf.entries("study.envelope", what="column")
    for p in cases:
        rec = json.loads(p.read_text())
        assert set(rec) == {e.path for e in sf.entries("study.case")}, p
        assert rec["speed_kmh"] == float(p.stem[1:])
        for col in rec["row"]:
            assert _match("study.envelope", col, "column", ".") is not None, (p, col)
        _check_results_layout(p.with_suffix(".h5"), every_entry=False)
    # the envelope: a row of names, a row of units (each the column's in the schema)
    lines = (folder / "envelope.csv").read_text().splitlines()
    header, units = lines[0].split(","), lines[1].split(",")
    assert len(lines) == 4
    for col, unit in zip(header, units, strict=True):
        e = _match("study.envelope", col, "column", ".")
        assert e is not None, col
        assert unit == (unit_of(col) if e.unit == "from the name" else e.unit), (col, unit)
    for e in columns:
        if e.written == "always" and "<" not in e.path:
            assert e.path in header, e.path
        if e.written == "always" and e.path.startswith("<section>."):
            assert e.path.replace("<section>", "mid") in header, e.path
    env = Envelope.read_hdf5(folder / "envelope.h5")
    assert env.names == header and all(env.units[k] == u for k, u in zip(header, units,
                                                                           strict=True))
    with h5py.File(folder / "envelope.h5", "r") as f:
        attrs = set(f.attrs)
    declared = {e.path[1:] for e in sf.entries("study.envelope", what="attribute")}
    assert attrs == declared


def test_the_envelope_column_rule_is_the_schema():
    """The unit of a column is the ending of its name, as the schema's rule says: every ending
    of the rule gives its unit, longest first (``_m_s2`` before ``_s``)."""
    from vbi3d.post.envelope import unit_of

    for suffix, unit in sf.COLUMN_UNITS:
        assert unit_of(f"x10m.peak{suffix}") == unit
    assert unit_of("x10m.max_abs_az_m_s2") == "m/s2" and unit_of("status") == ""


def _resweep(folder, d):
    from vbi3d.post.sweep import sweep
    from vbi3d.scenario import Scenario

    return sweep(Scenario.from_dict(d, "beam.toml"), [100.0, 120.0], folder=folder, workers=1)


def test_a_study_file_without_a_required_key_is_refused(study, tmp_path):
    src, d = study
    for key in sf.required("study"):
        folder = tmp_path / f"study-{key}"
        shutil.copytree(src, folder)
        meta = json.loads((folder / "study.json").read_text())
        del meta[key]
        (folder / "study.json").write_text(json.dumps(meta))
        with pytest.raises(InputError) as exc:
            _resweep(folder, d)
        msg = str(exc.value)
        assert f"[{key}]" in msg and "study.json" in msg and "\n" not in msg, msg
    folder = tmp_path / "not-json"
    shutil.copytree(src, folder)
    (folder / "study.json").write_text("[1, 2]")
    with pytest.raises(InputError, match=r"study\.json: not a study file .*JSON object"):
        _resweep(folder, d)


def test_a_case_record_without_a_required_key_is_refused(study, tmp_path):
    """A record of the study that lacks what the envelope is made from is refused, naming the
    file and the key; one without the scenario hash is no record of this study: computed
    again (and its file replaced by a whole one)."""
    src, d = study
    keys = sf.required("study.case")
    assert keys == ["speed_kmh", "scenario_hash", "row"]
    for key in keys:
        folder = tmp_path / f"case-{key}"
        shutil.copytree(src, folder)
        path = folder / "cases" / "v120.0.json"
        rec = json.loads(path.read_text())
        del rec[key]
        path.write_text(json.dumps(rec))
        if key == "scenario_hash":
            env = _resweep(folder, d)
            assert len(env) == 2 and "scenario_hash" in json.loads(path.read_text())
            continue
        with pytest.raises(InputError) as exc:
            _resweep(folder, d)
        msg = str(exc.value)
        assert f"[{key}] missing" in msg and str(path) in msg and "\n" not in msg, msg


def test_an_envelope_without_its_required_entries_is_refused(study, tmp_path):
    from vbi3d.cli.inputs import check_study
    from vbi3d.post.envelope import Envelope

    src, _ = study
    assert sf.required("study.envelope", "column") == ["speed_kmh"]
    folder = tmp_path / "env"
    shutil.copytree(src, folder)
    lines = (folder / "envelope.csv").read_text().splitlines()
    col = lines[0].split(",").index("speed_kmh")
    cut = [",".join(v for j, v in enumerate(ln.split(",")) if j != col) for ln in lines]
    (folder / "envelope.csv").write_text("\n".join(cut) + "\n")
    with pytest.raises(InputError, match="speed_kmh") as exc:
        check_study(folder)
    assert "envelope.csv" in str(exc.value) and "\n" not in str(exc.value)
    with h5py.File(folder / "envelope.h5", "a") as f:
        del f.attrs["columns"]
    with pytest.raises(InputError, match=r"envelope\.h5: \[columns\] attribute missing"):
        Envelope.read_hdf5(folder / "envelope.h5")


# -- mode files ------------------------------------------------------------------------------
BUNDLED = sorted(p for p in (ROOT / "examples").rglob("*") if p.suffix.lower() in
                 {x for f in sf.file_kinds("modes") for x in f.extensions} and "modes" in p.name)
BUNDLED += sorted(p for p in (ROOT / "tests" / "data").rglob("*") if p.is_file()
                  ) if (ROOT / "tests" / "data").is_dir() else []


def test_there_are_bundled_mode_files():
    assert {p.name for p in BUNDLED} >= {"modes.csv", "lagoscuro_modes.csv"}


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: str(p.relative_to(ROOT)))
def test_each_bundled_mode_file_matches_its_layout(path):
    from vbi3d.io import read_modes

    kind = next(f.name for f in sf.file_kinds("modes") if path.suffix.lower() in f.extensions)
    assert kind == "modes.csv", "a bundled mode file of another kind: check it here"
    comments, header = {}, None
    for line in path.read_text().splitlines():
        m = re.match(r"#\s*([A-Za-z_]+)\s*=\s*(.*)$", line.strip())
        if m:
            comments[m.group(1)] = [float(v) for v in re.split(r"[,\s]+", m.group(2)) if v] \
                if re.fullmatch(r"[-+0-9.eE,\s]+", m.group(2)) else m.group(2)
        elif line.strip() and not line.startswith("#") and header is None:
            header = line.strip().split(",")
    names = {n: e for e in sf.entries(kind, what="column") for n in (e.path, *e.aliases)}
    for col in header:
        e = names.get(col) or _match(kind, col, "column", ",")
        assert e is not None, f"{path.name}: column {col!r} not in the schema"
    for req in sf.required(kind):
        e = sf.entry(kind, req)
        assert {req, *e.aliases} & set(header), f"{path.name}: no {req} column"
    modes = read_modes(path)
    k = sorted({int(c.rsplit("_", 1)[1]) for c in header if "_" in c})
    assert list(modes.numbers) == k
    for e in sf.entries(kind, what="comment"):  # the comment keys the reader takes
        if e.path in comments:
            field = getattr(modes, e.path.rsplit("_", 1)[0])
            np.testing.assert_allclose(field, comments[e.path], rtol=1e-12)
    assert "frequencies_hz" in comments


def _nodes_and_shapes(n_modes=2, rotations=True):
    ids = np.arange(1, 6)
    xyz = np.column_stack([np.linspace(0.0, 20.0, 5), np.zeros(5), np.zeros(5)])
    x = xyz[:, 0] / 20.0
    shapes = np.zeros((5, 6 if rotations else 3, n_modes))
    for j in range(n_modes):
        shapes[:, 2, j] = np.sin((j + 1) * np.pi * x)
    return ids, xyz, shapes, np.array([3.0, 12.0][:n_modes])


def test_the_mode_writers_write_only_names_of_their_layouts(tmp_path):
    from vbi3d.io import read_modes
    from vbi3d.io.table import write_csv_modes, write_npz_modes

    ids, xyz, shapes, f = _nodes_and_shapes()
    write_npz_modes(tmp_path / "m.npz", ids, xyz, shapes, f, np.ones(2), {"deck": ids[:3]})
    with np.load(tmp_path / "m.npz") as z:
        for k in z.files:
            assert _match("modes.npz", k, "array") is not None, k
        assert set(sf.required("modes.npz")) <= set(z.files)
    write_csv_modes(tmp_path / "m.csv", ids, xyz, shapes, f)
    header = next(ln for ln in (tmp_path / "m.csv").read_text().splitlines()
                  if not ln.startswith("#")).split(",")
    assert all(_match("modes.csv", c, "column", ",") is not None for c in header)
    for p in (tmp_path / "m.npz", tmp_path / "m.csv"):
        m = read_modes(p)
        np.testing.assert_allclose(m.shapes, shapes)
        np.testing.assert_allclose(m.frequencies, f)


@pytest.mark.parametrize("array", sf.required("modes.npz"))
def test_an_npz_without_a_required_array_is_refused(tmp_path, array):
    from vbi3d.io import read_modes

    ids, xyz, shapes, f = _nodes_and_shapes()
    arrays = {"node_ids": ids, "coordinates": xyz, "shapes": shapes, "frequencies_hz": f}
    del arrays[array]
    np.savez(tmp_path / "m.npz", **arrays)
    with pytest.raises(InputError, match=rf"missing arrays \['{array}'\]") as exc:
        read_modes(tmp_path / "m.npz")
    assert "m.npz" in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("column", sf.required("modes.csv"))
def test_a_csv_without_a_required_column_is_refused(tmp_path, column):
    from vbi3d.io import read_modes
    from vbi3d.io.table import write_csv_modes

    ids, xyz, shapes, f = _nodes_and_shapes()
    write_csv_modes(tmp_path / "m.csv", ids, xyz, shapes, f)
    lines = (tmp_path / "m.csv").read_text().splitlines()
    head = next(i for i, ln in enumerate(lines) if not ln.startswith("#"))
    j = lines[head].split(",").index(column)
    cut = [ln if ln.startswith("#") else ",".join(v for i, v in enumerate(ln.split(","))
                                                   if i != j) for ln in lines]
    (tmp_path / "m.csv").write_text("\n".join(cut) + "\n")
    with pytest.raises(InputError, match="header must have columns node, x, y, z") as exc:
        read_modes(tmp_path / "m.csv")
    assert "m.csv" in str(exc.value) and "\n" not in str(exc.value)


def test_a_uff_without_its_node_or_mode_datasets_is_refused(tmp_path):
    pytest.importorskip("pyuff")
    import pyuff

    from vbi3d.io import read_modes
    from vbi3d.io.uff import write_uff_modes

    ids, xyz, shapes, f = _nodes_and_shapes()
    write_uff_modes(tmp_path / "m.uff", ids, xyz, shapes, f)
    sets = pyuff.UFF(str(tmp_path / "m.uff")).read_sets()
    types = {s["type"] for s in sets}
    node_types = {int(p.split(".")[0]) for p in (sf.entry("modes.uff", "2411.node_nums").path,
                                                 *sf.entry("modes.uff", "2411.node_nums").aliases)}
    assert types == {2411, 55} and 2411 in node_types
    assert all(s["analysis_type"] in sf.entry("modes.uff", "55.analysis_type").choices
               for s in sets if s["type"] == 55)
    np.testing.assert_allclose(read_modes(tmp_path / "m.uff").frequencies, f)
    for drop, words in ((2411, "no node coordinates: expected dataset 2411 or 15"),
                        (55, "no mode shapes: expected dataset 55")):
        p = tmp_path / f"no{drop}.uff"
        out = pyuff.UFF(str(p))
        out.write_sets([s for s in sets if s["type"] != drop], mode="add")
        with pytest.raises(InputError, match=words) as exc:
            read_modes(p)
        assert str(p) in str(exc.value) and "\n" not in str(exc.value)


def test_a_mesh_file_without_mode_point_data_is_refused(tmp_path):
    meshio = pytest.importorskip("meshio")
    from vbi3d.io import read_modes
    from vbi3d.io.meshio_modes import MODE_NAME

    ids, xyz, shapes, f = _nodes_and_shapes(rotations=False)
    cells = [("line", np.column_stack([np.arange(4), np.arange(1, 5)]))]
    for prefix in sf.MODE_PREFIXES:
        assert MODE_NAME.match(f"{prefix}_2").group(1) == "2"
    data = {"mode_1": shapes[:, :, 0], "Mode2": shapes[:, :, 1], "node_id": ids}
    meshio.write(tmp_path / "m.vtu", meshio.Mesh(xyz, cells, point_data=data))
    m = read_modes(tmp_path / "m.vtu")
    assert list(m.numbers) == [1, 2] and list(m.node_ids) == list(ids)
    meshio.write(tmp_path / "none.vtu", meshio.Mesh(xyz, cells, point_data={"node_id": ids}))
    with pytest.raises(InputError, match="no mode shapes: expected point data named 'mode_1'"):
        read_modes(tmp_path / "none.vtu")


# -- the reference ---------------------------------------------------------------------------
def test_the_reference_has_every_file_kind_and_entry():
    from vbi3d import schema

    text = schema.markdown()
    for f in sf.FILES.values():
        assert f"## {f.title}\n" in text, f.name
        part = text.split(f"## {f.title}\n", 1)[1].split("\n## ", 1)[0]
        for e in f.entries:
            assert f"| `{e.path}` |" in part, (f.name, e.path)


def test_cli_keys_prints_a_file_kind(capsys):
    from vbi3d.cli import main

    assert main(["keys", "results"]) == 0
    out = capsys.readouterr().out
    assert "`bridge/modal/q`" in out and "`spans_m`" not in out and "modes.csv" not in out
    assert main(["keys", "modes"]) == 0
    out = capsys.readouterr().out
    assert all(f"## {f.title}" in out for f in sf.file_kinds("modes"))
    assert main(["keys", "resultz"]) == 2
    assert 'did you mean "results"' in capsys.readouterr().err


def test_a_car_history_of_the_wrong_length_is_refused(run_file, tmp_path):
    """The vehicles' histories of a current results file (vehicles/<train>/<car>/...) are held
    to the length of ``time`` like the rest: a truncated one is refused, naming it."""
    import shutil

    from vbi3d.config import InputError
    from vbi3d.solve.result import load

    path = tmp_path / "short_car.h5"
    shutil.copy(run_file, path)
    with h5py.File(path, "r+") as f:
        names = []
        f["vehicles"].visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset)
                                 else None)
        name = next(n for n in names if "/acceleration/" in n)
        data = f["vehicles"][name][()]
        del f["vehicles"][name]
        f["vehicles"].create_dataset(name, data=data[:-1])
    assert name.count("/") == 3  # <train>/<car>/acceleration/<dof>
    with pytest.raises(InputError, match=f"vehicles/{name}.*shape"):
        load(path)
