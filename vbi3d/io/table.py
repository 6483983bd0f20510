"""Plain tables of mode shapes: CSV and NPZ (see ``docs/bridge_import.md``).

CSV: comma separated, one header row, one row per node::

    # frequencies_hz = 3.91, 5.63, 15.6
    # modal_masses_kg = 1.0, 1.0, 1.0
    node,x,y,z,ux_1,uy_1,uz_1,rx_1,ry_1,rz_1,ux_2,...

* ``node`` (or ``node_id``, ``id``): integer node number; ``x, y, z``: coordinates [m];
* per mode k: ``ux_k, uy_k, uz_k`` [m] (a missing translation column reads as zero) and
  optionally ``rx_k, ry_k, rz_k`` [rad] (all three for every mode, or none at all);
* comment lines (``#``) of the form ``key = v1, v2, ...`` give ``frequencies_hz`` and
  ``modal_masses_kg``; other comments are ignored.

NPZ (``numpy.savez``): ``node_ids`` (n,), ``coordinates`` (n, 3) [m], ``shapes`` (n, 3 or 6,
n_modes), optional ``frequencies_hz``, ``modal_masses_kg``, ``mode_numbers`` and node sets as
``set_<name>`` arrays of node ids.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np

from vbi3d.config import InputError, read_text
from vbi3d.io.modes import COMPONENTS, ModeSet, register_reader
from vbi3d.schema_files import entries, entry, file_kind, required

__all__ = ["read_csv", "read_npz", "write_csv_modes", "write_npz_modes"]


# the layouts' names (vbi3d.schema_files.MODES_CSV, MODES_NPZ)
_COLUMN = re.compile(rf"^({'|'.join(COMPONENTS)})_(\d+)$", re.I)
_NODE_KEYS = (entry("modes.csv", "node").path, *entry("modes.csv", "node").aliases)
_XYZ = tuple(k for k in required("modes.csv") if k != _NODE_KEYS[0])  # the coordinates
# comment key -> ModeSet field: frequencies_hz -> frequencies, modal_masses_kg -> modal_masses
_META = {e.path: e.path.rsplit("_", 1)[0] for e in entries("modes.csv", what="comment")}
_NPZ_ARRAYS = required("modes.npz")


@register_reader("csv", extensions=file_kind("modes.csv").extensions)
def read_csv(path: Path) -> ModeSet:
    """Read a CSV table of nodal shapes (see the module docstring)."""
    src = str(path)
    meta: dict[str, np.ndarray] = {}
    rows: list[list[str]] = []
    for lineno, line in enumerate(read_text(path, "mode file").splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = re.match(r"#\s*([A-Za-z_]+)\s*[=:]\s*(.*)$", s)
            if m and m.group(1).lower() in _META:
                try:
                    vals = [float(v) for v in re.split(r"[,\s;]+", m.group(2).strip()) if v]
                except ValueError:
                    raise InputError(
                        src,
                        "",
                        f"line {lineno}: {m.group(1)} must be numbers, got {m.group(2)!r}",
                    ) from None
                meta[_META[m.group(1).lower()]] = np.array(vals)
            continue
        rows.append(next(csv.reader([s])))
    if not rows:
        raise InputError(src, "", "empty table: expected a header row node,x,y,z,ux_1,...")
    header = [h.strip().lower() for h in rows[0]]
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise InputError(src, "", f"column {dup[0]!r} appears twice in the header")
    node_col = next((header.index(k) for k in _NODE_KEYS if k in header), None)
    missing = [c for c in _XYZ if c not in header]
    if node_col is None or missing:
        raise InputError(src, "", f"header must have columns node, x, y, z; got {rows[0]}")
    modes: dict[int, dict[str, int]] = {}
    for i, h in enumerate(header):
        m = _COLUMN.match(h)
        if m:
            modes.setdefault(int(m.group(2)), {})[m.group(1)] = i
        elif i != node_col and h not in _XYZ:
            raise InputError(
                src,
                "",
                f"unknown column {rows[0][i]!r} (expected node, x, y, z, "
                "ux_<k>, uy_<k>, uz_<k>, rx_<k>, ry_<k>, rz_<k>)",
            )
    if not modes:
        raise InputError(src, "", "no mode columns: expected ux_1, uy_1, uz_1, ...")
    numbers = sorted(modes)
    rot = [k for k in numbers if any(c in modes[k] for c in ("rx", "ry", "rz"))]
    if rot:
        incomplete = [k for k in numbers if not all(c in modes[k] for c in ("rx", "ry", "rz"))]
        if incomplete:
            raise InputError(
                src,
                "",
                f"rotations rx_k, ry_k, rz_k must be given for every mode "
                f"or for none; incomplete for modes {incomplete}",
            )
    ncomp = 6 if rot else 3
    body = rows[1:]
    if not body:
        raise InputError(src, "", "the table has a header but no node rows")
    data = np.full((len(body), len(header)), np.nan)
    for r, row in enumerate(body):
        if len(row) != len(header):
            raise InputError(
                src, "", f"data row {r + 1} has {len(row)} values, the header {len(header)}"
            )
        for c, v in enumerate(row):
            v = v.strip()
            if v:
                try:
                    data[r, c] = float(v)
                except ValueError:
                    raise InputError(
                        src, "", f"data row {r + 1}, column {rows[0][c]!r}: not a number: {v!r}"
                    ) from None
    if np.isnan(data[:, [node_col] + [header.index(c) for c in _XYZ]]).any():
        raise InputError(src, "", "every row needs node, x, y and z")
    shapes = np.zeros((len(body), ncomp, len(numbers)))
    for j, k in enumerate(numbers):
        for c, name in enumerate(COMPONENTS[:ncomp]):
            if name in modes[k]:
                col = data[:, modes[k][name]]
                if np.isnan(col).any():
                    r = int(np.flatnonzero(np.isnan(col))[0])
                    raise InputError(
                        src,
                        "",
                        f"mode {k}: no value of {name}_{k} for node {int(data[r, node_col])}",
                    )
                shapes[:, c, j] = col
    ids = data[:, node_col]
    if np.any(ids != np.round(ids)):
        raise InputError(src, "", "node numbers must be integers")
    xyz = data[:, [header.index(c) for c in _XYZ]]
    return ModeSet(
        ids.astype(int),
        xyz,
        shapes,
        meta.get("frequencies"),
        meta.get("modal_masses"),
        np.array(numbers),
        {},
        None,
        src,
    )


@register_reader("npz", extensions=file_kind("modes.npz").extensions)
def read_npz(path: Path) -> ModeSet:
    """Read an NPZ archive with the keys listed in the module docstring."""
    src = str(path)
    try:
        z = np.load(path, allow_pickle=False)
    except Exception as exc:
        raise InputError(src, "", f"not a readable NPZ archive: {exc}") from None
    with z:
        missing = [k for k in _NPZ_ARRAYS if k not in z.files]
        if missing:
            raise InputError(
                src,
                "",
                f"missing arrays {missing} (expected {', '.join(_NPZ_ARRAYS)}; found {z.files})",
            )
        get = {k: z[k] for k in z.files}
    sets = {k[4:]: v for k, v in get.items() if k.startswith("set_")}
    return ModeSet(
        get["node_ids"],
        get["coordinates"],
        get["shapes"],
        get.get("frequencies_hz"),
        get.get("modal_masses_kg"),
        get.get("mode_numbers"),
        sets,
        None,
        src,
    )


def write_csv_modes(path, node_ids, coordinates, shapes, frequencies=None, *, rotations=True):
    """Write the CSV layout read by :func:`read_csv` (values with 17 significant digits)."""
    shapes = np.asarray(shapes, dtype=float)
    ncomp = shapes.shape[1] if rotations else 3
    with open(path, "w", newline="", encoding="utf-8") as fh:
        if frequencies is not None:
            fh.write("# frequencies_hz = " + ", ".join(f"{f:.17g}" for f in frequencies) + "\n")
        cols = ["node", "x", "y", "z"] + [
            f"{c}_{k + 1}" for k in range(shapes.shape[2]) for c in COMPONENTS[:ncomp]
        ]
        fh.write(",".join(cols) + "\n")
        for i, nid in enumerate(node_ids):
            vals = list(coordinates[i]) + list(shapes[i, :ncomp, :].T.ravel())
            fh.write(f"{int(nid)}," + ",".join(f"{v:.17g}" for v in vals) + "\n")


def write_npz_modes(
    path, node_ids, coordinates, shapes, frequencies=None, modal_masses=None, node_sets=None
):
    """Write the NPZ layout read by :func:`read_npz`."""
    arrays = {
        "node_ids": np.asarray(node_ids, int),
        "coordinates": np.asarray(coordinates),
        "shapes": np.asarray(shapes),
    }
    if frequencies is not None:
        arrays["frequencies_hz"] = np.asarray(frequencies, float)
    if modal_masses is not None:
        arrays["modal_masses_kg"] = np.asarray(modal_masses, float)
    for name, ids in (node_sets or {}).items():
        arrays[f"set_{name}"] = np.asarray(ids, int)
    np.savez(path, **arrays)
