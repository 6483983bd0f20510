"""Translations only (no rotations in the file): slopes from a C1 cubic spline, twist from a
second line of nodes.

Reference: the frame's Hermite ModeLine.  Measured (two simply supported spans 20 + 25 m, the
first ten modes) with 10 elements per span: displacements within 0.28 % and slopes within 2.6 %
of each mode's largest value (worst: the second vertical mode of the 20 m span, 5 nodes per
half-wave); the error falls with h^4 (displacement) and ~h^4 (slope at the nodes dominates) when
the elements are halved.  Tolerances below: 0.4 % and 3 % at 10 elements per span.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

from vbi3d.bridge.frame import FrameBridge
from vbi3d.bridge.modal import ModalBridge
from vbi3d.bridge.section import Section
from vbi3d.io import LineNodes, ModeSet, modal_bridge_from_modes, read_modes, write_csv

SECTION = Section(E=3.5e10, G=1.5e10, A=8.0, Iy=8.0, Iz=30.0, J=10.0, mass=2.0e4, polar_mass=3.0e5)
X = np.linspace(0.0, 45.0, 2251)


@functools.cache
def frame_and_modes(elements_per_span=10):
    frame = FrameBridge.from_spans([20.0, 25.0], SECTION, elements_per_span=elements_per_span)
    return frame, ModalBridge.from_frame(frame, n_modes=10)


def errors(ref, got, q):
    a, b = getattr(ref, q), getattr(got, q)
    scale = np.maximum(np.abs(a).max(axis=1), 1e-300)
    return np.abs(a - b).max(axis=1) / scale


def translations_only(tmp_path, elements_per_span=10) -> ModeSet:
    frame, built = frame_and_modes(elements_per_span)
    modes = read_modes(write_csv(tmp_path / "t.csv", frame, built, rotations=False))
    assert not modes.has_rotations
    return modes


def test_spline_tolerance(tmp_path):
    _, built = frame_and_modes()
    modes = translations_only(tmp_path)
    with pytest.warns(UserWarning, match="twist rx of this line is taken as zero"):
        bridge = modal_bridge_from_modes(modes, {"T1": LineNodes(nodes=tuple(modes.node_ids))})
    ref, got = built.track().shapes(X), bridge.track().shapes(X)
    # Only vertical and lateral modes: the torsional ones have no translation on the axis.
    bending = [i for i, t in enumerate(built.types) if t in ("vertical", "lateral")]
    for q, tol in (("z", 4e-3), ("y", 4e-3), ("dz", 3e-2), ("dy", 3e-2)):
        err = errors(ref, got, q)
        assert np.all(err[bending] < tol), (q, err)
    np.testing.assert_array_equal(got.rx, 0.0)


def test_spline_converges_fourth_order(tmp_path):
    _, coarse_ref = frame_and_modes(10)
    _, fine_ref = frame_and_modes(20)
    errs = []
    for n, ref in ((10, coarse_ref), (20, fine_ref)):
        modes = translations_only(tmp_path, n)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            b = modal_bridge_from_modes(modes, {"T": LineNodes(nodes=tuple(modes.node_ids))})
        errs.append(errors(ref.track().shapes(X), b.track().shapes(X), "z")[0])  # mode 1
    rate = np.log2(errs[0] / errs[1])
    assert rate > 3.5, errs


def test_twist_from_second_line(tmp_path):
    """Two lines of nodes at y = +b and y = -b, moving z = uz +- b rx: the imported line at +b
    reproduces the frame's rail at eccentricity b, and its twist (z_L - z_R) / 2b the frame's rx
    (exactly: both are linear between the same nodal values)."""
    _, built = frame_and_modes()
    m = translations_only(tmp_path)
    b = 1.5
    frame, _ = frame_and_modes()
    phi = built.nodal_shapes.reshape(len(frame.x), 6, -1)
    left = m.shapes.copy()
    right = m.shapes.copy()
    left[:, 2, :] += b * phi[:, 3, :]
    right[:, 2, :] -= b * phi[:, 3, :]
    two = ModeSet(
        np.concatenate([m.node_ids, m.node_ids + 1000]),
        np.vstack([m.coordinates + [0, b, 0], m.coordinates - [0, b, 0]]),
        np.concatenate([left, right]),
        m.frequencies,
        node_sets={"left": m.node_ids, "right": m.node_ids + 1000},
        source="two lines",
    )
    spec = LineNodes(node_set="left", twist_from=LineNodes(node_set="right"))
    bridge = modal_bridge_from_modes(two, {"L": spec})
    ref, got = built.track(b, 0.0).shapes(X), bridge.track(line="L").shapes(X)
    torsion = [i for i, t in enumerate(built.types) if t == "torsional"]
    assert np.all(errors(ref, got, "rx")[torsion] < 1e-12)  # linear rx from exact nodal values
    bending = [i for i, t in enumerate(built.types) if t in ("vertical", "lateral")]
    assert np.all(errors(ref, got, "z")[bending] < 4e-3)
    # In torsional modes the frame's rail z = w + b rx is piecewise linear in x (linear twist
    # elements); the spline through it agrees at the nodes only.
    xn = frame.x
    ref_n, got_n = built.track(b, 0.0).shapes(xn), bridge.track(line="L").shapes(xn)
    assert np.all(errors(ref_n, got_n, "z")[torsion] < 1e-12)


def test_pchip_is_available_but_coarser(tmp_path):
    _, built = frame_and_modes()
    modes = translations_only(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        spl = modal_bridge_from_modes(modes, {"T": LineNodes(nodes=tuple(modes.node_ids))})
        pch = modal_bridge_from_modes(
            modes, {"T": LineNodes(nodes=tuple(modes.node_ids), slopes="pchip")}
        )
    ref = built.track().shapes(X)
    e_spl = errors(ref, spl.track().shapes(X), "z")[0]
    e_pch = errors(ref, pch.track().shapes(X), "z")[0]
    assert e_spl < e_pch < 1e-2


def test_uff_dataset_15_three_dof(tmp_path):
    """UFF with nodes in dataset 15 and 3-DOF normal modes (data characteristic 2), modal mass
    given: read as translations only, scaled to unit modal mass, spline slopes."""
    pyuff = pytest.importorskip("pyuff")
    frame, built = frame_and_modes()
    n = len(frame.x)
    phi = built.nodal_shapes.reshape(n, 6, -1)
    ids = np.arange(1, n + 1)
    uff = pyuff.UFF(str(tmp_path / "m.uff"))
    sets = [
        pyuff.prepare_15(
            node_nums=ids,
            def_cs=np.zeros(n, int),
            disp_cs=np.zeros(n, int),
            color=np.ones(n, int),
            x=frame.x,
            y=np.zeros(n),
            z=np.zeros(n),
        )
    ]
    mj = 4.0
    for j in range(3):
        sets.append(
            pyuff.prepare_55(
                model_type=1,
                analysis_type=2,
                data_ch=2,
                spec_data_type=8,
                data_type=2,
                n_data_per_node=3,
                node_nums=ids,
                load_case=1,
                mode_n=j + 1,
                freq=float(built.frequencies[j]),
                modal_m=mj,
                modal_damp_vis=0.0,
                modal_damp_his=0.0,
                r1=phi[:, 0, j] * 2,
                r2=phi[:, 1, j] * 2,
                r3=phi[:, 2, j] * 2,
            )
        )
    uff.write_sets(sets, mode="add")
    modes = read_modes(tmp_path / "m.uff")
    assert not modes.has_rotations
    np.testing.assert_allclose(modes.modal_masses, mj)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        b = modal_bridge_from_modes(modes, {"T": LineNodes(nodes=tuple(ids))})
    ref = built.select([0, 1, 2]).track().shapes(X)
    got = b.track().shapes(X)
    assert errors(ref, got, "z")[[0, 2]].max() < 4e-3  # modes 1, 3 are vertical
