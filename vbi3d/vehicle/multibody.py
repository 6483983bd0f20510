"""The multibody assembler: rigid bodies, attachment points, spring-dampers -> :class:`VehicleModel`.

Every vehicle of vbi3d, from a moving load to an articulated group, is built here; nobody types
a vehicle matrix.  The kinematics are linear (small rotations): the displacement of a point at
lever arm ``a`` from the centre of gravity of a body with translation ``u`` and rotation ``theta``
is ``u + theta x a``.

Frame of a vehicle: x forward (the direction of travel), y to the left, z up; the origin is
anywhere the template likes (templates use the car-body centre, or the front of the group), and
z = 0 is the level of the axle centres.  Rail inputs are the motions of the rail at the wheel
contact points, referred to that level (the wheel radius does not enter the linear kinematics).

Generalised coordinates are ordered [free DOFs, rail inputs].  A body has either its own DOFs
(a subset of ``x, y, z, roll, pitch, yaw``) or follows the rail at an axle:

* 3D: ``z = (zL + zR)/2``, ``roll = (zL - zR)/(2 b0)``, ``y = (yL + yR)/2``;
* 2D: ``z = axleK.z``.

A rail-following body has no DOF of its own; its inertia lands in the rail blocks of M.

Example
-------
>>> asm = Assembly(dimension="2d")
>>> ws = asm.add_wheelset("ws1", x=0.0, mass=0.0, follow_rail=True)
>>> body = asm.add_body("body", mass=5750.0, position=(0.0, 0.0, 1.0), dofs=("z",))
>>> _ = asm.spring_damper(asm.point(body), asm.point(ws), "z", k=1.595e6, name="spring")
>>> model = asm.assemble(name="sprung mass", length=1.0, front_x=0.5)
>>> model.dof_names, model.rail_names
(('body.z',), ('axle1.z',))
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from vbi3d.units import G

__all__ = [
    "COMPONENTS",
    "Assembly",
    "Body",
    "Contact",
    "CreepTerm",
    "Element",
    "Point",
    "VehicleModel",
]

COMPONENTS = ("x", "y", "z", "roll", "pitch", "yaw")
"""Motion components of a rigid body, in the order of its 6-vector (u_x, u_y, u_z, rx, ry, rz)."""

_PLANAR = ("z", "pitch")
_UNIT = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
_SIDES = ("left", "right")

Row = dict[str, float]  # sparse linear form over generalised coordinates, keyed by name


def _axpy(out: Row, alpha: float, row: Mapping[str, float]) -> Row:
    if alpha != 0.0:
        for key, value in row.items():
            out[key] = out.get(key, 0.0) + alpha * value
    return out


@dataclass(frozen=True)
class Body:
    """A rigid body of a vehicle.

    Attributes
    ----------
    name : str
        Unique name; free DOFs are called ``"<name>.<component>"``.
    mass : float
        Mass [kg].
    inertia : tuple of float
        Roll, pitch and yaw moments of inertia (Ixx, Iyy, Izz) about the centre of gravity [kg m^2].
    position : tuple of float
        Centre of gravity in the vehicle frame (x forward, y left, z up from axle level) [m].
    dofs : tuple of str
        Own DOFs (components of :data:`COMPONENTS`); empty for a rail-following body.
    axle : int or None
        For a wheelset, the 0-based index of its axle.
    follows_rail : bool
        True if the body moves with the rail at its axle (no DOFs of its own).
    b0 : float
        Half the lateral distance between the two wheel-rail contact points [m].
    """

    name: str
    mass: float
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    dofs: tuple[str, ...] = ()
    axle: int | None = None
    follows_rail: bool = False
    b0: float = 0.75


@dataclass(frozen=True)
class Point:
    """An attachment point: a body and a lever arm from its centre of gravity [m].

    ``body`` is None for a rail point (the rail at wheel ``side`` of axle ``axle``).
    """

    body: str | None
    lever: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axle: int | None = None
    side: str | None = None

    def describe(self) -> str:
        if self.body is None:
            return f"rail(axle{self.axle + 1}.{self.side})"
        return f"{self.body}{tuple(round(v, 4) for v in self.lever)}"


@dataclass(frozen=True)
class Element:
    """A linear spring and viscous damper along ``direction`` between two points.

    The relative displacement is ``(displacement of first - displacement of second) . e_dir``.

    Attributes
    ----------
    name : str
    first, second : Point
    direction : {"x", "y", "z"}
    k : float
        Stiffness [N/m].
    c : float
        Viscous damping [N s/m].
    """

    name: str
    first: Point
    second: Point
    direction: str
    k: float
    c: float = 0.0


_LAW_KEYS = {"hertz_G", "friction", "flange_k", "flange_clearance", "flange_angle"}


@dataclass(frozen=True, eq=False)
class Contact:
    """A wheel-rail spring the engine may open (vertical contact is one-sided).

    Attributes
    ----------
    axle : int
        0-based axle index (the rail input names use ``axle{axle + 1}``).
    side : {"left", "right"}
        Wheel side (in 2D both wheels of an axle act on ``axleK.z``).
    direction : {"z", "y"}
        Direction of the spring.
    k : float
        Stiffness [N/m].
    c : float
        Damping [N s/m].
    w : numpy.ndarray
        Row vector over [free, rail]: relative displacement wheel - rail = ``w @ u`` [m]; negative
        is compression.  The spring force on the wheel is ``-k (w @ u) - c (w @ v)``.
    one_sided : bool
        True if the contact transmits compression only (vertical contact).
    rail : str
        Name of the rail input the spring acts on (``"axle1.left.z"``; ``"axle1.z"`` in 2D).
    creep : float
        Linear creep coefficient [N] (force per unit creepage, Kalker's f22 for lateral
        contact): the creep force ``-creep (w @ v) / V`` is a viscous damper whose coefficient
        ``creep / V`` depends on the speed V, so it enters C in :meth:`VehicleModel.at_speed`.
    creep_c : float
        After :meth:`VehicleModel.at_speed`: the part ``creep / V`` of ``c`` that is the creep
        damper [N s/m] (the linear creep force the nonlinear law saturates).
    hertz_G : float
        Vertical contact: Hertz constant G [m/N^(2/3)] of the nonlinear normal force
        ``(delta / G)^(3/2)`` that replaces ``k delta`` within the step (``k`` is its tangent
        at the static load); 0: the linear spring.
    friction : float
        Lateral contact: friction coefficient mu [-] at which the creep forces of this wheel
        saturate (Shen, Hedrick & Elkins 1983); 0: linear creep.
    flange_k, flange_clearance, flange_angle : float
        Lateral contact: flange contact past the flangeway clearance [m], lateral stiffness
        [N/m] and flange angle [rad] (:mod:`vbi3d.solve.contact_law`); ``flange_k`` 0: none.
    """

    axle: int
    side: str
    direction: str
    k: float
    c: float
    w: np.ndarray
    one_sided: bool = True
    rail: str = ""
    creep: float = 0.0
    creep_c: float = 0.0
    hertz_G: float = 0.0
    friction: float = 0.0
    flange_k: float = 0.0
    flange_clearance: float = 0.0
    flange_angle: float = 0.0

    @property
    def nonlinear(self) -> bool:
        """Whether the step loops add a nonlinear correction to this contact."""
        return bool(self.hertz_G or self.friction or self.flange_k)


@dataclass(frozen=True, eq=False)
class CreepTerm:
    """One term of a linear creep law: the generalised force ``-f * force_row * xi`` with the
    creepage ``xi = (velocity_row @ v) / V + displacement_row @ u`` at rolling speed V.

    Kalker's laws (``vbi3d.vehicle.contact``) are sums of such terms: a creep force is the
    coefficient times a creepage, and a creepage is a slip velocity over V (a damper f / V)
    plus the part that rolling makes of a displacement (the wheelset's yaw angle in the
    lateral creepage, the rolling-radius difference lambda y / r0 in the longitudinal one: a
    stiffness f, not symmetric).  Rows are over [free, rail]; ``force_row`` is the virtual
    displacement of the force's point along its direction (wheel minus rail), so the rail
    input takes the reaction.

    Attributes
    ----------
    f : float
        Creep coefficient [N, N m or N m^2].
    force_row, velocity_row, displacement_row : numpy.ndarray
    label : str
        What the term is (``"axle1.left: f11 longitudinal"``).
    """

    f: float
    force_row: np.ndarray
    velocity_row: np.ndarray
    displacement_row: np.ndarray
    axle: int = 0
    side: str = "left"
    label: str = ""

    def matrices(self, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """The term's (K, C) over [free, rail] at ``speed`` [m/s]: f a b^T and f/V a c^T."""
        return (self.f * np.outer(self.force_row, self.displacement_row),
                (self.f / speed) * np.outer(self.force_row, self.velocity_row))


