"""Cross-sections and support conditions of a frame bridge."""

from __future__ import annotations

from dataclasses import dataclass, fields

__all__ = ["Section", "Spring", "Support", "DOF_NAMES", "FIXED", "FREE"]

DOF_NAMES = ("ux", "uy", "uz", "rx", "ry", "rz")
"""Nodal DOFs of the frame: translations along and rotations about x (deck), y (lateral), z (up)."""

FIXED = "fixed"
FREE = "free"


@dataclass(frozen=True)
class Section:
    """Cross-section of one frame element (x along the deck, y lateral, z up).

    Attributes
    ----------
    E : float
        Young's modulus [Pa].
    G : float
        Shear modulus [Pa].
    A : float
        Area [m^2] (axial stiffness E*A).
    Iy : float
        Second moment of area for vertical bending, about the y axis [m^4].
    Iz : float
        Second moment of area for lateral bending, about the z axis [m^4].
    J : float
        Torsion constant [m^4] (torsional stiffness G*J).
    mass : float
        Mass per length [kg/m].
    polar_mass : float
        Polar mass moment of inertia per length about the shear centre axis [kg m^2/m = kg m].
    """

    E: float
    G: float
    A: float
    Iy: float
    Iz: float
    J: float
    mass: float
    polar_mass: float

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if not value > 0:
                raise ValueError(f"Section.{f.name} must be positive, got {value!r}")


@dataclass(frozen=True)
class Spring:
    """An elastic support condition: stiffness k [N/m for translations, N m/rad for rotations]."""

    k: float

    def __post_init__(self):
        if not self.k > 0:
            raise ValueError(f"Spring stiffness must be positive, got {self.k!r}")


Condition = str | Spring  # "fixed", "free" or Spring(k)


@dataclass(frozen=True)
class Support:
    """A support at deck position ``x`` with a condition for each DOF.

    Each of ``ux .. rz`` is ``"fixed"``, ``"free"`` or a :class:`Spring`. A support at a position
    where two simply supported spans meet acts on the end node of each span.

    Example
    -------
    >>> Support(0.0, uz="fixed", uy="fixed", rx="fixed", ux=Spring(1e9))
    """

    x: float
    ux: Condition = FREE
    uy: Condition = FREE
    uz: Condition = FREE
    rx: Condition = FREE
    ry: Condition = FREE
    rz: Condition = FREE

    def __post_init__(self):
        for name in DOF_NAMES:
            c = getattr(self, name)
            if not (isinstance(c, Spring) or c in (FIXED, FREE)):
                raise ValueError(f"Support.{name}: expected 'fixed', 'free' or Spring(k), got {c!r}")

    def conditions(self) -> dict[str, Condition]:
        return {name: getattr(self, name) for name in DOF_NAMES}

    @classmethod
    def pinned(cls, x: float, *, restrain_ux: bool = True) -> Support:
        """Fork bearing of a railway span: vertical, lateral and torsion held, bending rotations
        free; ``ux`` held at one bearing of each structure only."""
        return cls(x, ux=FIXED if restrain_ux else FREE, uy=FIXED, uz=FIXED, rx=FIXED)
