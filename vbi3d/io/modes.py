"""Mode shapes read from other FE programs: the common :class:`ModeSet` and the reader registry.

Every reader turns one file into a :class:`ModeSet`: node ids and coordinates, nodal shapes with
three (translations) or six (translations and rotations) components per node, and frequencies and
modal masses where the file has them.  Readers are registered by the format name used in the
scenario (``format = "uff"``); :func:`read_modes` picks one from the file extension when no name
is given.  A reader only reads; selecting track nodes, sampling lines and normalising the shapes
happen later (:mod:`vbi3d.io.sample`, :mod:`vbi3d.io.bridge`).

Example
-------
>>> from vbi3d.io import read_modes
>>> modes = read_modes("deck_modes.vtu")          # doctest: +SKIP
>>> modes.frequencies, modes.shapes.shape         # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from vbi3d.config import InputError
from vbi3d.schema_files import COMPONENTS

__all__ = [
    "COMPONENTS",
    "READERS",
    "ModeSet",
    "read_modes",
    "reader_for",
    "register_family",
    "register_reader",
]

# COMPONENTS: the order of the shape components per node (the frame's DOF order), from the
# mode files' schema (vbi3d.schema_files)

READERS: dict[str, Callable[[Path], ModeSet]] = {}
"""Reader functions ``reader(path) -> ModeSet`` keyed by format name."""

_EXTENSIONS: dict[str, str] = {}
"""File extension (lower case, with dot) -> format name."""

_FAMILIES: list[tuple[Callable[[], list[str]], Callable]] = []
"""Readers of many formats: (names() -> format names, reader(path, file_format))."""

_DEFAULT: list[str] = []
"""The format of a file whose extension no reader claims (the first one registered)."""


def register_reader(name: str, extensions: tuple[str, ...] = (), *, default: bool = False):
    """Decorator: register ``reader(path) -> ModeSet`` under ``name`` (and file extensions).

    ``default``: the reader of files whose extension no reader claims.  The built-in readers
    (:mod:`vbi3d.io.meshio_modes`, :mod:`vbi3d.io.table`, :mod:`vbi3d.io.uff`) register when
    :mod:`vbi3d.io` is imported; this module imports none of them."""

    def deco(fn):
        READERS[name] = fn
        for ext in extensions:
            _EXTENSIONS[ext.lower()] = name
        if default and not _DEFAULT:
            _DEFAULT.append(name)
        return fn

    return deco


def register_family(names: Callable[[], list[str]], reader: Callable) -> None:
    """Register a reader of every format in ``names()`` (called on a look-up, so a reader's
    library is imported only then), read as ``reader(path, file_format=name)``."""
    _FAMILIES.append((names, reader))


def reader_for(path: str | Path, format: str | None = None) -> tuple[str, Callable]:
    """The format name and reader for ``path`` (``format`` overrides the extension)."""
    path = Path(path)
    if format is None:
        suffixes = "".join(path.suffixes[-2:]).lower()
        format = (_EXTENSIONS.get(suffixes) or _EXTENSIONS.get(path.suffix.lower())
                  or (_DEFAULT[0] if _DEFAULT else ""))
    if format in READERS:
        return format, READERS[format]
    family = []
    for names, reader in _FAMILIES:
        family += names()
        if format in family:
            return format, lambda p, reader=reader: reader(p, file_format=format)
    known = ", ".join(sorted(READERS) + sorted(family))
    raise InputError(str(path), "", f"unknown mode file format {format!r} (known: {known})")


def read_modes(path: str | Path, format: str | None = None) -> ModeSet:
    """Read mode shapes from ``path``; ``format`` is a registered name, default from extension.

    Raises :class:`~vbi3d.config.InputError` naming the file when it cannot be read or holds no
    mode shapes.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), "", "mode file not found")
    _, reader = reader_for(path, format)
    return reader(path)