@dataclass(frozen=True, eq=False)
class VehicleModel:
    """A linear vehicle: sparse M, C, K over [free DOFs, rail inputs] and gravity.

    Equations of motion: ``M a + C v + K u = gravity + R`` where ``R`` (non-zero on the rail
    inputs only) is the force the rail puts on the vehicle.  ``u`` is measured from the unloaded
    geometry, so gravity acts explicitly.  The force the vehicle puts on the rail at input r is
    ``-(M a + C v + K u - gravity)_r`` (see :meth:`rail_forces`).

    Attributes
    ----------
    name : str
    dimension : {"3d", "2d"}
    dof_names : tuple of str
        Free DOFs, e.g. ``"body.z"``, ``"bogie1.roll"``, ``"ws3.y"`` [m or rad].
    rail_names : tuple of str
        Prescribed rail inputs, per axle ``"axleK.left.z"``, ``"axleK.right.z"``,
        ``"axleK.left.y"``, ``"axleK.right.y"`` in 3D; ``"axleK.z"`` in 2D [m].
    M, C, K : scipy.sparse.csr_matrix
        Mass [kg, kg m^2], damping [N s/m] and stiffness [N/m] over [free, rail].
    gravity : numpy.ndarray
        Generalised gravity forces over [free, rail] [N or N m]; negative on vertical DOFs.
    contacts : tuple of Contact
        Wheel-rail springs (cars with wheelset DOFs); empty when wheelsets follow the rail.
    creep : tuple of CreepTerm
        The creep terms beyond each lateral contact's own damper ``Contact.creep`` (yaw and
        longitudinal creepage of wheelsets with a yaw DOF), added at the running speed by
        :meth:`at_speed`.
    rolling : tuple of CreepTerm
        After :meth:`at_speed`: the terms it added to K and C, at ``rolling_speed`` [m/s]
        (a lifted wheel's are taken out again, :meth:`creep_of_wheels`).
    axle_offsets : numpy.ndarray
        Distance of each axle behind the front of the vehicle [m].
    length : float
        Length of the vehicle (front to rear) [m].
    b0 : numpy.ndarray
        Half the lateral distance between the left and right contact points of each axle [m]
        (the left rail input acts at y = +b0, the right one at y = -b0).
    bodies : tuple of Body
    elements : tuple of Element
    template : str
        Name of the template that built the model (informative).
    """

    name: str
    dimension: str
    dof_names: tuple[str, ...]
    rail_names: tuple[str, ...]
    M: sp.csr_matrix
    C: sp.csr_matrix
    K: sp.csr_matrix
    gravity: np.ndarray
    contacts: tuple[Contact, ...]
    axle_offsets: np.ndarray
    length: float
    b0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    bodies: tuple[Body, ...] = ()
    elements: tuple[Element, ...] = ()
    template: str = ""
    front_x: float = 0.0
    mass_kg: float = 0.0
    creep: tuple[CreepTerm, ...] = ()
    rolling: tuple[CreepTerm, ...] = ()
    rolling_speed: float = 0.0
    _kinematics: dict = field(default_factory=dict, repr=False)
    _rest_K: sp.csr_matrix | None = field(default=None, repr=False)

    # -- sizes and names ---------------------------------------------------------------------
    @property
    def n_dofs(self) -> int:
        """Number of free DOFs."""
        return len(self.dof_names)

    @property
    def n_rail(self) -> int:
        """Number of rail inputs."""
        return len(self.rail_names)

    @property
    def n_axles(self) -> int:
        return len(self.axle_offsets)

    @property
    def mass(self) -> float:
        """Total mass [kg] (bodies plus the mass equivalent W/g of constant point loads)."""
        return self.mass_kg

    def index(self, name: str) -> int:
        """Position of a free DOF or rail input in [free, rail]."""
        names = self.dof_names + self.rail_names
        try:
            return names.index(name)
        except ValueError:
            raise KeyError(f"{self.name}: no DOF or rail input {name!r}") from None

    @cached_property
    def contact_inputs(self) -> np.ndarray:
        """For each contact, the position of its rail input in ``rail_names``."""
        return np.array([self.rail_names.index(c.rail) for c in self.contacts], dtype=int)

    def rail_index(self, axle: int, side: str | None = None, direction: str = "z") -> int:
        """Position in [free, rail] of the rail input of 0-based ``axle`` (``side`` in 3D)."""
        if self.dimension == "2d":
            return self.index(f"axle{axle + 1}.{direction}")
        return self.index(f"axle{axle + 1}.{side}.{direction}")

    def partition(self, A):
        """Blocks (ff, fr, rf, rr) of a matrix over [free, rail]."""
        n = self.n_dofs
        A = sp.csr_matrix(A)
        return A[:n, :n], A[:n, n:], A[n:, :n], A[n:, n:]

    def point_row(self, body: str, at: Sequence[float], direction: str) -> np.ndarray:
        """Row vector over [free, rail] giving the displacement [m] of the point of ``body`` at
        vehicle-frame position ``at`` [m] along ``direction`` (for sensors: floor accelerations,
        relative displacements)."""
        b = next((b for b in self.bodies if b.name == body), None)
        if b is None:
            raise KeyError(f"{self.name}: no body {body!r}")
        lever = tuple(float(a) - p for a, p in zip(at, b.position, strict=True))
        row = _point_row(self._kinematics[body], lever, direction)
        out = np.zeros(self.n_dofs + self.n_rail)
        names = self.dof_names + self.rail_names
        for key, value in row.items():
            out[names.index(key)] += value
        return out

    def at_speed(self, speed: float) -> VehicleModel:
        """This model rolling at ``speed`` [m/s]: the creep laws become dampers and stiffnesses.

        Linear creep theory gives a lateral creep force ``-f22 (y_w' - y_r') / V`` for the slip
        velocity of a wheel, i.e. a damper ``f22 / V`` between wheel and rail (each contact's
        ``creep``), and for a wheelset with a yaw DOF the terms of :attr:`creep`: dampers
        ``f / V`` and the stiffnesses of the rolling creepages (``f22 psi``,
        ``f11 lambda y / r0``), which make K unsymmetric.  Returns ``self`` when there is
        nothing to add; the result has no creep left, so applying it twice changes nothing.
        Its natural frequencies are still those at rest (without the creep stiffness).
        """
        if not (any(c.creep for c in self.contacts) or self.creep):
            return self
        if not speed > 0:
            raise ValueError(f"{self.name}: creep contacts need a speed > 0, got {speed} m/s")
        C = self.C.toarray()
        K = self.K.toarray()
        contacts = []
        for c in self.contacts:
            if c.creep:
                C += (c.creep / speed) * np.outer(c.w, c.w)
                c = replace(c, c=c.c + c.creep / speed, creep=0.0,
                            creep_c=c.creep_c + c.creep / speed)
            contacts.append(c)
        for t in self.creep:
            dK, dC = t.matrices(speed)
            K += dK
            C += dC
        return replace(self, C=_sparse(C), K=_sparse(K), contacts=tuple(contacts), creep=(),
                       rolling=self.creep, rolling_speed=float(speed),
                       _rest_K=self.K if self._rest_K is None else self._rest_K)

    def creep_of_wheels(self, wheels) -> tuple[np.ndarray, np.ndarray]:
        """The (K, C) [N/m, N s/m] that :meth:`at_speed` added for the rolling creep of the
        wheels ``wheels`` (a set of (axle, side)): what a lifted wheel no longer transmits
        besides its contacts' own springs and dampers.  Zeros when there are none."""
        nq = self.n_dofs + self.n_rail
        K, C = np.zeros((nq, nq)), np.zeros((nq, nq))
        for t in self.rolling:
            if (t.axle, t.side) in wheels:
                dK, dC = t.matrices(self.rolling_speed)
                K += dK
                C += dC
        return K, C

    # -- statics and modes (rails fixed) -----------------------------------------------------
    def static_displacement(self) -> np.ndarray:
        """Free-DOF displacements under gravity with the rails fixed at zero [m, rad]."""
        n = self.n_dofs
        if n == 0:
            return np.zeros(0)
        Kff = self.K[:n, :n].toarray()
        # rolling creep (at_speed) makes K unsymmetric; at rest it is symmetric
        kind = "sym" if np.array_equal(Kff, Kff.T) else "gen"
        try:
            return scipy.linalg.solve(Kff, self.gravity[:n], assume_a=kind)
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgError) as exc:
            raise ValueError(f"{self.name}: K is singular with the rails fixed ({exc})") from None

    def static_state(self) -> np.ndarray:
        """Full state [free, rail] of static equilibrium with the rails at zero."""
        return np.concatenate([self.static_displacement(), np.zeros(self.n_rail)])

    def rail_forces(self, u: np.ndarray, v: np.ndarray | None = None,
                    a: np.ndarray | None = None) -> np.ndarray:
        """Forces the vehicle puts on the rail inputs, ``-(M a + C v + K u - gravity)_r`` [N].

        ``u``, ``v``, ``a`` are displacements, velocities, accelerations over [free, rail].
        Vertical entries are negative when the vehicle pushes the rail down.
        """
        f = self.K @ u - self.gravity
        if v is not None:
            f = f + self.C @ v
        if a is not None:
            f = f + self.M @ a
        return -np.asarray(f)[self.n_dofs:]

    def static_rail_forces(self) -> np.ndarray:
        """Forces on the rail inputs in static equilibrium with the rails fixed [N]."""
        return self.rail_forces(self.static_state())

    def static_axle_loads(self) -> np.ndarray:
        """Static vertical load of each axle on the track [N], positive downward."""
        forces = self.static_rail_forces()
        loads = np.zeros(self.n_axles)
        for i, name in enumerate(self.rail_names):
            if name.endswith(".z"):
                axle = int(name.split(".")[0][4:]) - 1
                loads[axle] -= forces[i]
        return loads

    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Natural frequencies [Hz] (ascending) and M-normalised mode shapes (columns over the
        free DOFs), with the rails fixed and the vehicle at rest (no creep stiffness; rolling
        modes: :func:`vbi3d.vehicle.stability.critical_speed`).  Computed once per model
        (returns copies)."""
        f, phi = self._eig
        return f.copy(), phi.copy()

    @cached_property
    def _eig(self) -> tuple[np.ndarray, np.ndarray]:
        n = self.n_dofs
        if n == 0:
            return np.zeros(0), np.zeros((0, 0))
        Mff = self.M[:n, :n].toarray()
        Kff = (self.K if self._rest_K is None else self._rest_K)[:n, :n].toarray()
        lam, phi = scipy.linalg.eigh(Kff, Mff)
        lam = np.clip(lam, 0.0, None)
        return np.sqrt(lam) / (2.0 * np.pi), phi

    def natural_frequencies(self) -> np.ndarray:
        """Natural frequencies with the rails fixed [Hz], ascending."""
        return self.modes()[0]

    def mode_labels(self) -> list[str]:
        """For each mode, the free DOF with the largest share of kinetic energy."""
        n = self.n_dofs
        if n == 0:
            return []
        _, phi = self.modes()
        Mdiag = self.M.diagonal()[:n]
        energy = Mdiag[:, None] * phi**2
        return [self.dof_names[i] for i in np.argmax(energy, axis=0)]

    def summary(self) -> dict:
        """Plain-data description (for ``vbi3d models show --json``)."""
        return {
            "name": self.name,
            "template": self.template,
            "dimension": self.dimension,
            "n_dofs": self.n_dofs,
            "dof_names": list(self.dof_names),
            "rail_names": list(self.rail_names),
            "mass_kg": self.mass,
            "length_m": self.length,
            "axle_positions_m": [float(x) for x in self.axle_offsets],
            "static_axle_loads_N": [float(x) for x in self.static_axle_loads()],
            "frequencies_hz": [float(f) for f in self.natural_frequencies()],
            "mode_labels": self.mode_labels(),
            "n_contacts": len(self.contacts),
        }


def _body_kinematics(body: Body, dimension: str) -> list[Row]:
    """Six rows (one per component) giving the body's motion in generalised coordinates."""
    rows: list[Row] = [{} for _ in COMPONENTS]
    if body.follows_rail:
        k = body.axle + 1
        if dimension == "2d":
            rows[2] = {f"axle{k}.z": 1.0}
        else:
            L, R = f"axle{k}.left", f"axle{k}.right"
            rows[1] = {f"{L}.y": 0.5, f"{R}.y": 0.5}
            rows[2] = {f"{L}.z": 0.5, f"{R}.z": 0.5}
            rows[3] = {f"{L}.z": 0.5 / body.b0, f"{R}.z": -0.5 / body.b0}
        return rows
    for comp in body.dofs:
        rows[COMPONENTS.index(comp)] = {f"{body.name}.{comp}": 1.0}
    return rows


