"""Vehicle templates: builders registered by name, each a parameter dataclass + the assembler.

A model file says ``template = "car15"`` and gives the template's parameters; the template turns
them into bodies, points and spring-dampers of :class:`~vbi3d.vehicle.multibody.Assembly`.
Every template builds both the 3D model and, from the same data, the vertical-plane 2D model
(``dimension="2d"``: bodies keep z and pitch, one rail input ``axleK.z`` per axle).

Registered templates (see ``docs/vehicles.md`` for the element lists):

======================  ==========================================================  ==========
name                    what                                                        free DOFs
======================  ==========================================================  ==========
``moving_load``         constant axle loads, no inertia                             0
``sprung_mass``         one mass on one spring-damper (optional unsprung mass)      1
``car2d_3dof``          Lagoscuro study Fig. 3: bogie, body, bogie vertical only    3
``car2d``               TTB-2D car: body and bogies bounce + pitch (2D lumped data) 6
``car15``               body + 2 bogies x (y, z, roll, pitch, yaw); rail-following  15
``car27``               car15 + wheelsets (y, z, roll) on wheel-rail springs        27
``articulated``         N bodies on N+1 shared bogies, inter-car links (KTX)        16N + 11
======================  ==========================================================  ==========

Stiffness and damping values of 3D templates are **per side** (primary: per axle and side;
secondary: per bogie and side); 2D templates take the lumped values (primary per axle, secondary
per bogie, both sides together), as the sources give them.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from vbi3d import schema
from vbi3d.config import REQUIRED, Table
from vbi3d.units import G

from . import contact as _contact
from .multibody import Assembly, VehicleModel
from .params import param, read_params

__all__ = [
    "TEMPLATES",
    "Template",
    "build_vehicle",
    "register_template",
    "hertz_stiffness",
    "wheel_creep_coefficients",
    "MovingLoad",
    "SprungMass",
    "Car3Dof",
    "Car2D",
    "Car3D",
    "Articulated",
]


@dataclass(frozen=True)
class Template:
    """A registered builder: ``build(params, dimension, name) -> VehicleModel``."""

    name: str
    params: type
    build: Callable[..., VehicleModel]
    doc: str = ""


TEMPLATES: dict[str, Template] = {}


def register_template(name: str, params: type) -> Callable:
    """Decorator registering a builder under ``name`` with its parameter dataclass."""

    def deco(fn: Callable[..., VehicleModel]) -> Callable[..., VehicleModel]:
        TEMPLATES[name] = Template(name, params, fn, (fn.__doc__ or "").strip().split("\n")[0])
        schema.register(_parameter_table(TEMPLATES[name]))
        return fn

    return deco


def _parameter_table(t: Template) -> schema.Spec:
    """The schema table ``parameters.<template>:``: one key per field of the parameter
    dataclass, with the kind, default and bounds :func:`~vbi3d.vehicle.params.read_params`
    reads it with (the field metadata: ``positive``, ``signed``, ``length``, ``choices``)."""
    hints = typing.get_type_hints(t.params)
    keys = []
    for f in dataclasses.fields(t.params):
        tp = hints[f.name]
        if typing.get_origin(tp) in (typing.Union, types.UnionType):
            tp = [a for a in typing.get_args(tp) if a is not type(None)][0]
        meta = f.metadata
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = REQUIRED
        positive = bool(meta.get("positive", False))
        nonneg = not meta.get("signed", False) and not positive
        kind = {float: "float", int: "int", bool: "bool", str: "str"}.get(tp, "floats")
        bounds: dict = {}
        if kind in ("float", "floats"):
            bounds = {"positive": positive, "nonnegative": nonneg}
        elif kind == "int":
            bounds = {"positive": positive}
        elif kind == "str":
            bounds = {"choices": meta.get("choices")}
        if kind == "floats":
            bounds["length"] = meta.get("length")
        keys.append(schema.Key(f.name, kind, schema.unit_of(f.name), meta.get("doc", ""),
                               default, **bounds))
    return schema.Spec(f"parameters.{t.name}:", t.doc.rstrip(".") or f"parameters of {t.name}",
                       tuple(keys))


def build_vehicle(template: str, parameters: Table | dict | object, *, dimension: str = "3d",
                  name: str | None = None, source: str = "<parameters>") -> VehicleModel:
    """Build a vehicle from a template name and its parameters.

    ``parameters`` is a :class:`~vbi3d.config.Table` (from a model file), a plain dict, or an
    instance of the template's parameter dataclass.
    """
    if template not in TEMPLATES:
        known = ", ".join(sorted(TEMPLATES))
        raise KeyError(f"no vehicle template {template!r} (known: {known})")
    t = TEMPLATES[template]
    if isinstance(parameters, t.params):
        p = parameters
    else:
        # the template's own schema table (vbi3d.schema): its keys are the dataclass fields
        if isinstance(parameters, Table):
            table = Table(parameters.data, parameters.source, parameters.path,
                          schema=f"parameters.{template}:")
        else:
            table = Table(parameters, source, "parameters", schema=f"parameters.{template}:")
        p = read_params(t.params, table)
    return t.build(p, dimension, name or template)


def wheel_creep_coefficients(wheel_load: float, wheel_radius: float,
                             rail_head_radius: float = 0.3) -> dict[str, float]:
    """Kalker's f11, f22 [N], f23 [N m], f33 [N m^2] of one wheel at ``wheel_load`` [N]: the
    Hertz ellipse of a conical tread of rolling radius ``wheel_radius`` [m] on a rail head of
    transverse radius ``rail_head_radius`` [m] (steel, E = 210 GPa, nu = 0.3), and Kalker's
    coefficients of its a/b (:mod:`vbi3d.vehicle.contact`).  An 80 kN wheel of 0.46 m on a
    0.3 m head: a/b = 1.33, f22 = 11.2 MN."""
    return _contact.creep_coefficients(_contact.hertz_ellipse(max(wheel_load, 1.0), wheel_radius,
                                                              rail_head_radius))


def hertz_stiffness(wheel_load: float, wheel_radius: float) -> float:
    """Linearised Hertz contact stiffness of one wheel [N/m] at static wheel load [N].

    Hertz law P = (dz/Gc)^(3/2) with Gc = 4.57e-8 R^-0.149 m/N^(2/3) for a conical tread
    (Zhai, Vehicle-Track Coupled Dynamics; a literature value not checked against the book
    here), so
    k = dP/dz = 3/(2 Gc) P0^(1/3).
    """
    Gc = 4.57e-8 * wheel_radius**-0.149
    return 1.5 / Gc * max(wheel_load, 0.0) ** (1.0 / 3.0)


# ----------------------------------------------------------------------------------------------
# moving loads and simple 2D vehicles
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class MovingLoad:
    """Constant axle loads (no inertia, no stiffness)."""

    axle_loads_N: tuple[float, ...] = param(doc="load of each axle, downward [N]")
    axle_offsets_m: tuple[float, ...] = param(doc="distance of each axle behind the front [m]")
    length_m: float = param(0.0, doc="length of the unit; 0: last axle offset [m]")
    b0_m: float = param(0.75, positive=True, doc="half distance of the contact points [m]")


@register_template("moving_load", MovingLoad)
def _moving_load(p: MovingLoad, dimension: str, name: str) -> VehicleModel:
    """Constant axle loads: zero free DOFs, gravity on the rail inputs = axle load."""
    if len(p.axle_loads_N) != len(p.axle_offsets_m):
        raise ValueError(f"{name}: {len(p.axle_loads_N)} axle loads but "
                         f"{len(p.axle_offsets_m)} axle offsets")
    asm = Assembly(dimension)
    for P, off in zip(p.axle_loads_N, p.axle_offsets_m, strict=True):
        axle = asm.add_axle(-off, p.b0_m)
        for side in ("left", "right"):  # in 2D both halves land on axleK.z
            asm.point_load(asm.rail_point(axle, side), "z", -0.5 * P)
    length = p.length_m or (max(p.axle_offsets_m) if p.axle_offsets_m else 0.0)
    return asm.assemble(name=name, length=length, front_x=0.0, template="moving_load")


@dataclass(frozen=True, kw_only=True)
class SprungMass:
    """One mass on one vertical spring-damper over one axle."""

    mass_kg: float = param(positive=True, doc="sprung mass [kg]")
    stiffness_N_m: float = param(positive=True, doc="suspension stiffness [N/m]")
    damping_Ns_m: float = param(0.0, doc="suspension damping [N s/m]")
    wheel_mass_kg: float = param(0.0, doc="unsprung mass following the rail [kg]")
    length_m: float = param(0.0, doc="length of the unit; the axle is at its middle [m]")
    height_m: float = param(1.0, signed=True, doc="height of the mass above the axle [m]")
    b0_m: float = param(0.75, positive=True, doc="half distance of the contact points [m]")


@register_template("sprung_mass", SprungMass)
def _sprung_mass(p: SprungMass, dimension: str, name: str) -> VehicleModel:
    """A single sprung mass (vertical DOF) on a rail-following wheel."""
    asm = Assembly(dimension)
    ws = asm.add_wheelset("wheel", x=0.0, mass=p.wheel_mass_kg, b0=p.b0_m)
    body = asm.add_body("body", mass=p.mass_kg, position=(0.0, 0.0, p.height_m), dofs=("z",))
    asm.spring_damper(asm.point(body), asm.point(ws), "z", k=p.stiffness_N_m, c=p.damping_Ns_m,
                      name="suspension")
    return asm.assemble(name=name, length=p.length_m, front_x=0.5 * p.length_m,
                        template="sprung_mass")


@dataclass(frozen=True, kw_only=True)
class Car3Dof:
    """Lagoscuro viaduct study (FADLESS) Fig. 3: vertical DOFs of front bogie, car body, rear
    bogie (no pitch)."""

    body_mass_kg: float = param(positive=True, doc="car body mass M2 [kg]")
    bogie_mass_kg: float = param(positive=True, doc="bogie mass M1 [kg]")
    wheelset_mass_kg: float = param(0.0, doc="wheelset mass M_W (follows the rail) [kg]")
    k1_N_m: float = param(positive=True, doc="primary stiffness K_V per axle [N/m]")
    c1_Ns_m: float = param(0.0, doc="primary damping C_V per axle [N s/m]")
    k2_N_m: float = param(positive=True, doc="secondary stiffness K_VV per bogie [N/m]")
    c2_Ns_m: float = param(0.0, doc="secondary damping C_VV per bogie [N s/m]")
    half_wheelbase_m: float = param(positive=True, doc="half axle spacing in a bogie [m]")
    half_bogie_distance_m: float = param(positive=True, doc="half bogie-centre distance [m]")
    front_overhang_m: float = param(0.0, doc="body front beyond the front bogie centre [m]")
    rear_overhang_m: float = param(0.0, doc="body rear beyond the rear bogie centre [m]")
    b0_m: float = param(0.75, positive=True, doc="half distance of the contact points [m]")


@register_template("car2d_3dof", Car3Dof)
def _car3dof(p: Car3Dof, dimension: str, name: str) -> VehicleModel:
    """Lagoscuro viaduct study Fig. 3 three-DOF car (eqs 2-4): bogie z, body z, bogie z."""
    geo = _Geometry(p.half_bogie_distance_m, p.half_wheelbase_m, p.front_overhang_m,
                    p.rear_overhang_m, b0=p.b0_m, b1=0.0, b2=0.0, h1=1.0, h2=0.5, h3=0.5)
    spr = _Springs(k1z=p.k1_N_m, c1z=p.c1_Ns_m, k2z=p.k2_N_m, c2z=p.c2_Ns_m)
    asm = Assembly(dimension)
    _bogie_car(asm, geo, spr, body=(p.body_mass_kg, (0.0, 0.0, 0.0), ("z",)),
               bogie=(p.bogie_mass_kg, (0.0, 0.0, 0.0), ("z",)),
               wheelset=(p.wheelset_mass_kg, 0.0), sides=(0.0,))
    return asm.assemble(name=name, length=geo.length, front_x=geo.front_x, template="car2d_3dof")


@dataclass(frozen=True, kw_only=True)
class Car2D:
    """TTB-2D vehicle (Cantero 2022, Table 1): body and two bogies, bounce and pitch, lumped
    data."""

    body_mass_kg: float = param(positive=True, doc="car body mass m [kg]")
    body_pitch_inertia_kgm2: float = param(positive=True, doc="body pitch inertia I_v [kg m^2]")
    bogie_mass_kg: float = param(positive=True, doc="bogie mass m_B [kg]")
    bogie_pitch_inertia_kgm2: float = param(positive=True, doc="bogie pitch inertia I_B [kg m^2]")
    wheelset_mass_kg: float = param(0.0, doc="axle + wheels mass m_w (follows the rail) [kg]")
    k1_N_m: float = param(positive=True, doc="primary stiffness k_p per axle [N/m]")
    c1_Ns_m: float = param(0.0, doc="primary damping c_p per axle [N s/m]")
    k2_N_m: float = param(positive=True, doc="secondary stiffness k_s per bogie [N/m]")
    c2_Ns_m: float = param(0.0, doc="secondary damping c_s per bogie [N s/m]")
    half_wheelbase_m: float = param(positive=True, doc="half bogie wheelbase L_B/2 [m]")
    half_bogie_distance_m: float = param(positive=True, doc="half bogie-centre distance [m]")
    front_overhang_m: float = param(0.0, doc="body front beyond the front bogie centre [m]")
    rear_overhang_m: float = param(0.0, doc="body rear beyond the rear bogie centre [m]")
    cg_forward_m: float = param(0.0, signed=True,
                                doc="body CG ahead of the midpoint between bogies [m]")
    b0_m: float = param(0.75, positive=True, doc="half distance of the contact points [m]")


@register_template("car2d", Car2D)
def _car2d(p: Car2D, dimension: str, name: str) -> VehicleModel:
    """TTB-2D car: body and bogie bounce + pitch on four rail-following wheelsets."""
    geo = _Geometry(p.half_bogie_distance_m, p.half_wheelbase_m, p.front_overhang_m,
                    p.rear_overhang_m, b0=p.b0_m, b1=0.0, b2=0.0, h1=1.0, h2=0.5, h3=0.5,
                    cg_forward=p.cg_forward_m)
    spr = _Springs(k1z=p.k1_N_m, c1z=p.c1_Ns_m, k2z=p.k2_N_m, c2z=p.c2_Ns_m)
    asm = Assembly(dimension)
    _bogie_car(asm, geo, spr,
               body=(p.body_mass_kg, (0.0, p.body_pitch_inertia_kgm2, 0.0), ("z", "pitch")),
               bogie=(p.bogie_mass_kg, (0.0, p.bogie_pitch_inertia_kgm2, 0.0), ("z", "pitch")),
               wheelset=(p.wheelset_mass_kg, 0.0), sides=(0.0,))
    return asm.assemble(name=name, length=geo.length, front_x=geo.front_x, template="car2d")


# ----------------------------------------------------------------------------------------------
# 3D cars
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Geometry:
    l: float  # half bogie-centre distance [m]
    a: float  # half wheelbase [m]
    front_overhang: float
    rear_overhang: float
    b0: float
    b1: float
    b2: float
    h1: float
    h2: float
    h3: float
    cg_forward: float = 0.0

    @property
    def length(self) -> float:
        return 2.0 * self.l + self.front_overhang + self.rear_overhang

    @property
    def front_x(self) -> float:
        return self.l + self.front_overhang


@dataclass(frozen=True)
class _Springs:
    k1z: float = 0.0
    c1z: float = 0.0
    k1y: float = 0.0
    c1y: float = 0.0
    k2z: float = 0.0
    c2z: float = 0.0
    k2y: float = 0.0
    c2y: float = 0.0
    k1x: float = 0.0
    c1x: float = 0.0


_DOF5 = ("y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True, kw_only=True)
class _Running:
    """Bogies, wheelsets, suspensions, lever arms and wheel-rail contact: the running gear
    shared by the bogie-car and articulated templates (values per side)."""

    bogie_mass_kg: float = param(positive=True, doc="bogie mass M_t [kg]")
    bogie_inertia_kgm2: tuple[float, ...] = param(length=3, positive=True,
                                                  doc="bogie Ixx, Iyy, Izz [kg m^2]")
    wheelset_mass_kg: float = param(positive=True, doc="wheelset mass M_w [kg]")
    wheelset_roll_inertia_kgm2: float = param(positive=True, doc="wheelset roll I_wx [kg m^2]")
    k1z_N_m: float = param(positive=True, doc="primary vertical stiffness per axle-side [N/m]")
    c1z_Ns_m: float = param(0.0, doc="primary vertical damping per axle-side [N s/m]")
    k1y_N_m: float = param(positive=True, doc="primary lateral stiffness per axle-side [N/m]")
    c1y_Ns_m: float = param(0.0, doc="primary lateral damping per axle-side [N s/m]")
    k1x_N_m: float = param(0.0, doc="primary longitudinal stiffness per axle-side: the "
                                    "wheelset's yaw stiffness 2 k1x b1^2 on its bogie "
                                    "(wheelsets with DOFs) [N/m]")
    c1x_Ns_m: float = param(0.0, doc="primary longitudinal damping per axle-side [N s/m]")
    k2z_N_m: float = param(positive=True, doc="secondary vertical stiffness per body end and side [N/m]")
    c2z_Ns_m: float = param(0.0, doc="secondary vertical damping per bogie-side [N s/m]")
    k2y_N_m: float = param(positive=True, doc="secondary lateral stiffness per body end and side [N/m]")
    c2y_Ns_m: float = param(0.0, doc="secondary lateral damping per bogie-side [N s/m]")
    half_wheelbase_m: float = param(positive=True, doc="half wheelbase a [m]")
    b0_m: float = param(0.7175, positive=True, doc="half distance of the contact points [m]")
    b1_m: float = param(positive=True, doc="half lateral span of the primary suspension [m]")
    b2_m: float = param(positive=True, doc="half lateral span of the secondary suspension [m]")
    h1_m: float = param(signed=True, doc="body CG above the secondary suspension [m]")
    h2_m: float = param(signed=True, doc="secondary suspension above the bogie CG [m]")
    h3_m: float = param(signed=True, doc="bogie CG above the wheelset centre [m]")
    wheel_radius_m: float = param(0.46, positive=True, doc="wheel radius, for Hertz (car27) [m]")
    contact_kz_N_m: float = param(0.0, doc="vertical wheel-rail stiffness per wheel; "
                                            "0: linearised Hertz at the static load [N/m]")
    contact_ky_N_m: float = param(0.0, doc="lateral wheel-rail stiffness per wheel; 0: the "
                                            "gravitational stiffness Q0 conicity / b0 with "
                                            "creep contact, the vertical one with spring [N/m]")
    contact_c_Ns_m: float = param(0.0, doc="wheel-rail damping per wheel and direction [N s/m]")
    lateral_contact: str = param("creep", choices=("creep", "spring"),
                                 doc='"creep": linear lateral creep force f22 x slip velocity / V '
                                     '(a damper f22 / V) and gravitational stiffness; "spring": '
                                     "a lateral spring contact_ky_N_m (stiff: an upper bound)")
    creep_f22_N: float = param(0.0, doc="Kalker lateral creep coefficient per wheel; 0: from "
                                        "the Hertz contact at the static wheel load [N]")
    conicity: float = param(0.05, positive=True,
                            doc="equivalent conicity lambda of the wheel profile on its rail: "
                                "the rolling-radius difference 2 lambda y and the "
                                "gravitational stiffness (assumed typical 0.05) [-]")
    wheelset_yaw: bool = param(True, doc="wheelsets with DOFs also yaw when k1x_N_m > 0, "
                                         "with Kalker's longitudinal, lateral and spin "
                                         "creep: they can hunt (false: y, z, roll only)")
    wheelsets: str = param("", choices=("", "rail", "dofs"),
                           doc='"rail": wheelsets follow the rail (no DOFs); "dofs": wheelsets '
                               'y, z, roll on wheel-rail contacts; "": the template\'s own '
                               '(car15: rail; car27, articulated: dofs)')
    rail_head_radius_m: float = param(0.3, positive=True,
                                      doc="transverse radius of the rail head, for the contact "
                                          "patch of f22 (UIC 60: 0.3) [m]")
    contact_model: str = param("nonlinear", choices=("nonlinear", "linear"),
                               doc='wheelsets with DOFs: "nonlinear": one-sided Hertz '
                                   "(delta/G)^(3/2) with G of the contact ellipse, creep "
                                   "saturated at mu Q (Shen-Hedrick-Elkins) and flange contact "
                                   'past the clearance, solved within the step; "linear": the '
                                   "Hertz spring linearised at the static load and linear creep")
    friction_coefficient: float = param(0.36, positive=True,
                                        doc="wheel-rail friction coefficient mu of the creep "
                                            "saturation and the flange (EN 14363's 0.36 of "
                                            "Nadal's limit) [-]")
    flange_angle_deg: float = param(70.0, positive=True,
                                    doc="flange angle beta to the horizontal (EN 14363: 70) [deg]")
    flangeway_clearance_m: float = param(0.005, positive=True,
                                         doc="lateral play of a wheel before its flange touches "
                                             "the rail: (1435 - 1360 - 2 x 32.5) / 2 mm of a "
                                             "new S1002 wheelset in standard gauge [m]")
    flange_stiffness_N_m: float = param(1.5e7, doc="lateral stiffness of the flange contact "
                                                   "(the rail head on its fastenings); 0: no "
                                                   "flange [N/m]")

    def springs(self) -> _Springs:
        return _Springs(self.k1z_N_m, self.c1z_Ns_m, self.k1y_N_m, self.c1y_Ns_m,
                        self.k2z_N_m, self.c2z_Ns_m, self.k2y_N_m, self.c2y_Ns_m,
                        self.k1x_N_m, self.c1x_Ns_m)


@dataclass(frozen=True, kw_only=True)
class Car3D(_Running):
    """3D car: body and two bogies with 5 DOFs each; values per side (names of the Lagoscuro
    viaduct study, App. A)."""

    body_mass_kg: float = param(positive=True, doc="car body mass M_c [kg]")
    body_inertia_kgm2: tuple[float, ...] = param(length=3, positive=True,
                                                 doc="body Ixx, Iyy, Izz [kg m^2]")
    half_bogie_distance_m: float = param(positive=True, doc="half bogie-centre distance l [m]")
    front_overhang_m: float = param(0.0, doc="body front beyond the front bogie centre [m]")
    rear_overhang_m: float = param(0.0, doc="body rear beyond the rear bogie centre [m]")

    def geometry(self) -> _Geometry:
        return _Geometry(self.half_bogie_distance_m, self.half_wheelbase_m,
                         self.front_overhang_m, self.rear_overhang_m, self.b0_m, self.b1_m,
                         self.b2_m, self.h1_m, self.h2_m, self.h3_m)


def _bogie_car(asm: Assembly, geo: _Geometry, spr: _Springs, *, body, bogie, wheelset,
               sides=None, wheelset_dofs=False, contact=None, prefix: str = "",
               x0: float = 0.0) -> None:
    """Body on two bogies on two wheelsets each, centred at x0.

    ``body``/``bogie`` = (mass, (Ixx, Iyy, Izz), dofs); ``wheelset`` = (mass, roll inertia).
    ``sides`` are the lateral positions of spring pairs as fractions of b1/b2: (+1, -1) for a 3D
    car (values per side), (0,) for lumped 2D data.  ``contact`` (a :class:`_ContactLaw`)
    gives each wheel's contact constants when the wheelsets have DOFs.
    """
    sides = (1.0, -1.0) if sides is None else sides
    z_bogie = geo.h3
    z_sec = geo.h3 + geo.h2
    z_body = z_sec + geo.h1
    b = asm.add_body(f"{prefix}body", mass=body[0], inertia=body[1],
                     position=(x0 + geo.cg_forward, 0.0, z_body), dofs=body[2])
    for j, xb in enumerate((x0 + geo.l, x0 - geo.l)):
        bg = asm.add_body(f"{prefix}bogie{j + 1}", mass=bogie[0], inertia=bogie[1],
                          position=(xb, 0.0, z_bogie), dofs=bogie[2])
        for s in sides:
            at = (xb, s * geo.b2, z_sec)
            tag = {1.0: "left", -1.0: "right"}.get(s, "centre")
            asm.spring_damper(asm.point(b, at), asm.point(bg, at), "z", k=spr.k2z, c=spr.c2z,
                              name=f"secondary.{bg.name}.{tag}.z")
            asm.spring_damper(asm.point(b, at), asm.point(bg, at), "y", k=spr.k2y, c=spr.c2y,
                              name=f"secondary.{bg.name}.{tag}.y")
        for i, xw in enumerate((xb + geo.a, xb - geo.a)):
            wname = f"{prefix}ws{2 * j + i + 1}"
            ws = asm.add_wheelset(wname, x=xw, mass=wheelset[0], roll_inertia=wheelset[1],
                                  b0=geo.b0, follow_rail=not wheelset_dofs,
                                  dofs=_wheelset_dofs(contact))
            for s in sides:
                at = (xw, s * geo.b1, 0.0)
                tag = {1.0: "left", -1.0: "right"}.get(s, "centre")
                asm.spring_damper(asm.point(bg, at), asm.point(ws, at), "z", k=spr.k1z,
                                  c=spr.c1z, name=f"primary.{wname}.{tag}.z")
                asm.spring_damper(asm.point(bg, at), asm.point(ws, at), "y", k=spr.k1y,
                                  c=spr.c1y, name=f"primary.{wname}.{tag}.y")
                if wheelset_dofs:
                    _primary_x(asm, bg, ws, at, spr.k1x, spr.c1x, f"primary.{wname}.{tag}.x")
            if wheelset_dofs:
                _wheel_contacts(asm, ws, contact)


def _wheelset_dofs(contact) -> tuple[str, ...]:
    return ("y", "z", "roll", "yaw") if contact is not None and contact.yaw else ("y", "z", "roll")


def _primary_x(asm: Assembly, bogie, ws, at, k: float, c: float, name: str) -> None:
    """Longitudinal primary spring at (x_w, +-b1) and at the bogie's CG height: it holds the
    wheelset's yaw on the bogie (2 k b1^2 per wheelset) without stiffening the bogie's pitch,
    which a spring at axle level would do (the bogie has no x DOF to relieve it)."""
    at = (at[0], at[1], bogie.position[2])
    asm.spring_damper(asm.point(bogie, at), asm.point(ws, at), "x", k=k, c=c, name=name)


def _wheel_contacts(asm: Assembly, ws, contact) -> None:
    for side, s in (("left", 1.0), ("right", -1.0)):
        w = contact(ws.axle, side)
        at = (ws.position[0], s * ws.b0, 0.0)
        wheel = asm.point(ws, at)
        asm.contact(wheel, ws.axle, side, "z", k=w.kz, c=w.c, **w.vertical)
        asm.contact(wheel, ws.axle, side, "y", k=w.ky, c=w.c, one_sided=False,
                    creep=w.creep["f22"] if w.creep else 0.0, **w.lateral)
        if w.creep and "yaw" in ws.dofs:
            asm.rolling_creep(wheel, ws.axle, side, w.creep, conicity=contact.conicity,
                              rolling_radius=contact.rolling_radius)


def _wheel_loads(model: VehicleModel) -> dict[tuple[int, str], float]:
    """Static load per wheel [N] of a rail-following model (2D: half the axle load)."""
    loads = model.static_axle_loads()
    out = {}
    forces = model.static_rail_forces()
    for axle in range(model.n_axles):
        for side in ("left", "right"):
            if model.dimension == "2d":
                out[axle, side] = 0.5 * loads[axle]
            else:
                out[axle, side] = -forces[model.rail_index(axle, side, "z") - model.n_dofs]
    return out


@dataclass(frozen=True)
class _WheelContact:
    kz: float  # vertical (Hertz, linearised at Q0) [N/m]
    ky: float  # lateral: gravitational stiffness (creep) or a spring [N/m]
    c: float  # damping per direction [N s/m]
    creep: dict | None  # Kalker's f11, f22, f23, f33 at Q0; None for a lateral spring
    vertical: dict = field(default_factory=dict)  # nonlinear law of the vertical contact
    lateral: dict = field(default_factory=dict)  # and of the lateral one (Contact's fields)


@dataclass(frozen=True)
class _ContactLaw:
    """Per-wheel contact constants at the static wheel load Q0 of the rigid model.

    Vertical: Hertz linearised at Q0 (with ``contact_model = "nonlinear"`` the tangent at Q0 of
    the Hertz law the step solves, whose G comes with the contact ellipse).  Lateral, ``"creep"``: Kalker's linear creep of the Hertz
    ellipse at Q0 (with the wheelset yaw: longitudinal, lateral and spin; without: the lateral
    slip damper f22 / V only) plus the gravitational stiffness Q0 lambda / b0 of coned wheels
    (the restoring force of the contact angles; it keeps the car centred at low frequency);
    ``"spring"``: a lateral spring, by default as stiff as the vertical one.
    """

    p: object
    wheel: dict

    @property
    def yaw(self) -> bool:
        """Wheelsets yaw when asked and held: a wheelset free to yaw on its bogie (k1x = 0)
        is unstable at any speed (the free wheelset of Wickens 1965)."""
        p = self.p
        return bool(p.wheelset_yaw) and p.lateral_contact == "creep" and p.k1x_N_m > 0

    @property
    def conicity(self) -> float:
        return self.p.conicity

    @property
    def rolling_radius(self) -> float:
        return self.p.wheel_radius_m

    def __call__(self, axle: int, side: str) -> _WheelContact:
        p, q0 = self.p, self.wheel[axle, side]
        vertical, lateral = {}, {}
        if p.contact_model == "nonlinear":
            # Hertz: G of the contact ellipse at Q0 (or the G whose tangent at Q0 is the
            # given stiffness); the matrices keep the tangent at Q0, the step adds the rest
            load = max(q0, 1.0)
            if p.contact_kz_N_m:
                kz = p.contact_kz_N_m
                G = 1.5 * load ** (1.0 / 3.0) / kz
            else:
                G = _contact.hertz_ellipse(load, p.wheel_radius_m, p.rail_head_radius_m).G
                kz = 1.5 / G * load ** (1.0 / 3.0)
            vertical = {"hertz_G": G}
        else:
            kz = p.contact_kz_N_m or hertz_stiffness(q0, p.wheel_radius_m)
        if p.lateral_contact == "spring":
            return _WheelContact(kz, p.contact_ky_N_m or kz, p.contact_c_Ns_m, None, vertical)
        if p.contact_model == "nonlinear":
            lateral = {"friction": p.friction_coefficient,
                       "flange_k": p.flange_stiffness_N_m,
                       "flange_clearance": p.flangeway_clearance_m,
                       "flange_angle": math.radians(p.flange_angle_deg)}
        ky = p.contact_ky_N_m or q0 * p.conicity / p.b0_m
        f = wheel_creep_coefficients(q0, p.wheel_radius_m, p.rail_head_radius_m)
        if p.creep_f22_N:
            f["f22"] = p.creep_f22_N
        return _WheelContact(kz, ky, p.contact_c_Ns_m, f, vertical, lateral)


def _contact_law(p, rigid: VehicleModel) -> _ContactLaw:
    return _ContactLaw(p, _wheel_loads(rigid))


def _car3d(p: Car3D, dimension: str, name: str, wheelset_dofs: bool,
           contact=None) -> VehicleModel:
    asm = Assembly(dimension)
    geo = p.geometry()
    _bogie_car(asm, geo, p.springs(),
               body=(p.body_mass_kg, p.body_inertia_kgm2, _DOF5),
               bogie=(p.bogie_mass_kg, p.bogie_inertia_kgm2, _DOF5),
               wheelset=(p.wheelset_mass_kg, p.wheelset_roll_inertia_kgm2),
               wheelset_dofs=wheelset_dofs, contact=contact)
    return asm.assemble(name=name, length=geo.length, front_x=geo.front_x,
                        template="car27" if wheelset_dofs else "car15")


@register_template("car15", Car3D)
def _car15(p: Car3D, dimension: str, name: str) -> VehicleModel:
    """15-DOF 3D car: body and 2 bogies x (y, z, roll, pitch, yaw); wheelsets follow the rail
    (``wheelsets = "dofs"`` makes it a car27)."""
    rigid = _car3d(p, dimension, name, wheelset_dofs=False)
    if p.wheelsets != "dofs":
        return rigid
    return _car3d(p, dimension, name, wheelset_dofs=True, contact=_contact_law(p, rigid))


@register_template("car27", Car3D)
def _car27(p: Car3D, dimension: str, name: str) -> VehicleModel:
    """27-DOF 3D car: car15 + 4 wheelsets (y, z, roll) on wheel-rail contacts
    (``wheelsets = "rail"`` makes it a car15)."""
    return _car15(replace(p, wheelsets=p.wheelsets or "dofs"), dimension, name)


# ----------------------------------------------------------------------------------------------
# articulated group (Dinh et al., KTX)
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Articulated(_Running):
    """N car bodies on N+1 bogies (Jacobs bogies shared by neighbours), as Dinh et al. lay out
    the KTX."""

    n_bodies: int = param(positive=True, doc="number N of car bodies in the group")
    body_mass_kg: float = param(positive=True, doc="mass of an inner body [kg]")
    body_inertia_kgm2: tuple[float, ...] = param(length=3, positive=True,
                                                 doc="inner body Ixx, Iyy, Izz [kg m^2]")
    end_body_mass_kg: float = param(0.0, doc="mass of the two end (transition) bodies; "
                                             "0: as inner [kg]")
    end_body_inertia_kgm2: tuple[float, ...] = param([], doc="end body Ixx, Iyy, Izz; "
                                                             "empty: as inner [kg m^2]")
    bogie_spacing_m: float = param(positive=True, doc="bogie-centre distance of each body [m]")
    end_overhang_m: float = param(0.0, doc="outer end of an end body beyond its bogie [m]")
    end_body_cg_to_outer_bogie_m: float = param(0.0, doc="end body CG behind its outer bogie;"
                                                         " 0: half the spacing [m]")
    k_TV_N_m: float = param(0.0, doc="vertical inter-car link stiffness per articulation [N/m]")
    c_TV_Ns_m: float = param(0.0, doc="vertical inter-car link damping [N s/m]")
    k_TH_N_m: float = param(0.0, doc="lateral inter-car link stiffness per articulation [N/m]")
    c_TH_Ns_m: float = param(0.0, doc="lateral inter-car link damping [N s/m]")


def _articulated_asm(p: Articulated, dimension: str, wheelset_dofs: bool, contact=None):
    asm = Assembly(dimension)
    N = p.n_bodies
    s = p.bogie_spacing_m
    z_bogie, z_sec = p.h3_m, p.h3_m + p.h2_m
    z_body = z_sec + p.h1_m
    x_bogie = [-p.end_overhang_m - i * s for i in range(N + 1)]
    end_mass = p.end_body_mass_kg or p.body_mass_kg
    end_inertia = p.end_body_inertia_kgm2 or p.body_inertia_kgm2
    cg_end = p.end_body_cg_to_outer_bogie_m or 0.5 * s
    ws_count = 0
    bogies = []
    for i, xb in enumerate(x_bogie):
        # Dinh et al. eq 2 order: wheelsets, bogie, body of each articulated element
        wss = []
        for xw in (xb + p.half_wheelbase_m, xb - p.half_wheelbase_m):
            ws_count += 1
            wss.append(asm.add_wheelset(f"ws{ws_count}", x=xw, mass=p.wheelset_mass_kg,
                                        roll_inertia=p.wheelset_roll_inertia_kgm2, b0=p.b0_m,
                                        follow_rail=not wheelset_dofs,
                                        dofs=_wheelset_dofs(contact)))
        bg = asm.add_body(f"bogie{i + 1}", mass=p.bogie_mass_kg, inertia=p.bogie_inertia_kgm2,
                          position=(xb, 0.0, z_bogie), dofs=_DOF5)
        bogies.append(bg)
        for ws in wss:
            for side, sgn in (("left", 1.0), ("right", -1.0)):
                at = (ws.position[0], sgn * p.b1_m, 0.0)
                asm.spring_damper(asm.point(bg, at), asm.point(ws, at), "z", k=p.k1z_N_m,
                                  c=p.c1z_Ns_m, name=f"primary.{ws.name}.{side}.z")
                asm.spring_damper(asm.point(bg, at), asm.point(ws, at), "y", k=p.k1y_N_m,
                                  c=p.c1y_Ns_m, name=f"primary.{ws.name}.{side}.y")
                if wheelset_dofs:
                    _primary_x(asm, bg, ws, at, p.k1x_N_m, p.c1x_Ns_m,
                               f"primary.{ws.name}.{side}.x")
            if wheelset_dofs:
                _wheel_contacts(asm, ws, contact)
        if i < N:
            if i == 0:
                mass, inertia, xc = end_mass, end_inertia, xb - cg_end
            elif i == N - 1:
                mass, inertia, xc = end_mass, end_inertia, x_bogie[N] + cg_end
            else:
                mass, inertia, xc = p.body_mass_kg, p.body_inertia_kgm2, xb - 0.5 * s
            asm.add_body(f"body{i + 1}", mass=mass, inertia=inertia,
                         position=(xc, 0.0, z_body), dofs=_DOF5)
    for i in range(N):
        b = asm.bodies[f"body{i + 1}"]
        for bg in (bogies[i], bogies[i + 1]):
            for side, sgn in (("left", 1.0), ("right", -1.0)):
                at = (bg.position[0], sgn * p.b2_m, z_sec)
                asm.spring_damper(asm.point(b, at), asm.point(bg, at), "z", k=p.k2z_N_m,
                                  c=p.c2z_Ns_m, name=f"secondary.{b.name}.{bg.name}.{side}.z")
                asm.spring_damper(asm.point(b, at), asm.point(bg, at), "y", k=p.k2y_N_m,
                                  c=p.c2y_Ns_m, name=f"secondary.{b.name}.{bg.name}.{side}.y")
    for i in range(N - 1):  # inter-car links at the articulation, at body CG height (assumed)
        front, rear = asm.bodies[f"body{i + 1}"], asm.bodies[f"body{i + 2}"]
        at = (x_bogie[i + 1], 0.0, z_body)
        if p.k_TV_N_m or p.c_TV_Ns_m:
            asm.spring_damper(asm.point(front, at), asm.point(rear, at), "z", k=p.k_TV_N_m,
                              c=p.c_TV_Ns_m, name=f"link{i + 1}.z")
        if p.k_TH_N_m or p.c_TH_Ns_m:
            asm.spring_damper(asm.point(front, at), asm.point(rear, at), "y", k=p.k_TH_N_m,
                              c=p.c_TH_Ns_m, name=f"link{i + 1}.y")
    length = 2.0 * p.end_overhang_m + N * s
    return asm, length


@register_template("articulated", Articulated)
def _articulated(p: Articulated, dimension: str, name: str) -> VehicleModel:
    """Articulated group: N bodies on N+1 shared bogies, inter-car links (16N+11 DOFs)."""
    if p.end_body_inertia_kgm2 and len(p.end_body_inertia_kgm2) != 3:
        raise ValueError(f"{name}: end_body_inertia_kgm2 needs 3 values (Ixx, Iyy, Izz)")
    asm, length = _articulated_asm(p, dimension, wheelset_dofs=False)
    rigid = asm.assemble(name=name, length=length, front_x=0.0, template="articulated")
    if p.wheelsets == "rail":
        return rigid
    asm, length = _articulated_asm(p, dimension, True, contact=_contact_law(p, rigid))
    return asm.assemble(name=name, length=length, front_x=0.0, template="articulated")


def with_parameters(params, **changes):
    """A copy of a parameter dataclass with some fields changed (``dataclasses.replace``)."""
    return replace(params, **changes)


def total_weight(model: VehicleModel) -> float:
    """Weight of a model from its bodies [N] (g times the sum of masses)."""
    return G * float(np.sum([b.mass for b in model.bodies]))
