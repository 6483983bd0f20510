"""Round trips: built-in frame modes -> VTU / UFF / NPZ / CSV / other meshio formats -> ModalBridge.

Reference: the frame's own ModeLine (Hermite shapes from the nodal DOFs, vbi3d.bridge.frame).
Tolerances:

* VTU, NPZ, CSV (17 digits) with rotations: the same Hermite polynomials from the same nodal
  values, so shapes agree to 1e-12 of each mode's largest value, frequencies exactly;
* UFF writes E13.5 (6 significant digits): frequencies within 5e-6 relative, shapes within 5e-5
  of each mode's largest value (rounding of values and rotations, amplified a little in slopes).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from vbi3d.bridge.frame import FrameBridge
from vbi3d.bridge.modal import ModalBridge
from vbi3d.bridge.section import Section
from vbi3d.io import (
    LineNodes,
    MassCheck,
    ModeSet,
    line_modal_mass,
    modal_bridge_from_modes,
    read_modes,
    sample_line,
    select_nodes,
    write_modes,
    write_vtu,
)

SECTION = Section(E=3.5e10, G=1.5e10, A=8.0, Iy=8.0, Iz=30.0, J=10.0, mass=2.0e4, polar_mass=3.0e5)
X = np.linspace(-1.0, 46.0, 1881)  # beyond both ends: shapes are zero off the deck


@functools.cache
def frame_and_modes():
    frame = FrameBridge.from_spans([20.0, 25.0], SECTION, elements_per_span=10)
    return frame, ModalBridge.from_frame(frame, n_modes=10)


def rel_error(ref, got, quantities=("z", "y", "rx", "dz", "dy", "drx")):
    """Largest error of each quantity relative to the largest value of that mode (any quantity
    of that mode, so a quantity a mode hardly has is not divided by ~0)."""
    worst = 0.0
    for q in quantities:
        a, b = getattr(ref, q), getattr(got, q)
        scale = np.maximum(np.abs(a).max(axis=1), 1e-300)[:, None]
        worst = max(worst, float(np.max(np.abs(a - b) / scale)))
    return worst


def all_nodes(modes: ModeSet) -> LineNodes:
    return LineNodes(nodes=tuple(int(i) for i in modes.node_ids))


@pytest.mark.parametrize(
    ("ext", "f_rtol", "shape_tol"),
    [("vtu", 1e-15, 1e-12), ("npz", 0.0, 1e-12), ("csv", 1e-15, 1e-12), ("uff", 5e-6, 5e-5)],
)
@pytest.mark.parametrize(("e", "h"), [(0.0, 0.0), (2.5, 0.9), (-1.7, 0.4)])
def test_round_trip(tmp_path, ext, f_rtol, shape_tol, e, h):
    frame, built = frame_and_modes()
    path = write_modes(tmp_path / f"modes.{ext}", frame, built)
    modes = read_modes(path)
    assert modes.has_rotations
    np.testing.assert_allclose(modes.frequencies, built.frequencies, rtol=f_rtol, atol=0)
    bridge = modal_bridge_from_modes(modes, {"T1": all_nodes(modes)}, damping=0.02)
    assert bridge.x_range == pytest.approx(built.x_range)
    np.testing.assert_array_equal(bridge.damping, 0.02)
    ref = built.track(e, h).shapes(X)
    got = bridge.track(e, h, line="T1").shapes(X)
    assert rel_error(ref, got) < shape_tol


def test_joint_keeps_both_nodes_and_slope_jump(tmp_path):
    """Simply supported spans in series: two nodes at x = 20 m; the line splits there."""
    frame, built = frame_and_modes()
    modes = read_modes(write_vtu(tmp_path / "m.vtu", frame, built))
    line = sample_line(modes, all_nodes(modes))
    assert len(line.x0) == len(frame.elements) == 20
    assert np.count_nonzero(np.isclose(line.x0, 20.0)) == 1  # right span starts at 20
    assert np.count_nonzero(np.isclose(line.x0 + line.length, 20.0)) == 1  # left span ends
    # Slope just left and right of the joint differ for a mode of the first span.
    s = line.evaluate([20.0 - 1e-9, 20.0 + 1e-9], "z", 1)
    assert np.any(np.abs(s[:, 0] - s[:, 1]) > 1e-3 * np.abs(s).max())


def test_polyline_and_node_order_from_line_elements(tmp_path):
    """Polyline selection; at the joint the mesh's line elements decide the order even when the
    node numbers run the other way."""
    frame, built = frame_and_modes()
    modes = read_modes(write_vtu(tmp_path / "m.vtu", frame, built))
    # Renumber so that the first node of span 2 (index 11) has a lower id than the last of span 1.
    ids = modes.node_ids.copy()
    ids[10], ids[11] = ids[11], ids[10]
    swapped = ModeSet(
        ids, modes.coordinates, modes.shapes, modes.frequencies, edges=modes.edges, source="swapped"
    )
    spec = LineNodes(polyline=((-1.0, 0.0, 0.0), (50.0, 0.0, 0.0)), tolerance=1e-3)
    idx = select_nodes(swapped, spec)
    np.testing.assert_array_equal(idx, np.arange(22))
    bridge = modal_bridge_from_modes(swapped, {"T1": spec})
    assert rel_error(built.track(1.0, 0.5).shapes(X), bridge.track(1.0, 0.5).shapes(X)) < 1e-12


def test_polyline_nearest_nodes_only(tmp_path):
    """A polyline through nodes of one line of a two-line mesh takes only that line."""
    frame, built = frame_and_modes()
    m = read_modes(write_vtu(tmp_path / "m.vtu", frame, built))
    other = m.coordinates + [0.0, 0.3, 0.0]
    two = ModeSet(
        np.concatenate([m.node_ids, m.node_ids + 100]),
        np.vstack([m.coordinates, other]),
        np.concatenate([m.shapes, m.shapes]),
        m.frequencies,
        source="two",
    )
    idx = select_nodes(two, LineNodes(polyline=((0, 0.05, 0), (45, 0.05, 0)), tolerance=0.2))
    assert set(two.node_ids[idx]) == set(m.node_ids)


def test_mass_check_exact_for_frame_modes(tmp_path):
    """For consistent-mass Euler-Bernoulli elements phi^T M phi is exactly int m(ux^2 + uy^2 +
    uz^2) + I_p rx^2 dx of the element fields, so the check gives 1 to rounding."""
    frame, built = frame_and_modes()
    modes = read_modes(write_vtu(tmp_path / "m.vtu", frame, built))
    line = sample_line(modes, all_nodes(modes), with_ux=True)
    total = line_modal_mass(line, SECTION.mass, SECTION.polar_mass)["total"]
    np.testing.assert_allclose(total, 1.0, rtol=1e-10)
    check = MassCheck(SECTION.mass, SECTION.polar_mass, line="T1", tolerance=1e-6)
    bridge = modal_bridge_from_modes(modes, {"T1": all_nodes(modes)}, mass_check=check)
    assert bridge.types == built.types  # energy shares along the line = the frame's


def test_modal_masses_scale_to_unit(tmp_path):
    """Shapes written with modal mass m_j (phi * sqrt(m_j)) are scaled back by 1/sqrt(m_j)."""
    frame, built = frame_and_modes()
    modes = read_modes(write_vtu(tmp_path / "m.vtu", frame, built))
    mj = np.linspace(2.0, 50.0, modes.n_modes)
    heavy = ModeSet(
        modes.node_ids,
        modes.coordinates,
        modes.shapes * np.sqrt(mj),
        modes.frequencies,
        mj,
        source="heavy",
    )
    bridge = modal_bridge_from_modes(heavy, {"T1": all_nodes(heavy)})
    assert rel_error(built.track().shapes(X), bridge.track().shapes(X)) < 1e-12


@pytest.mark.parametrize("ext", ["vtk", "xdmf", "msh"])
def test_other_meshio_formats(tmp_path, ext):
    """Point data survive VTK legacy, XDMF and Gmsh; meshio drops field data there, so the
    frequencies come from the scenario side (here: with_values)."""
    meshio = pytest.importorskip("meshio")
    if ext == "xdmf":
        pytest.importorskip("h5py")
    frame, built = frame_and_modes()
    mesh = meshio.read(write_vtu(tmp_path / "m.vtu", frame, built))
    path = tmp_path / f"m.{ext}"
    meshio.write(path, mesh, file_format="gmsh" if ext == "msh" else None)
    modes = read_modes(path)
    assert modes.frequencies is None
    modes = modes.with_values(frequencies=built.frequencies)
    bridge = modal_bridge_from_modes(modes, {"T1": all_nodes(modes)})
    assert rel_error(built.track(2.0, 1.0).shapes(X), bridge.track(2.0, 1.0).shapes(X)) < 1e-10


def test_line_vtu_of_imported_modes_holds_the_shapes_the_engine_uses(tmp_path):
    """``vbi3d modes`` on an imported bridge (Lagoscuro, 4 CSV modes) writes the shapes along
    its line as VTU: at every written point they are the ModeLine's z, y, rx (to the 1e-12 of
    float round-trip through ASCII VTU), with the frequencies as field data."""
    import meshio

    from vbi3d.cli import main
    from vbi3d.scenario import Scenario

    scenario = Path(__file__).resolve().parents[1] / "examples" / "lagoscuro" / "lagoscuro.toml"
    assert main(["modes", str(scenario), "-o", str(tmp_path)]) == 0
    mesh = meshio.read(tmp_path / "modes.vtu")
    bridge = Scenario.from_file(scenario).bridge
    assert bridge.frame is None  # imported
    np.testing.assert_allclose(mesh.field_data["frequencies_hz"], bridge.frequencies)
    line = next(iter(bridge.lines.values()))
    x = mesh.points[:, 0]
    assert x.min() == pytest.approx(line.x_start) and x.max() == pytest.approx(line.x_end)
    for k in range(bridge.n_modes):
        u, rot = mesh.point_data[f"mode_{k + 1}"], mesh.point_data[f"mode_{k + 1}_rotation"]
        scale = max(np.abs(line.evaluate(x, q)[k]).max() for q in ("z", "y", "rx"))
        np.testing.assert_allclose(u[:, 2], line.evaluate(x, "z")[k], atol=1e-12 * scale)
        np.testing.assert_allclose(u[:, 1], line.evaluate(x, "y")[k], atol=1e-12 * scale)
        np.testing.assert_allclose(rot[:, 0], line.evaluate(x, "rx")[k], atol=1e-12 * scale)