@dataclass(frozen=True)
class ModeSet:
    """Mode shapes on the nodes of an FE model, as read from a file.

    Attributes
    ----------
    node_ids : ndarray (n_nodes,) of int
        Node numbers as the FE program names them.
    coordinates : ndarray (n_nodes, 3)
        Node coordinates [m] (after any ``length_scale`` and axis mapping).
    shapes : ndarray (n_nodes, 3 or 6, n_modes)
        Nodal shapes: ``ux, uy, uz`` [m] and, with six components, ``rx, ry, rz`` [rad] per unit
        modal coordinate.
    frequencies : ndarray (n_modes,) or None
        Natural frequencies [Hz], None if the file has none.
    modal_masses : ndarray (n_modes,) or None
        Modal (generalised) masses [kg], None if the file has none (then the shapes are assumed
        mass-normalised).
    numbers : ndarray (n_modes,) of int
        Mode numbers as the file names them (``mode_3`` -> 3), else 1, 2, ...
    node_sets : dict[str, ndarray of int]
        Named node sets (node *ids*), e.g. Abaqus nsets or Gmsh physical groups.
    edges : ndarray (n_edges, 2) of int or None
        Node *index* pairs of the line elements of the mesh, if any (used to order nodes that
        share an x position).
    source : str
        The file the modes came from (for messages).
    """

    node_ids: np.ndarray
    coordinates: np.ndarray
    shapes: np.ndarray
    frequencies: np.ndarray | None = None
    modal_masses: np.ndarray | None = None
    numbers: np.ndarray | None = None
    node_sets: dict = field(default_factory=dict)
    edges: np.ndarray | None = None
    source: str = ""

    def __post_init__(self):
        ids = np.asarray(self.node_ids, dtype=int)
        xyz = np.asarray(self.coordinates, dtype=float)
        phi = np.asarray(self.shapes, dtype=float)
        object.__setattr__(self, "node_ids", ids)
        object.__setattr__(self, "coordinates", xyz)
        object.__setattr__(self, "shapes", phi)
        src = self.source
        if xyz.ndim != 2 or xyz.shape[1] != 3 or len(xyz) != len(ids):
            raise InputError(src, "", f"{len(ids)} node ids but coordinates of shape {xyz.shape}")
        if len(np.unique(ids)) != len(ids):
            dup = ids[np.flatnonzero(np.diff(np.sort(ids)) == 0)][:5]
            raise InputError(src, "", f"node ids appear twice: {', '.join(map(str, dup))}")
        if phi.ndim != 3 or phi.shape[0] != len(ids) or phi.shape[1] not in (3, 6):
            raise InputError(
                src, "", f"shapes must be (n_nodes={len(ids)}, 3 or 6, n_modes), got {phi.shape}"
            )
        if phi.shape[2] == 0:
            raise InputError(src, "", "the file holds no mode shapes")
        n = phi.shape[2]
        for name in ("frequencies", "modal_masses"):
            v = getattr(self, name)
            if v is not None:
                v = np.asarray(v, dtype=float).ravel()
                if len(v) != n:
                    raise InputError(src, "", f"{n} mode shapes but {len(v)} {name}")
                object.__setattr__(self, name, v)
        nums = np.arange(1, n + 1) if self.numbers is None else np.asarray(self.numbers, int)
        if len(nums) != n:
            raise InputError(src, "", f"{n} mode shapes but {len(nums)} mode numbers")
        if len(np.unique(nums)) != n:
            dup = nums[np.flatnonzero(np.diff(np.sort(nums)) == 0)][:5]
            raise InputError(src, "", f"mode numbers appear twice: {', '.join(map(str, dup))}")
        _check_values(src, xyz, phi, self.frequencies, self.modal_masses)
        object.__setattr__(self, "numbers", nums)
        object.__setattr__(
            self, "node_sets", {k: np.asarray(v, dtype=int) for k, v in self.node_sets.items()}
        )

    # -- properties -----------------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return len(self.node_ids)

    @property
    def n_modes(self) -> int:
        return self.shapes.shape[2]

    @property
    def has_rotations(self) -> bool:
        return self.shapes.shape[1] == 6

    def component(self, name: str) -> np.ndarray:
        """Shape component ``ux`` .. ``rz`` of every node and mode: (n_nodes, n_modes)."""
        j = COMPONENTS.index(name)
        if j >= self.shapes.shape[1]:
            raise InputError(self.source, "", f"the file has no rotations ({name})")
        return self.shapes[:, j, :]

    # -- look-ups -------------------------------------------------------------------------------
    def indices(self, ids) -> np.ndarray:
        """Node indices of node ids; a KeyError lists the ids that are not in the file."""
        ids = np.asarray(ids, dtype=int).ravel()
        order = np.argsort(self.node_ids)
        pos = np.searchsorted(self.node_ids[order], ids)
        pos = np.clip(pos, 0, len(order) - 1)
        found = self.node_ids[order][pos] == ids
        if not np.all(found):
            missing = ", ".join(map(str, ids[~found][:10]))
            more = " ..." if np.count_nonzero(~found) > 10 else ""
            raise KeyError(
                f"node ids {missing}{more} are not in {self.source or 'the mode file'} "
                f"(ids there run from {self.node_ids.min()} to {self.node_ids.max()}, "
                f"{self.n_nodes} nodes)"
            )
        return order[pos]

    # -- variations (copies) --------------------------------------------------------------------
    def select(self, numbers) -> ModeSet:
        """The modes with the given mode numbers (as in :attr:`numbers`), in that order."""
        numbers = np.asarray(numbers, dtype=int).ravel()
        twice = sorted({int(k) for k in numbers if np.count_nonzero(numbers == k) > 1})
        if twice:
            raise KeyError(f"modes {', '.join(map(str, twice))} are selected twice")
        where = {int(k): i for i, k in enumerate(self.numbers)}
        missing = [int(k) for k in numbers if int(k) not in where]
        if missing:
            raise KeyError(
                f"modes {', '.join(map(str, missing))} are not in {self.source or 'the file'} "
                f"(modes there: {_ranges(self.numbers)})"
            )
        idx = np.array([where[int(k)] for k in numbers], dtype=int)
        return replace(
            self,
            shapes=self.shapes[:, :, idx],
            frequencies=None if self.frequencies is None else self.frequencies[idx],
            modal_masses=None if self.modal_masses is None else self.modal_masses[idx],
            numbers=self.numbers[idx],
        )

    def transformed(
        self, *, length_scale: float = 1.0, origin=(0.0, 0.0, 0.0), axes=("x", "y", "z")
    ) -> ModeSet:
        """Coordinates and shapes in vbi3d's axes and metres.

        ``axes`` names, for vbi3d's x, y and z, the file axis (optionally negated) it is, e.g.
        ``("x", "-z", "y")`` for a file with y up; it must be a proper rotation.  Coordinates and
        translations are multiplied by ``length_scale``, then ``origin`` [m] (in vbi3d axes) is
        subtracted from the coordinates.  Rotations are unchanged by the scale.
        """
        R = axes_matrix(axes)
        xyz = self.coordinates @ R.T * length_scale - np.asarray(origin, dtype=float)
        phi = np.einsum("ab,nbm->nam", R, self.shapes[:, :3, :]) * length_scale
        if self.has_rotations:
            rot = np.einsum("ab,nbm->nam", R, self.shapes[:, 3:, :])
            phi = np.concatenate([phi, rot], axis=1)
        return replace(self, coordinates=xyz, shapes=phi)

    def with_values(self, *, frequencies=None, modal_masses=None) -> ModeSet:
        """A copy with frequencies [Hz] and/or modal masses [kg] replaced (None keeps)."""
        kw = {}
        if frequencies is not None:
            kw["frequencies"] = np.asarray(frequencies, dtype=float)
        if modal_masses is not None:
            kw["modal_masses"] = np.asarray(modal_masses, dtype=float)
        return replace(self, **kw)

    def unit_modal_mass(self) -> ModeSet:
        """Shapes scaled to unit modal mass (phi / sqrt(m_j)) when modal masses are known."""
        if self.modal_masses is None:
            return self
        m = self.modal_masses
        if np.any(~(m > 0)):
            bad = ", ".join(str(k) for k, v in zip(self.numbers, m, strict=True) if not v > 0)
            raise InputError(self.source, "", f"modal masses must be positive (modes {bad})")
        return replace(self, shapes=self.shapes / np.sqrt(m), modal_masses=np.ones_like(m))


    def in_si_units(self, *, length_m: float = 1.0, mass_kg: float = 1.0,
                    mass_normalised: bool = True) -> ModeSet:
        """The modes of an FE model built in other units, in SI.

        ``length_m``: the model's length unit in m (1e-3 for mm); ``mass_kg``: its mass unit in
        kg (1000 for t, the mass unit of N-mm-s and kN-m-s models).  A mode's scale is fixed by
        its generalised mass m = phi^T M phi, in the model's units: 1 for mass-normalised
        shapes (``mass_normalised``, unless the file gives modal masses), else the file's modal
        masses.  The same motion in SI has translations phi_u unchanged, rotations
        phi_r / length_m and generalised mass m * mass_kg, so that after
        :meth:`unit_modal_mass` the translations are phi_u / sqrt(m mass_kg) and the rotations
        phi_r / (sqrt(m mass_kg) length_m): a mass-normalised mode of a t-mm model has its
        translations divided by sqrt(1000) (not multiplied by 1e-3) and its rotations
        multiplied by sqrt(1000).  Coordinates are multiplied by ``length_m``."""
        shapes = self.shapes.copy()
        if self.has_rotations:
            shapes[:, 3:, :] /= length_m
        masses = self.modal_masses
        if masses is None and mass_normalised:
            masses = np.ones(self.n_modes)
        return replace(self, coordinates=self.coordinates * length_m, shapes=shapes,
                       modal_masses=None if masses is None else masses * mass_kg)


