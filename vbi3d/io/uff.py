"""Universal files (UFF/UNV): nodes from dataset 2411 (or 15), modes from dataset 55.

Read: every dataset 55 with analysis type 2 (normal mode) is one mode: its frequency [Hz], its
modal mass (record 8 field 2; 0 means "not given") and 3 (ux, uy, uz) or 6 (ux .. rz) values per
node.  Nodes a dataset 55 leaves out have zero shape (UFF rule: all-zero records may be omitted).
Coordinates are taken in the global system as written (the displacement coordinate systems of
2411 are not applied).  The file's length unit (dataset 164) is not read: use ``length_scale``.

pyuff is imported only here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vbi3d.config import InputError
from vbi3d.io.modes import ModeSet, register_reader
from vbi3d.schema_files import entry, file_kind

__all__ = ["read_uff", "write_uff_modes"]

# the datasets read (vbi3d.schema_files.MODES_UFF): nodes from 2411 (or 15), modes from 55 of
# analysis type 2 (normal mode)
_NODES = entry("modes.uff", "2411.node_nums")
_NODE_DATASETS = tuple(int(p.split(".")[0]) for p in (_NODES.path, *_NODES.aliases))
_MODE_DATASET = int(entry("modes.uff", "55.analysis_type").path.split(".")[0])
_NORMAL_MODE = entry("modes.uff", "55.analysis_type").choices[0]


def _pyuff():
    try:
        import pyuff
    except ImportError as exc:  # pragma: no cover - pyuff is a dependency
        raise ImportError(
            "reading or writing universal files needs pyuff: pip install pyuff"
        ) from exc
    return pyuff


@register_reader("uff", extensions=file_kind("modes.uff").extensions)
def read_uff(path: Path) -> ModeSet:
    """Read nodes (2411 or 15) and normal modes (55) from a universal file."""
    pyuff = _pyuff()
    src = str(path)
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:
        raise InputError(src, "", f"pyuff cannot read the file: {exc}") from None
    if isinstance(sets, dict):
        sets = [sets]
    node_sets = [s for s in sets if s.get("type") in _NODE_DATASETS]
    modes = [s for s in sets
             if s.get("type") == _MODE_DATASET and s.get("analysis_type") == _NORMAL_MODE]
    if not node_sets:
        types = sorted({s.get("type") for s in sets})
        raise InputError(
            src, "", f"no node coordinates: expected dataset 2411 or 15 (datasets here: {types})"
        )
    if not modes:
        types = sorted({s.get("type") for s in sets})
        raise InputError(
            src,
            "",
            f"no mode shapes: expected dataset 55 with analysis type 2 "
            f"(normal mode) (datasets here: {types})",
        )
    ids = np.concatenate([np.asarray(s["node_nums"], dtype=int) for s in node_sets])
    xyz = np.column_stack(
        [np.concatenate([np.asarray(s[c], dtype=float) for s in node_sets]) for c in "xyz"]
    )
    ncomp = {int(s.get("n_data_per_node", 3)) for s in modes}
    if not ncomp <= {3, 6}:
        raise InputError(src, "", f"dataset 55: expected 3 or 6 values per node, got {ncomp}")
    ncomp = 6 if ncomp == {6} else 3
    if any(int(s.get("n_data_per_node", 3)) != ncomp for s in modes):
        raise InputError(src, "", "dataset 55: some modes have 6 values per node and some 3")
    order = np.argsort(ids)
    shapes = np.zeros((len(ids), ncomp, len(modes)))
    freqs, masses, numbers = [], [], []
    for j, s in enumerate(modes):
        nodes = np.asarray(s["node_nums"], dtype=int)
        pos = np.clip(np.searchsorted(ids[order], nodes), 0, len(ids) - 1)
        bad = ids[order][pos] != nodes
        if np.any(bad):
            raise InputError(
                src,
                "",
                f"dataset 55 mode {s.get('mode_n', j + 1)}: nodes "
                f"{', '.join(map(str, nodes[bad][:10]))} have no coordinates "
                "in dataset 2411/15",
            )
        idx = order[pos]
        for c in range(ncomp):
            shapes[idx, c, j] = np.real(np.asarray(s[f"r{c + 1}"], dtype=float))
        freqs.append(float(s.get("freq", 0.0)))
        masses.append(float(s.get("modal_m", 0.0) or 0.0))
        numbers.append(int(s.get("mode_n", j + 1)))
    freqs = np.array(freqs)
    freqs = None if np.all(freqs == 0) else freqs
    masses = np.array(masses)
    masses = None if np.all(masses == 0) else masses
    if masses is not None and np.any(masses == 0):
        raise InputError(src, "", "dataset 55: some modes have a modal mass and some do not")
    if len(set(numbers)) != len(numbers):
        numbers = list(range(1, len(modes) + 1))
    return ModeSet(ids, xyz, shapes, freqs, masses, np.array(numbers), {}, None, src)


def write_uff_modes(path, node_ids, coordinates, shapes, frequencies, modal_masses=None):
    """Write nodes (2411) and one dataset 55 (normal mode, 6 DOF displacement) per mode.

    ``shapes`` is (n_nodes, 6, n_modes); values are written with 6 significant digits (UFF
    format E13.5), coordinates with 17.
    """
    pyuff = _pyuff()
    path = Path(path)
    if path.exists():
        path.unlink()
    node_ids = np.asarray(node_ids, dtype=int)
    xyz = np.asarray(coordinates, dtype=float)
    n = len(node_ids)
    uff = pyuff.UFF(str(path))
    nodes = pyuff.prepare_2411(
        node_nums=node_ids,
        def_cs=np.zeros(n, dtype=int),
        disp_cs=np.zeros(n, dtype=int),
        color=np.ones(n, dtype=int),
        x=xyz[:, 0],
        y=xyz[:, 1],
        z=xyz[:, 2],
    )
    sets = [nodes]
    mm = np.ones(shapes.shape[2]) if modal_masses is None else np.asarray(modal_masses, float)
    for j in range(shapes.shape[2]):
        comps = {f"r{c + 1}": shapes[:, c, j] for c in range(shapes.shape[1])}
        sets.append(
            pyuff.prepare_55(
                id1=f"vbi3d mode {j + 1}",
                id2="NONE",
                id3="NONE",
                id4="NONE",
                id5=f"frequency {float(frequencies[j]):.9g} Hz",
                model_type=1,
                analysis_type=2,
                data_ch=3 if shapes.shape[1] == 6 else 2,
                spec_data_type=8,
                data_type=2,
                n_data_per_node=shapes.shape[1],
                node_nums=node_ids,
                load_case=1,
                mode_n=j + 1,
                freq=float(frequencies[j]),
                modal_m=float(mm[j]),
                modal_damp_vis=0.0,
                modal_damp_his=0.0,
                **comps,
            )
        )
    uff.write_sets(sets, mode="add")
