"""Writing the modes of a :class:`~vbi3d.bridge.frame.FrameBridge` for other programs.

The files follow the layouts the readers of :mod:`vbi3d.io` accept, so a written file reads back
to the same modes (round trip):

* VTU: the nodes as a line mesh (points (x, 0, 0), one ``line`` cell per element), point data
  ``mode_<k>`` (ux, uy, uz) and ``mode_<k>_rotation`` (rx, ry, rz), ``node_id`` (1, 2, ...) and
  field data ``frequencies_hz``;
* UFF: dataset 2411 (nodes, ids 1, 2, ...) and one dataset 55 per mode (normal mode, 6 DOF,
  modal mass 1);
* CSV and NPZ: the tables of :mod:`vbi3d.io.table`.

Node ids are the frame's node index + 1.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["frame_nodal_modes", "write_csv", "write_line_vtu", "write_modes", "write_npz",
           "write_uff", "write_vtu"]


def frame_nodal_modes(frame, modes):
    """(node_ids, coordinates, shapes (n_nodes, 6, n_modes), frequencies) of a frame's modes.

    ``modes`` is a :class:`~vbi3d.bridge.frame.FrameModes` or a
    :class:`~vbi3d.bridge.modal.ModalBridge` made by ``from_frame`` (with ``nodal_shapes``).
    """
    shapes = getattr(modes, "nodal_shapes", None)
    if shapes is None:
        shapes = getattr(modes, "shapes", None)
    if shapes is None:
        raise ValueError(
            "these modes carry no nodal shapes (only a ModalBridge made from a "
            "frame, or FrameModes, can be written)"
        )
    shapes = np.asarray(shapes, dtype=float)
    n = len(frame.x)
    if shapes.shape[0] != 6 * n:
        raise ValueError(f"shapes have {shapes.shape[0]} rows, the frame {6 * n} DOFs")
    phi = shapes.reshape(n, 6, shapes.shape[1])
    xyz = np.column_stack([frame.x, np.zeros(n), np.zeros(n)])
    return np.arange(1, n + 1), xyz, phi, np.asarray(modes.frequencies, dtype=float)


def write_vtu(path, frame, modes) -> Path:
    """Write the frame's nodes and modes as a VTU line mesh (see the module docstring)."""
    import meshio

    ids, xyz, phi, f = frame_nodal_modes(frame, modes)
    point_data = {"node_id": ids}
    for k in range(phi.shape[2]):
        point_data[f"mode_{k + 1}"] = phi[:, :3, k]
        point_data[f"mode_{k + 1}_rotation"] = phi[:, 3:, k]
    mesh = meshio.Mesh(
        xyz,
        [("line", np.asarray(frame.elements, dtype=int))],
        point_data=point_data,
        field_data={"frequencies_hz": f},
    )
    path = Path(path)
    meshio.write(path, mesh, file_format="vtu")
    _add_vtu_field_data(path, {"frequencies_hz": f})
    return path


