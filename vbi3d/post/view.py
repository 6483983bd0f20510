"""A 3D scene of a result: the deformed deck (amplified) and the train, as glTF binary (.glb).

:func:`scene` builds a ``trimesh.Scene`` at one instant (by default the step of the largest
downward deflection of any output section):

* ``deck``: a box swept along the deck axis through the deformed shape: at each station x the
  rectangular cross-section (width from the tracks' eccentricities, depth ``deck_depth``) is
  displaced by ``scale`` × (u_y, u_z) and rotated by ``scale`` × r_x, where u = Σ q_n φ_n(x)
  from the modal coordinates of the result and the mode shapes of the bridge rebuilt from the
  scenario the result stores;
* ``car <unit>``: one box per vehicle unit, spanning its wheels (``contact/x``) plus an
  overhang, on its track (lateral offset e), standing on the deformed rail.  The vehicles are
  not amplified.

The scene is in metres, z up (glTF viewers show +y up: the scene is rotated on export so that
the deck lies flat in any viewer).

>>> write_scene(vbi3d.load("results.h5"), "scene.glb", scale=1000.0)   # doctest: +SKIP
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

__all__ = ["peak_step", "scene", "write_scene"]

DECK_COLOR = (170, 170, 175, 255)
CAR_COLORS = ((200, 40, 40, 255), (40, 90, 200, 255), (230, 160, 20, 255), (60, 150, 60, 255))


def _trimesh():
    try:
        import trimesh
    except ImportError as exc:  # pragma: no cover - trimesh is a dependency
        raise ImportError("vbi3d view needs trimesh: pip install trimesh") from exc
    return trimesh


def peak_step(result) -> int:
    """The step of the largest downward deflection of any output section (0 if none)."""
    best, step = -np.inf, 0
    for s in result.sections.values():
        uz = np.asarray(s["uz"])
        if uz.size and -uz.min() > best:
            best, step = -uz.min(), int(np.argmin(uz))
    return step


def _step_at(result, time: float | None) -> int:
    if time is None:
        return peak_step(result)
    t = result.time
    if not (t[0] - 1e-12 <= time <= t[-1] + 1e-12):
        from vbi3d.config import InputError

        raise InputError("--time", "", f"t = {time} s is outside the run ({t[0]:g} to "
                                       f"{t[-1]:g} s)")
    return int(np.argmin(np.abs(t - time)))


def _box_sweep(x, y_off, z_off, rx, width, depth):
    """Vertices and faces of a box swept along x through offsets and rotations per station."""
    hw = 0.5 * width
    # cross-section corners (y, z) relative to the deck top at the axis, counter-clockwise
    corners = np.array([[-hw, 0.0], [hw, 0.0], [hw, -depth], [-hw, -depth]])
    c, s = np.cos(rx), np.sin(rx)
    verts = []
    for i in range(x.size):
        y = corners[:, 0] * c[i] - corners[:, 1] * s[i] + y_off[i]
        z = corners[:, 0] * s[i] + corners[:, 1] * c[i] + z_off[i]
        verts.append(np.column_stack([np.full(4, x[i]), y, z]))
    v = np.concatenate(verts)
    faces = []
    for i in range(x.size - 1):
        a, b = 4 * i, 4 * (i + 1)
        for k in range(4):
            k1 = (k + 1) % 4
            faces += [[a + k, b + k, b + k1], [a + k, b + k1, a + k1]]
    last = 4 * (x.size - 1)
    faces += [[0, 2, 1], [0, 3, 2], [last, last + 1, last + 2], [last, last + 2, last + 3]]
    return v, np.array(faces)


def _unit_of(wheel: str) -> str:
    """``train1/car03/axle2.left.z`` -> ``train1/car03``."""
    m = re.match(r"(.*)[./]axle\d+(\.|$)", wheel)
    return m.group(1) if m else wheel


def scene(result, *, scale: float = 1000.0, time: float | None = None, stations: int = 201,
          deck_depth: float = 1.5, car_width: float = 3.0, car_height: float = 3.5,
          overhang: float = 2.5):
    """The ``trimesh.Scene`` of the result at ``time`` [s] (default: the peak deflection).

    Parameters
    ----------
    scale : float
        Amplification of the deck displacements and twist [-].
    stations : int
        Cross-sections along the deck.
    deck_depth, car_width, car_height, overhang : float
        Drawing sizes [m] (the result does not carry them).

    Returns
    -------
    (trimesh.Scene, dict)
        The scene, and ``{"step", "time_s", "cars", "scale"}``.
    """
    if "q" not in ((result.data.get("bridge") or {}).get("modal") or {}):
        from vbi3d.config import InputError

        raise InputError(getattr(result, "source", ""), "bridge/modal/q",
                         "missing: the 3D view draws the deck from the run's modal coordinates, "
                         "which this results file does not hold")
    trimesh = _trimesh()
    from vbi3d.post.plots import bridge_of
    from vbi3d.solve.system import path_safe

    sc = bridge_of(result)
    bridge = sc.bridge
    k = _step_at(result, time)
    q = np.asarray(result["bridge/modal/q"])[k]

    axis = bridge.track()
    x0, x1 = bridge.x_range
    x = np.linspace(x0, x1, stations)
    s = axis.shapes(x)
    uz, uy, rx = q @ s.z, q @ s.y, q @ s.rx
    ecc = [abs(t.line.eccentricity) for t in sc.tracks]
    width = 2.0 * max(ecc, default=0.0) + car_width + 1.0
    v, f = _box_sweep(x, scale * uy, scale * uz, scale * rx, width, deck_depth)
    out = trimesh.Scene()
    deck = trimesh.Trimesh(vertices=v, faces=f, process=False)
    deck.visual.face_colors = DECK_COLOR
    out.add_geometry(deck, node_name="deck", geom_name="deck")

    c = result.data.get("contact", {})
    names = [str(n) for n in c.get("wheel_names", [])]
    xw = np.asarray(c.get("x", np.zeros((0, 0))))
    track_of = {path_safe(r.name): r.track for r in sc.runs}  # by the wheels' train ids
    tracks = {t.name: t.line for t in sc.tracks}
    units: dict = {}
    for i, n in enumerate(names):
        units.setdefault(_unit_of(n), []).append(i)
    cars = []
    for j, (unit, idx) in enumerate(units.items()):
        xs = xw[k, idx]
        lo, hi = float(xs.min()) - overhang, float(xs.max()) + overhang
        run = unit.split("/", 1)[0]
        line = tracks.get(track_of.get(run, ""), axis)
        xm = np.clip(0.5 * (lo + hi), x0, x1)
        d = line.displacement(q, [xm]) if x0 <= 0.5 * (lo + hi) <= x1 else \
            {"z": np.zeros(1), "y": np.zeros(1), "rx": np.zeros(1)}
        e = line.eccentricity
        z_rail = scale * float(d["z"][0]) + 0.3
        box = trimesh.creation.box(extents=(hi - lo, car_width, car_height))
        box.apply_translation((0.5 * (lo + hi), e + scale * float(d["y"][0]),
                               z_rail + 0.5 * car_height + 0.5))
        box.visual.face_colors = CAR_COLORS[j % len(CAR_COLORS)]
        name = f"car {unit}"
        out.add_geometry(box, node_name=name, geom_name=name)
        cars.append(unit)
    info = {"step": k, "time_s": float(result.time[k]), "cars": cars, "scale": scale}
    return out, info


def write_scene(result, path: str | Path, **kwargs) -> tuple[Path, dict]:
    """Write :func:`scene` as glTF binary (``.glb``); returns the path and the scene's info.

    The scene is turned from z up (vbi3d) to y up (glTF) and its metadata
    (``extras``) record the time, the scale and the scenario source.
    """
    trimesh = _trimesh()
    sc, info = scene(result, **kwargs)
    # glTF is y up: rotate -90 degrees about x (z up -> y up)
    sc.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, (1, 0, 0)))
    sc.metadata.update({"vbi3d_time_s": info["time_s"], "vbi3d_scale": info["scale"],
                        "scenario_source": str(result.attrs.get("scenario_source", ""))})
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = sc.export(file_type="glb")
    path.write_bytes(data)
    return path, info
