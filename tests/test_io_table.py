"""The scenario's ``[bridge.modes]`` table and the errors a user sees.

Each error test checks that the message names the scenario file, the key and what was expected
(vbi3d.config.InputError), and for file problems the mode file too.
"""

from __future__ import annotations

import functools
import textwrap

import numpy as np
import pytest

from vbi3d.bridge.frame import FrameBridge
from vbi3d.bridge.modal import ModalBridge
from vbi3d.bridge.section import Section
from vbi3d.config import InputError, Table, load_toml
from vbi3d.io import modal_bridge_from_table, read_modes, write_csv, write_npz, write_uff, write_vtu
from vbi3d.io.table import write_npz_modes

SECTION = Section(E=3.5e10, G=1.5e10, A=8.0, Iy=8.0, Iz=30.0, J=10.0, mass=2.0e4, polar_mass=3.0e5)
X = np.linspace(0.0, 45.0, 901)
ALL = "[" + ", ".join(str(i) for i in range(1, 23)) + "]"


@functools.cache
def frame_and_modes():
    frame = FrameBridge.from_spans([20.0, 25.0], SECTION, elements_per_span=10)
    return frame, ModalBridge.from_frame(frame, n_modes=10)


def scenario(tmp_path, body: str, **kw) -> Table:
    path = tmp_path / "scenario.toml"
    path.write_text(textwrap.dedent(body))
    data = load_toml(path)
    return Table(data["bridge"]["modes"], source=str(path), path="bridge.modes")


def build(tmp_path, body, **kw):
    return modal_bridge_from_table(scenario(tmp_path, body), **kw)


def max_rel(ref, got, q="z"):
    a, b = getattr(ref, q), getattr(got, q)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(a).max(axis=1), 1e-300)[:, None]))


def test_full_table_uff(tmp_path):
    frame, built = frame_and_modes()
    write_uff(tmp_path / "deck.unv", frame, built)
    bridge = build(
        tmp_path,
        f"""
        [bridge.modes]
        file = "deck.unv"
        modes = [1, 2, 3, 5]
        [bridge.modes.tracks.T1]
        nodes = {ALL}
        [bridge.modes.tracks.T2]
        polyline_m = [[0.0, 0.0, 0.0], [45.0, 0.0, 0.0]]
        tolerance_m = 0.001
        [bridge.modes.axis]
        nodes = {ALL}
        [bridge.modes.mass_check]
        mass_kg_per_m = 2.0e4
        polar_mass_kgm2_per_m = 3.0e5
        tolerance = 1e-4
        """,
        damping=0.015,
    )
    assert set(bridge.lines) == {"T1", "T2", "axis"}
    np.testing.assert_allclose(bridge.frequencies, built.frequencies[[0, 1, 2, 4]], rtol=5e-6)
    np.testing.assert_array_equal(bridge.damping, 0.015)
    assert bridge.types == tuple(built.types[i] for i in (0, 1, 2, 4))
    ref = built.select([0, 1, 2, 4]).track(2.0, 0.8).shapes(X)
    for name in ("T1", "T2"):
        assert max_rel(ref, bridge.track(2.0, 0.8, line=name).shapes(X)) < 5e-5


def test_overrides_selection_and_scale(tmp_path):
    """frequencies_hz and modal_masses_kg from the table; length_scale (file in mm); axes of a
    file with y up; max_frequency_hz; node_set from an NPZ."""
    frame, built = frame_and_modes()
    n = len(frame.x)
    phi = built.nodal_shapes.reshape(n, 6, -1)
    mj = np.linspace(1.0, 4.0, 10)
    # File axes: X along the deck, Y up, Z = -lateral (vbi3d y = -Z_file, z = Y_file).
    R = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=float)  # file = R @ vbi3d
    xyz = np.column_stack([frame.x, np.zeros(n), np.zeros(n)]) @ R.T * 1000.0
    trans = np.einsum("ab,nbm->nam", R, phi[:, :3]) * 1000.0 * np.sqrt(mj)
    rot = np.einsum("ab,nbm->nam", R, phi[:, 3:]) * np.sqrt(mj)
    write_npz_modes(
        tmp_path / "m.npz",
        np.arange(1, n + 1) * 10,
        xyz,
        np.concatenate([trans, rot], axis=1),
        node_sets={"rail": np.arange(1, n + 1) * 10},
    )
    freqs = ", ".join(repr(float(f)) for f in built.frequencies)
    masses = ", ".join(repr(float(m)) for m in mj)
    bridge = build(
        tmp_path,
        f"""
        [bridge.modes]
        file = "m.npz"
        length_scale = 0.001
        axes = ["x", "-z", "y"]
        frequencies_hz = [{freqs}]
        modal_masses_kg = [{masses}]
        max_frequency_hz = 20.0
        [bridge.modes.tracks.left]
        node_set = "rail"
        """,
    )
    keep = built.frequencies <= 20.0
    assert bridge.n_modes == np.count_nonzero(keep) == 5
    ref = built.select(np.flatnonzero(keep)).track(1.5, 0.5).shapes(X)
    got = bridge.track(1.5, 0.5).shapes(X)
    for q in ("z", "y", "rx", "dz", "dy"):
        assert max_rel(ref, got, q) < 1e-12


