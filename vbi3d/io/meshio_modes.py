"""Mode shapes in any mesh format meshio reads (VTU/VTK, XDMF, Gmsh, Abaqus .inp, Nastran ...).

What the file must hold (see ``docs/bridge_import.md``):

* point data ``mode_<k>`` (k = mode number; also ``Mode<k>``, ``mode-<k>``, ``eigenmode_<k>``,
  case-insensitive): 3 components (ux, uy, uz) or 6 (ux, uy, uz, rx, ry, rz);
* optionally ``mode_<k>_rotation`` (3 components rx, ry, rz) next to a 3-component ``mode_<k>``;
* optionally field data ``frequencies_hz`` (one per mode, in mode-number order) and
  ``modal_masses_kg``; otherwise give them in the scenario;
* optionally point data ``node_id`` (or ``node_ids``, ``nastran:ref``) with the FE node numbers;
  otherwise nodes are numbered 1, 2, ... in file order;
* node sets: meshio's point sets (Abaqus nsets) and cell sets (Gmsh physical groups, XDMF sets),
  the latter as the nodes of their cells.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import numpy as np

from vbi3d.config import InputError
from vbi3d.io.modes import ModeSet, register_family, register_reader
from vbi3d.schema_files import MODE_PREFIXES, entry

__all__ = ["MODE_NAME", "meshio_formats", "read_meshio"]

MODE_NAME = re.compile(
    rf"^(?:{'|'.join(MODE_PREFIXES)})[ _\-]?(\d+)(?:[ _\-](rotations?))?$", re.I
)
"""Point-data names accepted as mode shapes: group 1 is the mode number, group 2 a rotation."""



def _names(path: str) -> tuple[str, ...]:  # an entry of the layout and its aliases
    e = entry("modes.meshio", path)
    return (e.path, *e.aliases)


_FREQ_KEYS = _names("frequencies_hz")
_MASS_KEYS = _names("modal_masses_kg")
_DEFAULT_FORMAT = {".msh": "gmsh"}  # meshio would also consider ANSYS for .msh
_ID_KEYS = _names("node_id")


def _meshio():
    try:
        import meshio
    except ImportError as exc:  # pragma: no cover - meshio is a dependency
        raise ImportError("reading mesh files needs meshio: pip install meshio") from exc
    return meshio


def _read(meshio, path, file_format, src):
    """``meshio.read``, whatever way it fails, as an :class:`InputError`.

    meshio raises many kinds of exception, prints what its readers said, and, for a file none
    of them can read, calls ``sys.exit(1)``: the messages are captured and the exit is caught,
    so a program calling :func:`vbi3d.run` gets one error instead of being ended."""
    said = io.StringIO()
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            return meshio.read(path, file_format=file_format)
    except (Exception, SystemExit) as exc:
        lines = [ln.strip() for ln in said.getvalue().splitlines() if ln.strip()]
        cause = str(exc) if not isinstance(exc, SystemExit) else ""
        cause = "; ".join(dict.fromkeys([*lines, cause] if cause else lines)) or type(exc).__name__
        raise InputError(src, "", f"meshio cannot read the file: {cause}") from None


def meshio_formats() -> list[str]:
    """Format names meshio can read (``vtu``, ``xdmf``, ``gmsh``, ``abaqus``, ``nastran`` ...)."""
    from meshio._helpers import reader_map

    return sorted(reader_map)


@register_reader("meshio", extensions=(), default=True)
def read_meshio(path: Path, file_format: str | None = None) -> ModeSet:
    """Read a mesh file with mode shapes as point data; see the module docstring."""
    meshio = _meshio()
    src = str(path)
    if file_format is None:
        file_format = _DEFAULT_FORMAT.get(Path(path).suffix.lower())
    mesh = _read(meshio, path, file_format, src)
    points = np.asarray(mesh.points, dtype=float)
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    n = len(points)

    trans: dict[int, np.ndarray] = {}
    rots: dict[int, np.ndarray] = {}
    for name, arr in mesh.point_data.items():
        m = MODE_NAME.match(name.strip())
        if not m:
            continue
        k = int(m.group(1))
        a = np.asarray(arr, dtype=float).reshape(n, -1)
        if m.group(2):
            if a.shape[1] != 3:
                raise InputError(
                    src,
                    "",
                    f"point data {name!r}: expected 3 rotation components "
                    f"(rx, ry, rz), got {a.shape[1]}",
                )
            rots[k] = a
        else:
            if a.shape[1] not in (3, 6):
                raise InputError(
                    src,
                    "",
                    f"point data {name!r}: expected 3 (ux, uy, uz) or 6 "
                    f"(ux .. rz) components, got {a.shape[1]}",
                )
            trans[k] = a
    if not trans:
        names = ", ".join(repr(k) for k in mesh.point_data) or "none"
        raise InputError(
            src,
            "",
            f"no mode shapes: expected point data named 'mode_1', "
            f"'mode_2', ... (3 or 6 components); point data here: {names}",
        )
    for k in rots:
        if k not in trans:
            raise InputError(src, "", f"rotations of mode {k} but no point data 'mode_{k}'")
    numbers = sorted(trans)
    with_rot = [k for k in numbers if trans[k].shape[1] == 6 or k in rots]
    if with_rot and len(with_rot) != len(numbers):
        missing = [k for k in numbers if k not in with_rot]
        raise InputError(
            src,
            "",
            f"modes {with_rot} have rotations but modes {missing} do not: "
            "give all modes with or all without rotations",
        )
    blocks = []
    for k in numbers:
        a = trans[k]
        if a.shape[1] == 3 and k in rots:
            a = np.hstack([a, rots[k]])
        blocks.append(a)
    shapes = np.stack(blocks, axis=2)

    ids = None
    for key in _ID_KEYS:
        if key in mesh.point_data:
            ids = np.asarray(mesh.point_data[key]).reshape(n).astype(int)
            break
    if ids is None:
        ids = np.arange(1, n + 1)

    freqs = _field(mesh, _FREQ_KEYS, len(numbers), src)
    masses = _field(mesh, _MASS_KEYS, len(numbers), src)

    node_sets = {}
    for name, idx in getattr(mesh, "point_sets", {}).items():
        node_sets[name] = ids[np.asarray(idx, dtype=int)]
    for name, blocks_ in getattr(mesh, "cell_sets", {}).items():
        nodes = []
        for cells, sel in zip(mesh.cells, blocks_, strict=False):
            if sel is None or len(sel) == 0:
                continue
            nodes.append(np.asarray(cells.data)[np.asarray(sel, dtype=int)].ravel())
        if nodes and name not in node_sets:
            node_sets[name] = ids[np.unique(np.concatenate(nodes))]

    edges = [np.asarray(c.data)[:, [0, 1]] for c in mesh.cells if c.type.startswith("line")]
    edges = np.vstack(edges).astype(int) if edges else None
    return ModeSet(ids, points, shapes, freqs, masses, np.array(numbers), node_sets, edges, src)


def _field(mesh, keys, n_modes, src):
    for key in keys:
        if key in mesh.field_data:
            v = np.asarray(mesh.field_data[key], dtype=float).ravel()
            if len(v) != n_modes:
                raise InputError(
                    src, "", f"field data {key!r} has {len(v)} values for {n_modes} modes"
                )
            return v
    return None


# every format meshio reads, by its meshio name (``format = "abaqus"``)
register_family(meshio_formats, read_meshio)