def write_line_vtu(path, bridge, *, points_per_segment: int = 4) -> Path:
    """Write the mode shapes along every line of a modal bridge as a VTU polyline mesh.

    Works for any :class:`~vbi3d.bridge.modal.ModalBridge`, imported modes included: what
    the engine uses, the shapes z, y, rx along each line (``"axis"`` or the imported track
    lines), sampled ``points_per_segment`` times per cubic segment.  Points at (x, 0, 0) per
    line, one ``line`` cell block per line; point data ``mode_<k>`` (0, y, z) [m] and
    ``mode_<k>_rotation`` (rx, 0, 0) [rad] per unit modal coordinate, ``line`` (the line's
    position in ``bridge.lines``); field data ``frequencies_hz``.
    """
    import meshio

    xyz, cells, index, shapes = [], [], [], {q: [] for q in ("z", "y", "rx")}
    for k, line in enumerate(bridge.lines.values()):
        xi = np.linspace(0.0, 1.0, points_per_segment + 1)[:-1]
        x = np.append((line.x0[:, None] + line.length[:, None] * xi).ravel(), line.x_end)
        start = sum(len(p) for p in xyz)
        xyz.append(np.column_stack([x, np.zeros_like(x), np.zeros_like(x)]))
        cells.append(("line", start + np.column_stack([np.arange(len(x) - 1),
                                                       np.arange(1, len(x))])))
        index.append(np.full(len(x), k))
        for q in shapes:
            shapes[q].append(line.evaluate(x, q) if q in line.coef
                             else np.zeros((bridge.n_modes, len(x))))
    points = np.vstack(xyz)
    z, y, rx = (np.hstack(shapes[q]) for q in ("z", "y", "rx"))
    zero = np.zeros(len(points))
    point_data = {"line": np.concatenate(index)}
    for m in range(bridge.n_modes):
        point_data[f"mode_{m + 1}"] = np.column_stack([zero, y[m], z[m]])
        point_data[f"mode_{m + 1}_rotation"] = np.column_stack([rx[m], zero, zero])
    f = np.asarray(bridge.frequencies, dtype=float)
    path = Path(path)
    meshio.write(path, meshio.Mesh(points, cells, point_data=point_data), file_format="vtu")
    _add_vtu_field_data(path, {"frequencies_hz": f})
    return path


def _add_vtu_field_data(path: Path, fields: dict) -> None:
    """Insert a <FieldData> block (meshio 5 writes none to VTU; its reader reads one)."""
    arrays = "".join(
        f'<DataArray type="Float64" Name="{name}" NumberOfTuples="{len(v)}" format="ascii">'
        + " ".join(repr(float(x)) for x in np.ravel(v))
        + "</DataArray>\n"
        for name, v in fields.items()
    )
    text = path.read_text(encoding="ascii")
    tag = "<UnstructuredGrid>"
    if tag not in text:  # pragma: no cover - meshio's layout changed
        raise RuntimeError(f"{path}: cannot place field data (no {tag})")
    path.write_text(
        text.replace(tag, f"{tag}\n<FieldData>\n{arrays}</FieldData>", 1), encoding="ascii"
    )


def write_uff(path, frame, modes) -> Path:
    """Write the frame's nodes (dataset 2411) and modes (dataset 55) as a universal file."""
    from vbi3d.io.uff import write_uff_modes

    ids, xyz, phi, f = frame_nodal_modes(frame, modes)
    write_uff_modes(path, ids, xyz, phi, f)
    return Path(path)


def write_csv(path, frame, modes, *, rotations: bool = True) -> Path:
    """Write the CSV table (translations only with ``rotations=False``)."""
    from vbi3d.io.table import write_csv_modes

    ids, xyz, phi, f = frame_nodal_modes(frame, modes)
    write_csv_modes(path, ids, xyz, phi, f, rotations=rotations)
    return Path(path)


def write_npz(path, frame, modes) -> Path:
    """Write the NPZ archive, with node set ``deck`` (all nodes)."""
    from vbi3d.io.table import write_npz_modes

    ids, xyz, phi, f = frame_nodal_modes(frame, modes)
    write_npz_modes(path, ids, xyz, phi, f, node_sets={"deck": ids})
    return Path(path)


WRITERS = {
    ".vtu": write_vtu,
    ".uff": write_uff,
    ".unv": write_uff,
    ".csv": write_csv,
    ".npz": write_npz,
}


def write_modes(path, frame, modes) -> Path:
    """Write with the writer chosen by the extension of ``path`` (.vtu, .uff/.unv, .csv, .npz)."""
    ext = Path(path).suffix.lower()
    if ext not in WRITERS:
        raise ValueError(f"cannot write {ext!r} mode files (known: {', '.join(WRITERS)})")
    return WRITERS[ext](path, frame, modes)