def test_selected_frequencies(tmp_path):
    """frequencies_hz may also list only the selected modes."""
    frame, built = frame_and_modes()
    write_csv(tmp_path / "m.csv", frame, built)
    (tmp_path / "m.csv").write_text(
        "\n".join(
            line
            for line in (tmp_path / "m.csv").read_text().splitlines()
            if not line.startswith("#")
        )
    )
    b = build(
        tmp_path,
        f"""
        [bridge.modes]
        file = "m.csv"
        modes = [2, 4]
        frequencies_hz = [14.2, 17.75]
        [bridge.modes.tracks.T]
        nodes = {ALL}
        """,
    )
    np.testing.assert_array_equal(b.frequencies, [14.2, 17.75])


# -- errors -------------------------------------------------------------------------------------
def expect_error(tmp_path, body, *fragments):
    with pytest.raises(InputError) as info:
        build(tmp_path, body)
    msg = str(info.value)
    assert "scenario.toml" in msg
    for f in fragments:
        assert f in msg, msg
    return msg


@pytest.fixture
def vtk_without_frequencies(tmp_path):
    meshio = pytest.importorskip("meshio")
    frame, built = frame_and_modes()
    mesh = meshio.read(write_vtu(tmp_path / "m.vtu", frame, built))
    meshio.write(tmp_path / "m.vtk", mesh)
    return tmp_path / "m.vtk"


def test_error_missing_frequencies(tmp_path, vtk_without_frequencies):
    expect_error(
        tmp_path,
        f"""
        [bridge.modes]
        file = "m.vtk"
        [bridge.modes.tracks.T]
        nodes = {ALL}
        """,
        "[bridge.modes]",
        '"frequencies_hz"',
        "m.vtk",
        "holds no frequencies",
    )


def test_error_wrong_number_of_frequencies(tmp_path, vtk_without_frequencies):
    expect_error(
        tmp_path,
        f"""
        [bridge.modes]
        file = "m.vtk"
        frequencies_hz = [1.0, 2.0]
        [bridge.modes.tracks.T]
        nodes = {ALL}
        """,
        '"frequencies_hz"',
        "expected 10 values",
    )


def test_error_unknown_node_ids(tmp_path):
    frame, built = frame_and_modes()
    write_vtu(tmp_path / "m.vtu", frame, built)
    expect_error(
        tmp_path,
        """
        [bridge.modes]
        file = "m.vtu"
        [bridge.modes.tracks.T1]
        nodes = [1, 2, 3, 999, 1000]
        """,
        '"tracks.T1"',
        "node ids 999, 1000 are not in",
        "m.vtu",
        "from 1 to 22",
    )


def test_error_missing_node_set(tmp_path):
    frame, built = frame_and_modes()
    write_npz(tmp_path / "m.npz", frame, built)
    expect_error(
        tmp_path,
        """
        [bridge.modes]
        file = "m.npz"
        [bridge.modes.tracks.T1]
        node_set = "rail_left"
        """,
        "no node set 'rail_left'",
        "node sets there: deck",
    )


def test_error_polyline_misses_nodes(tmp_path):
    frame, built = frame_and_modes()
    write_vtu(tmp_path / "m.vtu", frame, built)
    expect_error(
        tmp_path,
        """
        [bridge.modes]
        file = "m.vtu"
        [bridge.modes.tracks.T1]
        polyline_m = [[0.0, 5.0, 0.0], [45.0, 5.0, 0.0]]
        """,
        "0 node(s) within tolerance 0.01 m",
        "is 5 m away",
    )