def _point_row(kin: list[Row], lever: Sequence[float], direction: str) -> Row:
    """Displacement of a point at ``lever`` along ``direction``: e.u + theta.(a x e)."""
    e = _UNIT[direction]
    a = [float(v) for v in lever]
    # e, then a x e (written out: numpy's cross of two 3-vectors costs 30 times as much)
    g = (*e, a[1] * e[2] - a[2] * e[1], a[2] * e[0] - a[0] * e[2], a[0] * e[1] - a[1] * e[0])
    row: Row = {}
    for comp, coeff in enumerate(g):
        if coeff != 0.0:
            _axpy(row, float(coeff), kin[comp])
    return row


class Assembly:
    """Collects bodies, points and elements of one vehicle and assembles a :class:`VehicleModel`.

    Parameters
    ----------
    dimension : {"3d", "2d"}
        In 2D every body keeps only its ``z`` and ``pitch`` DOFs and each axle has one rail input
        ``axleK.z``; elements that no longer move anything are dropped.  So a template written
        once for 3D gives the vertical-plane model from the same data.
    """

    def __init__(self, dimension: str = "3d"):
        if dimension not in ("3d", "2d"):
            raise ValueError(f'dimension must be "3d" or "2d", got {dimension!r}')
        self.dimension = dimension
        self.bodies: dict[str, Body] = {}
        self.axles: list[float] = []
        self.b0: list[float] = []
        self.elements: list[Element] = []
        self.contacts: list[tuple[Element, int, str, bool, float, dict]] = []
        self.creeps: list[tuple[Point, int, str, dict, float, float]] = []
        self.loads: list[tuple[Point, str, float]] = []

    # -- items -------------------------------------------------------------------------------
    def add_body(self, name: str, *, mass: float, inertia: Sequence[float] = (0.0, 0.0, 0.0),
                 position: Sequence[float] = (0.0, 0.0, 0.0),
                 dofs: Sequence[str] = ("y", "z", "roll", "pitch", "yaw")) -> Body:
        """Add a body with its own DOFs (mass [kg], inertia [kg m^2], position [m])."""
        if name in self.bodies:
            raise ValueError(f"duplicate body name {name!r}")
        bad = [d for d in dofs if d not in COMPONENTS]
        if bad:
            raise ValueError(f"body {name!r}: unknown DOF {bad[0]!r} (known: {COMPONENTS})")
        if self.dimension == "2d":
            dofs = [d for d in dofs if d in _PLANAR]
        body = Body(name, float(mass), tuple(float(v) for v in inertia),
                    tuple(float(v) for v in position), tuple(dofs))
        self.bodies[name] = body
        return body

    def add_axle(self, x: float, b0: float = 0.75) -> int:
        """Register an axle at longitudinal position ``x`` [m] whose wheel-rail contact points
        are at y = +-b0 [m]; returns its 0-based index."""
        self.axles.append(float(x))
        self.b0.append(float(b0))
        return len(self.axles) - 1

    def add_wheelset(self, name: str, *, x: float, mass: float, roll_inertia: float = 0.0,
                     b0: float = 0.75, follow_rail: bool = True,
                     dofs: Sequence[str] = ("y", "z", "roll")) -> Body:
        """Add a wheelset on a new axle at ``x`` [m] (centre at z = 0).

        With ``follow_rail`` it moves with the rail (no DOFs); otherwise it has ``dofs`` and
        must be connected to the rail by :meth:`contact` springs.
        """
        axle = self.add_axle(x, b0)
        # an axisymmetric rotor about y: its yaw inertia is its roll inertia
        inertia = (float(roll_inertia), 0.0, float(roll_inertia))
        if follow_rail:
            body = Body(name, float(mass), inertia, (float(x), 0.0, 0.0),
                        (), axle, True, float(b0))
            if name in self.bodies:
                raise ValueError(f"duplicate body name {name!r}")
            self.bodies[name] = body
            return body
        body = self.add_body(name, mass=mass, inertia=inertia, position=(x, 0.0, 0.0),
                             dofs=dofs)
        body = Body(body.name, body.mass, body.inertia, body.position, body.dofs, axle, False,
                    float(b0))
        self.bodies[name] = body
        return body

    def point(self, body: Body | str, at: Sequence[float] | None = None) -> Point:
        """Attachment point of ``body`` at vehicle-frame position ``at`` [m] (default: its CG)."""
        b = self.bodies[body if isinstance(body, str) else body.name]
        if at is None:
            return Point(b.name)
        lever = tuple(float(a) - p for a, p in zip(at, b.position, strict=True))
        return Point(b.name, lever)

    def rail_point(self, axle: int, side: str) -> Point:
        """The rail under wheel ``side`` ("left"/"right") of 0-based ``axle``."""
        if side not in _SIDES:
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        return Point(None, (0.0, 0.0, 0.0), axle, side)

    def spring_damper(self, first: Point, second: Point, direction: str, *, k: float,
                      c: float = 0.0, name: str = "") -> Element:
        """Spring k [N/m] and damper c [N s/m] along ``direction`` between two points."""
        if direction not in _UNIT:
            raise ValueError(f"direction must be x, y or z, got {direction!r}")
        if k < 0 or c < 0:
            raise ValueError(f"element {name!r}: k and c must be >= 0 (k={k}, c={c})")
        el = Element(name or f"e{len(self.elements) + 1}", first, second, direction,
                     float(k), float(c))
        self.elements.append(el)
        return el

    def contact(self, wheel: Point, axle: int, side: str, direction: str, *, k: float,
                c: float = 0.0, one_sided: bool | None = None, name: str = "",
                creep: float = 0.0, **law: float) -> Element:
        """Wheel-rail spring between a wheel point and the rail; listed in ``contacts``.

        ``creep`` [N] is a linear creep coefficient: a damper ``creep / V`` added at the
        running speed V (:meth:`VehicleModel.at_speed`).  ``law``: the nonlinear contact's
        constants (:class:`Contact`: ``hertz_G``, ``friction``, ``flange_k``,
        ``flange_clearance``, ``flange_angle``).
        """
        el = self.spring_damper(wheel, self.rail_point(axle, side), direction, k=k, c=c,
                                name=name or f"contact.axle{axle + 1}.{side}.{direction}")
        if one_sided is None:
            one_sided = direction == "z"
        unknown = set(law) - _LAW_KEYS
        if unknown:
            raise ValueError(f"contact {el.name}: unknown law constants {sorted(unknown)}")
        self.contacts.append((el, axle, side, one_sided, float(creep),
                              {k: float(v) for k, v in law.items()}))
        return el

    def rolling_creep(self, wheel: Point, axle: int, side: str, coefficients: Mapping[str, float],
                      *, conicity: float, rolling_radius: float) -> None:
        """Kalker's linear creep of a wheel whose wheelset has a yaw DOF (Kalker 1967;
        the wheelset equations of Wickens 1965).

        With s = +1 (left) or -1 (right), the contact point at y = s b0, psi the wheelset's
        yaw, y the wheel - rail lateral displacement and lambda the equivalent conicity
        (rolling radius r0 + s lambda y):

            xi_x = x'_c / V - s lambda y / r0    (x_c = -s b0 psi: the contact point's x),
            xi_y = y' / V - psi,                 phi = psi' / V,
            F_x = -f11 xi_x,   F_y = -f22 xi_y - f23 phi,   M_z = f23 xi_y - f33 phi.

        The slip-velocity damper f22 / V of ``y'`` is the lateral contact's own ``creep``
        (:meth:`contact`); this adds the rest as :class:`CreepTerm` (``coefficients``: f11,
        f22 [N], f23 [N m], f33 [N m^2]).
        """
        self.creeps.append((wheel, axle, side, dict(coefficients), float(conicity),
                            float(rolling_radius)))

    def point_load(self, point: Point, direction: str, force: float) -> None:
        """A constant force [N] on a point (moving loads; negative z is downward)."""
        self.loads.append((point, direction, float(force)))

    # -- assembly ----------------------------------------------------------------------------
    def _rail_names(self) -> list[str]:
        names = []
        for i in range(len(self.axles)):
            k = i + 1
            if self.dimension == "2d":
                names.append(f"axle{k}.z")
            else:
                names += [f"axle{k}.left.z", f"axle{k}.right.z",
                          f"axle{k}.left.y", f"axle{k}.right.y"]
        return names

    def _row(self, point: Point, direction: str, kin: dict[str, list[Row]]) -> Row:
        if point.body is None:
            k = point.axle + 1
            if direction == "x":
                return {}
            if self.dimension == "2d":
                return {f"axle{k}.z": 1.0} if direction == "z" else {}
            return {f"axle{k}.{point.side}.{direction}": 1.0}
        return _point_row(kin[point.body], point.lever, direction)

    def assemble(self, *, name: str, length: float, front_x: float,
                 template: str = "") -> VehicleModel:
        """Build the :class:`VehicleModel`.

        ``front_x`` is the x of the vehicle's front [m]; axle offsets are ``front_x - x_axle``.
        """
        kin = {b.name: _body_kinematics(b, self.dimension) for b in self.bodies.values()}
        dof_names = [f"{b.name}.{c}" for b in self.bodies.values() for c in b.dofs]
        rail_names = self._rail_names()
        names = dof_names + rail_names
        index = {n: i for i, n in enumerate(names)}
        nq = len(names)

        def dense(row: Row) -> np.ndarray:
            out = np.zeros(nq)
            for key, value in row.items():
                out[index[key]] += value
            return out

        M = np.zeros((nq, nq))
        gravity = np.zeros(nq)
        for b in self.bodies.values():
            diag = (b.mass, b.mass, b.mass) + tuple(b.inertia)
            for comp, m in enumerate(diag):
                t = dense(kin[b.name][comp])
                if m:
                    M += m * np.outer(t, t)
            gravity -= b.mass * G * dense(kin[b.name][2])
        for point, direction, force in self.loads:
            gravity += force * dense(self._row(point, direction, kin))

        K = np.zeros((nq, nq))
        C = np.zeros((nq, nq))
        kept: list[Element] = []
        rows: dict[int, np.ndarray] = {}
        creeping = {id(el) for el, *_, creep, _law in self.contacts if creep}
        for el in self.elements:
            if el.k == 0.0 and el.c == 0.0 and id(el) not in creeping:
                continue
            w = dense(self._row(el.first, el.direction, kin)) - dense(
                self._row(el.second, el.direction, kin))
            if not np.any(w):
                continue  # moves nothing in this dimension (e.g. a lateral spring in 2D)
            K += el.k * np.outer(w, w)
            C += el.c * np.outer(w, w)
            kept.append(el)
            rows[id(el)] = w
        contacts = tuple(
            Contact(axle, side, el.direction, el.k, el.c, rows[id(el)], one_sided,
                    next(iter(self._row(el.second, el.direction, kin))), creep, **law)
            for el, axle, side, one_sided, creep, law in self.contacts if id(el) in rows
        )
        creep = []
        for wheel, axle, side, f, conicity, r0 in self.creeps:
            yaw = dense(kin[wheel.body][COMPONENTS.index("yaw")])
            if not np.any(yaw):
                continue  # no yaw DOF (2D, or a wheelset without yaw): only the y' damper
            s_side = 1.0 if side == "left" else -1.0
            rail = self.rail_point(axle, side)
            w_x = dense(self._row(wheel, "x", kin))
            w_y = dense(self._row(wheel, "y", kin)) - dense(self._row(rail, "y", kin))
            zero = np.zeros(nq)
            tag = f"axle{axle + 1}.{side}"
            creep += [
                CreepTerm(f["f11"], w_x, w_x, -s_side * conicity / r0 * w_y, axle, side,
                          f"{tag}: f11 longitudinal (yaw rate, rolling-radius difference)"),
                CreepTerm(f["f22"], w_y, zero, -yaw, axle, side,
                          f"{tag}: f22 lateral (yaw angle)"),
                CreepTerm(f["f23"], w_y, yaw, zero, axle, side,
                          f"{tag}: f23 lateral force of spin"),
                CreepTerm(f["f23"], yaw, -w_y, yaw, axle, side,
                          f"{tag}: f23 spin moment of lateral creep"),
                CreepTerm(f["f33"], yaw, yaw, zero, axle, side, f"{tag}: f33 spin moment"),
            ]
        mass = sum(b.mass for b in self.bodies.values())
        mass -= sum(f for _, d, f in self.loads if d == "z") / G
        return VehicleModel(
            name=name,
            dimension=self.dimension,
            dof_names=tuple(dof_names),
            rail_names=tuple(rail_names),
            M=_sparse(M), C=_sparse(C), K=_sparse(K),
            gravity=gravity,
            contacts=contacts,
            axle_offsets=float(front_x) - np.asarray(self.axles, dtype=float),
            length=float(length),
            b0=np.asarray(self.b0, dtype=float),
            bodies=tuple(self.bodies.values()),
            elements=tuple(kept),
            template=template,
            front_x=float(front_x),
            mass_kg=float(mass),
            creep=tuple(creep),
            _kinematics=kin,
        )


def _sparse(A: np.ndarray) -> sp.csr_matrix:
    """CSR copy of ``A`` without round-off entries (|a| < 1e-14 max|A|)."""
    scale = float(np.abs(A).max()) if A.size else 0.0
    return sp.csr_matrix(np.where(np.abs(A) > 1e-14 * scale, A, 0.0))
