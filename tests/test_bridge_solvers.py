"""The frame's eigen-solvers: dense and sparse agree, fine meshes keep their lowest modes
accurate, identical spans give identical modes, and a mode's sign does not hang on round-off."""

import numpy as np
import pytest

import vbi3d.bridge.frame as frame_module
from vbi3d.bridge.frame import FrameBridge
from vbi3d.bridge.section import Section

SEC = Section(E=3.5e10, G=1.5e10, A=8.0, Iy=8.0, Iz=30.0, J=10.0, mass=2.0e4, polar_mass=3.0e5)


def _projector_gap(a, b):
    """Largest difference of the one-mode projectors v v^T (sign-free), relative."""
    return max(float(np.max(np.abs(np.outer(u, u) - np.outer(v, v))) / np.max(u * u))
               for u, v in zip(a.T, b.T, strict=True))


def test_dense_and_arpack_agree(monkeypatch):
    # Two independent solvers of the same K, M (LAPACK on dense blocks, ARPACK's shift-invert
    # Lanczos on sparse ones): both solve to round-off of the lowest modes, so frequencies
    # agree to 1e-10 and shapes to 1e-8 (measured: 2e-11 and 1e-10).
    frame = FrameBridge.from_spans([30.0, 40.0], SEC, continuous=True, elements_per_span=20)
    dense = frame.modes(n_modes=20)
    monkeypatch.setattr(frame_module, "_DENSE_LIMIT", 0)
    sparse = FrameBridge.from_spans([30.0, 40.0], SEC, continuous=True,
                                    elements_per_span=20).modes(n_modes=20)
    np.testing.assert_allclose(dense.frequencies, sparse.frequencies, rtol=1e-10)
    assert _projector_gap(dense.shapes, sparse.shapes) < 1e-8


def test_fine_mesh_keeps_the_first_frequency(monkeypatch):
    # 100 Hermite elements, solved dense (a 200-DOF block): consistent-mass elements bound the
    # frequency from above (Rayleigh-Ritz), by 7e-10 here (h^4-convergent: 1.7e-7 at 25
    # elements), and the round-off of the factorised K + M adds about 1e-9 (ARPACK's too):
    # 0 < f1 / f1_exact - 1 < 3e-9, f1_exact = pi / (2 L^2) sqrt(EI / m).  Solving
    # K v = lambda M v directly falls outside (LAPACK's dsygv -2e-9, dsygvx -4e-8): its
    # round-off is relative to the highest mode, 10^8 times f1^2 here.
    monkeypatch.setattr(frame_module, "_DENSE_LIMIT", 10**6)
    L = 40.0
    modes = FrameBridge.from_spans([L], SEC, elements_per_span=100).modes(n_modes=4)
    f_vertical = np.asarray(modes.frequencies)[np.array(modes.types) == "vertical"]
    exact = np.pi / (2 * L**2) * np.sqrt(SEC.E * SEC.Iy / SEC.mass)
    assert 0.0 < f_vertical[0] / exact - 1.0 < 3e-9


def test_equal_spans_in_series_have_equal_modes():
    # Three equal simply supported spans are three copies of one structure: each of the
    # single span's modes appears three times, exactly, once on each span.
    one = FrameBridge.from_spans([32.0], SEC, elements_per_span=16).modes(n_modes=6)
    three = FrameBridge.from_spans([32.0] * 3, SEC, elements_per_span=16).modes(n_modes=18)
    f = np.asarray(three.frequencies).reshape(6, 3)
    assert np.all(f == f[:, :1])
    np.testing.assert_allclose(f[:, 0], one.frequencies, rtol=1e-12)
    per_span = 6 * 17  # nodal DOFs of one span
    for k in range(3):
        block = three.shapes[k * per_span:(k + 1) * per_span, k::3]
        np.testing.assert_allclose(np.abs(block), np.abs(one.shapes), atol=1e-12)


def test_antisymmetric_mode_sign_is_its_first_crest():
    # Mode 2 of a symmetric span has two crests equal but for round-off; the sign convention
    # takes the first (x < L/2) as positive, whichever the solver made larger.
    L = 32.0
    frame = FrameBridge.from_spans([L], SEC, elements_per_span=20)
    modes = frame.modes(n_modes=8)
    vertical = np.flatnonzero(np.array(modes.types) == "vertical")
    line = frame.mode_line(modes.shapes[:, vertical[1:2]])
    z = line.evaluate([L / 4, 3 * L / 4], "z")[0]
    assert z[0] > 0 > z[1]
    assert z[0] == pytest.approx(-z[1], rel=1e-9)


def test_proportional_structures_share_their_modes(monkeypatch):
    # A uniform section: the lateral bending is the vertical one with E*Iz for E*Iy (the same
    # mass), the torsion the axial one with G*J, polar_mass for E*A, mass.  Their modes come
    # from the one solved, lambda scaled: the same to 1e-10 as solving each (measured 1e-11).
    frame = FrameBridge.from_spans([32.0], SEC, elements_per_span=40)
    shared = frame.modes(n_modes=30)
    monkeypatch.setattr(frame_module, "_PROPORTIONAL_KAPPA", 0.0)
    each = FrameBridge.from_spans([32.0], SEC, elements_per_span=40).modes(n_modes=30)
    np.testing.assert_allclose(shared.frequencies, each.frequencies, rtol=1e-10)
    assert _projector_gap(shared.shapes, each.shapes) < 1e-8
    types = np.array(shared.types)
    f_v, f_l = (np.asarray(shared.frequencies)[types == t][:3] for t in ("vertical", "lateral"))
    np.testing.assert_allclose(f_l / f_v, np.sqrt(SEC.Iz / SEC.Iy), rtol=1e-12)


@pytest.mark.parametrize("spans, continuous, n_el", [
    ([40.0, 40.0, 40.0], True, 60),  # a 358-DOF vertical bending: ARPACK
    ([40.0], False, 100),  # a 200-DOF one: dsygvx
])
def test_solvers_are_asked_for_more_modes_where_the_lowest_need_them(monkeypatch, spans,
                                                                     continuous, n_el):
    # ARPACK and dsygvx structures are first asked for _FIRST_ASKED modes, and for twice as
    # many while the lowest n_modes of all structures may lie beyond the last one found: the
    # same modes as asking each for n_modes at once (here 2 first: 2, 4, 8, 16).
    def modes():
        return FrameBridge.from_spans(spans, SEC, continuous=continuous,
                                      elements_per_span=n_el).modes(n_modes=24)

    monkeypatch.setattr(frame_module, "_FIRST_ASKED", 2)
    few = modes()
    monkeypatch.setattr(frame_module, "_FIRST_ASKED", 10**6)
    all_at_once = modes()
    np.testing.assert_allclose(few.frequencies, all_at_once.frequencies, rtol=1e-10)
    assert _projector_gap(few.shapes, all_at_once.shapes) < 1e-8