def test_error_unknown_key_and_mode(tmp_path):
    frame, built = frame_and_modes()
    write_vtu(tmp_path / "m.vtu", frame, built)
    expect_error(
        tmp_path,
        f"""
        [bridge.modes]
        file = "m.vtu"
        mode = [1, 2]
        [bridge.modes.tracks.T1]
        nodes = {ALL}
        """,
        'key "mode": unknown key',
    )
    expect_error(
        tmp_path,
        f"""
        [bridge.modes]
        file = "m.vtu"
        modes = [1, 11]
        [bridge.modes.tracks.T1]
        nodes = {ALL}
        """,
        'key "modes"',
        "modes 11 are not in",
        "modes there: 1-10",
    )
    expect_error(
        tmp_path,
        """
        [bridge.modes]
        file = "m.vtu"
        """,
        "no line on the deck",
    )
    expect_error(
        tmp_path,
        f"""
        [bridge.modes]
        file = "m.vtu"
        [bridge.modes.tracks.T1]
        nodes = {ALL}
        node_set = "deck"
        """,
        "[bridge.modes.tracks.T1]",
        "give exactly one of nodes",
    )


def test_error_mass_check(tmp_path):
    """A mass per length twice the real one: the check fails, names the modes, and 'rescale'
    normalises with the given mass instead."""
    frame, built = frame_and_modes()
    write_vtu(tmp_path / "m.vtu", frame, built)
    body = f"""
        [bridge.modes]
        file = "m.vtu"
        [bridge.modes.axis]
        nodes = {ALL}
        [bridge.modes.mass_check]
        mass_kg_per_m = 4.0e4
        polar_mass_kgm2_per_m = 6.0e5
        """
    expect_error(tmp_path, body, '"mass_check"', "do not look mass-normalised", "mode 1: 2")
    b = build(tmp_path, body + '        action = "rescale"\n')
    ref = built.track().shapes(X)
    np.testing.assert_allclose(b.track().shapes(X).z, ref.z / np.sqrt(2.0), atol=1e-15)
    with pytest.warns(UserWarning, match="mass-normalised"):
        build(tmp_path, body + '        action = "warn"\n')


def test_error_file_contents(tmp_path):
    """Reader errors name the mode file and what was expected."""
    (tmp_path / "a.csv").write_text("node,x,y,z,uz_1\n1,0,0,0,0.1\n2,1,0,0,\n")
    with pytest.raises(InputError, match=r"a\.csv.*mode 1: no value of uz_1 for node 2"):
        read_modes(tmp_path / "a.csv")
    (tmp_path / "b.csv").write_text("node,x,y,z\n1,0,0,0\n")
    with pytest.raises(InputError, match=r"b\.csv.*no mode columns"):
        read_modes(tmp_path / "b.csv")
    np.savez(tmp_path / "c.npz", node_ids=[1, 2], coordinates=np.zeros((2, 3)))
    with pytest.raises(InputError, match=r"c\.npz.*missing arrays \['shapes'\]"):
        read_modes(tmp_path / "c.npz")
    meshio = pytest.importorskip("meshio")
    meshio.write(
        tmp_path / "d.vtu",
        meshio.Mesh(np.zeros((2, 3)), [("line", [[0, 1]])], point_data={"disp": np.zeros((2, 3))}),
    )
    with pytest.raises(InputError, match=r"d\.vtu.*no mode shapes.*'disp'"):
        read_modes(tmp_path / "d.vtu")
    (tmp_path / "e.unv").write_text("    -1\n  2411\n    -1\n")
    with pytest.raises(InputError, match=r"e\.unv"):
        read_modes(tmp_path / "e.unv")
    with pytest.raises(InputError, match="mode file not found"):
        read_modes(tmp_path / "none.vtu")


def test_bridge_table_with_source_modes(tmp_path):
    """The [bridge] table with source = "modes" (vbi3d.bridge.config) goes through this table."""
    from vbi3d.bridge.config import bridge_from_table

    frame, built = frame_and_modes()
    write_uff(tmp_path / "deck.uff", frame, built)
    path = tmp_path / "scenario.toml"
    path.write_text(
        textwrap.dedent("""
        [bridge]
        source = "modes"
        damping_ratio = 0.02
        [bridge.modes]
        file = "deck.uff"
        [bridge.modes.axis]
        polyline_m = [[0.0, 0.0, 0.0], [45.0, 0.0, 0.0]]
        [bridge.modes.mass_check]
        mass_kg_per_m = 2.0e4
        polar_mass_kgm2_per_m = 3.0e5
        """)
    )
    bridge = bridge_from_table(Table(load_toml(path)["bridge"], source=str(path), path="bridge"))
    np.testing.assert_allclose(bridge.frequencies, built.frequencies, rtol=5e-6)
    np.testing.assert_array_equal(bridge.damping, 0.02)
    assert bridge.types == built.types