def _check_values(src: str, coordinates, shapes, frequencies, modal_masses) -> None:
    """Refuse NaN or infinity in what a mode file holds, and frequencies that are not positive
    (a rigid-body or mis-read mode), naming the file and the mode."""
    from vbi3d.config import check_finite

    for name, values in (("coordinates", coordinates), ("shapes", shapes),
                         ("frequencies_hz", frequencies), ("modal_masses_kg", modal_masses)):
        if values is not None:
            check_finite(src, "", name, np.asarray(values, dtype=float))
    if frequencies is not None and np.any(np.asarray(frequencies) <= 0):
        k = int(np.flatnonzero(np.asarray(frequencies) <= 0)[0])
        raise InputError(src, "", f"frequencies_hz[{k}] (mode {k + 1}) is "
                                  f"{float(frequencies[k]):g}: expected a positive frequency")


def axes_matrix(axes) -> np.ndarray:
    """Signed permutation matrix R with v_vbi3d = R v_file for ``axes`` like ("x", "-z", "y")."""
    axes = tuple(axes)
    R = np.zeros((3, 3))
    names = {"x": 0, "y": 1, "z": 2}
    for i, a in enumerate(axes):
        sign = -1.0 if a.startswith("-") else 1.0
        key = a.lstrip("+-").lower()
        if key not in names:
            raise ValueError(f"axis {a!r} is not one of x, y, z, -x, -y, -z")
        R[i, names[key]] = sign
    if len(axes) != 3 or not np.isclose(abs(np.linalg.det(R)), 1.0):
        raise ValueError(f"axes {list(axes)} must name each of x, y, z once")
    if np.linalg.det(R) < 0:
        raise ValueError(f"axes {list(axes)} mirror the model (left-handed); negate one of them")
    return R


def _ranges(numbers) -> str:
    nums = sorted(int(k) for k in numbers)
    out, start, prev = [], nums[0], nums[0]
    for k in nums[1:] + [None]:
        if k is not None and k == prev + 1:
            prev = k
            continue
        out.append(str(start) if start == prev else f"{start}-{prev}")
        if k is not None:
            start = prev = k
    return ", ".join(out)
