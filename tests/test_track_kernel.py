"""The compiled step loop on track structures (track_kernel.py) against its NumPy statement
(track_loop.py).

The two loops solve the same linear system per step by different algebra (the compiled one
from a band of the rail's inverse and the modes within reach of each wheel, the NumPy one by
patch factorisations), so they agree to round-off amplified by the run: 1e-8 of each history's
largest value (measured 1e-12 to 1e-10).  Cases: a car with wheelset DOFs (the nonlinear
contact: one-sided Hertz, creep saturated at mu Q, flanges) on an eccentric 3D track over a
rough profile, so that every term of the loop works (rails, pads, sleepers, ballast on the deck
and on the embankments, the deck's torsion); the same car over a 10 mm dip that lifts its
wheels (the law's passes around contact changes, lifted treads), and swayed by a 10 mm
kinematic hunting of the rails that presses its flanges (the flange law); two such cars in 2D
(the 2D law, Hertz only, and each unit's own corrections); and a 2D car crossing a two-span
deck in the negative direction (rail-following wheelsets, no nonlinear contact: the linear
path); and the first case on Timoshenko rails, and with the rails fastened directly to the
deck between transition zones, with lateral rail lines, and two trains meeting on two
structured tracks.
"""

import copy
import dataclasses

import numpy as np
import pytest
from dips import CosineDip as Dip

from vbi3d.config import load_toml
from vbi3d.scenario import Scenario
from vbi3d.solve.engine import integrate
from vbi3d.solve.system import build_system
from vbi3d.track.structure import STRUCTURES_DIR
from vbi3d.vehicle.train import Train

BOX = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 2.0, "Iz_m4": 30.0, "J_m4": 3.0,
       "mass_kg_per_m": 1.5e4, "polar_mass_kgm2_per_m": 1e5}

CASES = {
    "3d eccentric, rough": {
        "bridge": {"n_modes": 8, "damping_ratio": 0.02,
                   "beam": {"spans_m": [16.0], "elements_per_span": 8, "section": BOX}},
        "track": [{"name": "T1", "structure": "zhai-2004-ballasted", "eccentricity_m": 2.0,
                   "height_m": 1.0}],
        "train": [{"model": "ktx-power-car", "speed_kmh": 250.0}],
        "irregularity": {"kind": "fra-psd", "fra_class": 5, "seed": 2},
        "analysis": {"dimension": "3d", "dt_s": 2e-4, "approach_m": 4.0,
                     "free_vibration_s": 0.0},
    },
    "2d two spans, backwards": {
        "bridge": {"n_modes": 6, "damping_ratio": 0.02,
                   "beam": {"spans_m": [10.0, 10.0], "elements_per_span": 6, "section": BOX}},
        "track": [{"name": "T1", "structure": "zhai-2004-ballasted"}],
        "train": [{"model": "ttb2d-manchester", "speed_kmh": 200.0, "direction": -1}],
        "analysis": {"dimension": "2d", "dt_s": 2e-4, "approach_m": 4.0,
                     "free_vibration_s": 0.0},
    },
}


def _smooth(case: str, **train) -> dict:
    data = copy.deepcopy(CASES[case])
    data.pop("irregularity")
    data["train"][0].update(train)
    return data


# the leading wheelset meets the dip 2 m before the deck, within the 400 steps compared
CASES["3d dip, wheels lift"] = dict(_smooth("3d eccentric, rough"), dip=(-2.0, 2.0, 0.010))
CASES["3d hunting, flanges"] = _smooth("3d eccentric, rough", hunting_amplitude_m=0.010,
                                       hunting_wavelength_m=4.0)

# two cars in 2D on wheelset DOFs (Hertz only: the 2D law), each with its own corrections
CASES["2d two cars on wheelsets, rough"] = dict(
    copy.deepcopy(CASES["3d eccentric, rough"]), cars=2,
    track=[{"name": "T1", "structure": "zhai-2004-ballasted"}],
    analysis=dict(CASES["3d eccentric, rough"]["analysis"], dimension="2d"))

# Timoshenko rails (their interpolation rows in both loops)
_TIMOSHENKO = load_toml(STRUCTURES_DIR / "zhai-2004-ballasted.toml")
_TIMOSHENKO["rail"].update(beam="timoshenko", G_Pa=7.92e10, area_m2=1.534e-2,
                           shear_coefficient=0.4)
_TIMOSHENKO["elements_per_bay"] = 4  # (the pinned-pinned mode to 1 %: no warning)
CASES["3d Timoshenko rails, rough"] = dict(
    copy.deepcopy(CASES["3d eccentric, rough"]),
    track=[dict(CASES["3d eccentric, rough"]["track"][0], structure=_TIMOSHENKO)])

# the rails fastened directly to the deck (no sleepers there), ballasted embankments
_FASTENED = load_toml(STRUCTURES_DIR / "zhai-2004-ballasted.toml")
_FASTENED.pop("bridge_ballast")
_FASTENED["bridge_pad"] = {"k_N_m": 1.3e8, "c_Ns_m": 1.5e5}
# and 3 m of transition on each embankment, its pads, ballast and sub-ballast twice as stiff
# (the pads set the rail's support within a step: a zone the loops took for plain embankment
# would show)
_FASTENED["transition"] = {"length_m": 3.0, "pad": {"k_N_m": 2.6e8, "c_Ns_m": 1.5e5},
                           "sleeper": dict(_FASTENED["sleeper"]),
                           "ballast": {"k_N_m": 5.51e8, "c_Ns_m": 1.18e5, "mass_kg": 1062.8},
                           "subballast": {"k_N_m": 3.1e8, "c_Ns_m": 6.2e4}}
CASES["3d rails fastened to the deck, transitions, rough"] = dict(
    copy.deepcopy(CASES["3d eccentric, rough"]),
    track=[dict(CASES["3d eccentric, rough"]["track"][0], structure=_FASTENED)])

# lateral rail lines (a [lateral] table): the wheels' lateral inputs on the rails' lateral
# bending and layers instead of on the deck's shapes (test values, not a published set)
_LATERAL = load_toml(STRUCTURES_DIR / "zhai-2004-ballasted.toml")
_LATERAL["lateral"] = {"rail_I_m4": 1.048e-5, "pad": {"k_N_m": 6.0e7, "c_Ns_m": 1.2e5},
                       "sleeper": {"mass_kg": 251.0},
                       "ballast": {"k_N_m": 1.0e8, "c_Ns_m": 8.0e4}}
CASES["3d lateral rail lines, rough"] = dict(
    copy.deepcopy(CASES["3d eccentric, rough"]),
    track=[dict(CASES["3d eccentric, rough"]["track"][0], structure=_LATERAL)])

# two tracks on the deck, each on its structure, two trains meeting (directions +1 and -1)
CASES["3d two tracks, trains meeting"] = dict(
    copy.deepcopy(CASES["3d eccentric, rough"]),
    track=[{"name": "T1", "structure": "zhai-2004-ballasted", "eccentricity_m": 2.0,
            "height_m": 1.0},
           {"name": "T2", "structure": "zhai-2004-ballasted", "eccentricity_m": -2.0,
            "height_m": 1.0}],
    train=[{"model": "ktx-power-car", "track": "T1", "speed_kmh": 250.0},
           {"model": "ktx-power-car", "track": "T2", "speed_kmh": 200.0, "direction": -1}])

N_STEPS = 400  # enough for the wheels to reach the deck from the embankment


@pytest.fixture(scope="module", params=list(CASES))
def both(request):
    data = copy.deepcopy(CASES[request.param])
    dip = data.pop("dip", None)
    cars = data.pop("cars", 1)
    sc = Scenario.from_dict(data)
    if dip is not None:
        track = dataclasses.replace(sc.tracks[0], irregularity=Dip(*dip))
        sc = dataclasses.replace(sc, tracks=(track,))
    if cars > 1:
        run = sc.runs[0]
        train = Train("t", run.train.units * cars)
        sc = dataclasses.replace(sc, runs=(dataclasses.replace(run, train=train),))
    out = []
    for compiled in (True, False):
        system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
        n = min(N_STEPS, len(system.time))
        system.time, system.x = system.time[:n], system.x[:n]
        system.irr = tuple(a[:n] for a in system.irr)
        out.append(integrate(system, compiled=compiled))
    return out


@pytest.mark.parametrize("name", ["q", "u", "P", "rail", "gap"])
def test_compiled_track_loop_is_the_numpy_loop(both, name):
    fast, ref = both
    assert fast.steps_done == ref.steps_done > 1
    x, y = getattr(fast, name), getattr(ref, name)
    scale = np.abs(y).max()
    if name == "gap" and scale == 0.0:
        assert not x.any()  # (the 2D car's wheelsets follow the rail: no contact springs)
        return
    assert scale > 0.0
    np.testing.assert_allclose(x, y, rtol=0, atol=1e-8 * scale)


def test_same_contacts_open(both):
    fast, ref = both
    np.testing.assert_array_equal(fast.lifted, ref.lifted)
    np.testing.assert_array_equal(fast.iterations, ref.iterations)  # (the law's passes)


@pytest.mark.parametrize("both", ["3d dip, wheels lift", "3d hunting, flanges"], indirect=True)
def test_the_nonlinear_cases_do_what_they_are_for(both, request):
    """The dip lifts wheels (and they land), the hunting presses flanges: past the flangeway
    clearance (5 mm) of the car's wheels."""
    fast, _ = both
    name = request.node.callspec.params["both"]
    changes = int((np.diff(fast.lifted.astype(int), axis=0) != 0).sum())
    if name == "3d dip, wheels lift":
        assert fast.lifted.any() and changes >= 4
    else:
        # (no wheel lifts, so the vertical gaps are compressions of ~0.1 mm: a gap past 5 mm
        # is a lateral one)
        assert not fast.lifted.any() and np.abs(fast.gap).max() > 0.005


@pytest.mark.parametrize("n, kl, ku", [(40, 3, 5), (60, 12, 12), (25, 24, 24), (30, 0, 4)])
def test_band_lu_solves_like_the_dense_solve(n, kl, ku):
    """The banded LU of the wheels' force system (partial pivoting inside the band) against
    numpy's dense solve: random banded matrices with a weak diagonal, so rows are exchanged
    (checked), to 1e-10 relative; a singular one (a zero column) is reported, not divided."""
    from vbi3d.solve.track_kernel import band_lu, band_lu_solve

    rng = np.random.default_rng(n + kl + ku)
    i, j = np.indices((n, n))
    band = (j - i <= ku) & (i - j <= kl)
    A = np.where(band, rng.standard_normal((n, n)), 0.0)
    A[np.arange(n), np.arange(n)] *= 1e-3  # (pivoting needed where there are subdiagonals)
    b = rng.standard_normal(n)
    F = A.copy()
    piv = np.zeros(n, dtype=np.int64)
    assert band_lu(F, n, kl, ku, piv)
    if kl:
        assert np.any(piv != np.arange(n))
    x = b.copy()
    band_lu_solve(F, n, kl, ku, piv, x)
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-10,
                               atol=1e-10 * np.abs(np.linalg.solve(A, b)).max())
    S = A.copy()
    S[:, n // 2] = 0.0
    assert not band_lu(S, n, kl, ku, np.zeros(n, dtype=np.int64))


@pytest.mark.parametrize("copies", [1, 3])
@pytest.mark.parametrize("bw", [0, 1, 2, 3, 7])
def test_the_track_sweeps_solve_like_lapack(bw, copies):
    """The two sweeps of the track's step matrix (U^T y = b, U x = y, rows laid out by
    sweep_rows, b in the factor's order, x in the DOFs') against LAPACK's banded Cholesky
    solve, to 1e-12 of the solution:
    bandwidths 0 to 7 (the accumulators' odd and even counts); a block diagonal U whose first
    block comes in ``copies`` copies (the rails of a track, swept side by side) followed by a
    different block."""
    import scipy.linalg

    from vbi3d.solve.track_kernel import _band_solve, sweep_rows

    rng = np.random.default_rng(bw)

    def block(n):
        ab = np.zeros((bw + 1, n))
        ab[bw] = 4.0 * bw + 1.0
        for k in range(1, bw + 1):
            ab[bw - k, k:] = rng.uniform(-1.0, 1.0, n - k)
        return scipy.linalg.cholesky_banded(ab)

    U1, U2 = block(41), block(17)
    U = np.hstack([U1] * copies + [U2])
    n = U.shape[1]
    Ut = np.ascontiguousarray(U.T)
    blocks = np.array([[0, 41, copies], [41 * copies, 17, 1]], dtype=np.int64)
    perm = rng.permutation(n)
    b = rng.standard_normal(n)
    ref = np.empty(n)
    ref[perm] = scipy.linalg.cho_solve_banded((U, False), b[perm])
    x = np.empty(n)
    _band_solve(sweep_rows(Ut), 1.0 / Ut[:, -1], perm.astype(np.int64), blocks, b[perm], x,
                np.zeros(n + 2 * bw))
    np.testing.assert_allclose(x, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_a_units_columns_solve_like_the_dense_solve():
    """The small multi-column solve of a unit's Jacobian with its rails free (Gaussian
    elimination with partial pivoting) against numpy's: a weak diagonal, so rows are
    exchanged, to 1e-10 of the solution."""
    from vbi3d.solve.track_kernel import _solve_columns

    rng = np.random.default_rng(7)
    A = rng.standard_normal((24, 24))
    A[np.arange(24), np.arange(24)] *= 1e-3
    B = rng.standard_normal((24, 9))
    X = B.copy()
    _solve_columns(A.copy(), X)
    ref = np.linalg.solve(A, B)
    np.testing.assert_allclose(X, ref, rtol=0, atol=1e-10 * np.abs(ref).max())


def test_the_banded_force_solve_is_the_dense_one(monkeypatch):
    """Eight cars (128 rail inputs) running onto three 16 m spans: on the deck the wheels of a
    span couple through its modes and, faintly, beyond, so I - G D is banded along the train
    (kl + ku under half of w, checked on the last step's receptance with the compiled loop's
    rule). Factorised within its band, the compiled loop gives the histories of the dense LU
    (``BANDED_BELOW = 0``) to 1e-10 of their scale: round-off, and the entries below D_CUT."""
    from vbi3d.solve import track_kernel
    from vbi3d.solve.track_kernel import D_CUT
    from vbi3d.solve.track_layout import input_rows
    from vbi3d.solve.track_solver import StepSolver

    data = copy.deepcopy(CASES["3d eccentric, rough"])
    data["bridge"].update(n_modes=12, beam=dict(data["bridge"]["beam"], spans_m=[16.0] * 3))
    data["analysis"].update(dt_s=1e-3, approach_m=0.0)
    sc = Scenario.from_dict(data)
    run = sc.runs[0]
    sc = dataclasses.replace(sc, runs=(dataclasses.replace(
        run, train=Train("t", run.train.units * 8)),))
    n = 400  # (the first car 27 m on: two and more of its wheelsets on one span)
    out = []
    for share in (track_kernel.BANDED_BELOW, 0.0):
        monkeypatch.setattr(track_kernel, "BANDED_BELOW", share)
        system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
        system.time, system.x = system.time[:n], system.x[:n]
        system.irr = tuple(a[:n] for a in system.irr)
        out.append(integrate(system, compiled=True))
    w = system.n_inputs
    D = StepSolver(system.structure, system.newmark).receptance(input_rows(system, n - 1))
    lo, hi = np.empty(3 * w, dtype=np.int64), np.empty(3 * w, dtype=np.int64)
    big = np.abs(D).max(axis=1)
    for k in range(3 * w):  # each row's first and last entry above D_CUT of its largest
        cols = np.flatnonzero(np.abs(D[k]) > D_CUT * big[k])
        lo[k], hi[k] = (cols[0], cols[-1]) if big[k] > 0.0 else (w, -1)
    kl = ku = 0
    for unit in system.units:
        rows = np.concatenate([unit.inputs + d * w for d in range(3)])
        u_lo = min(lo[rows].min(), unit.inputs.min())
        u_hi = max(hi[rows].max(), unit.inputs.max())
        kl, ku = max(kl, unit.inputs.max() - u_lo), max(ku, u_hi - unit.inputs.min())
    assert w == 128 and kl + ku < 0.5 * w and kl > 15  # (banded, coupling beyond one car)
    banded, dense = out
    assert banded.steps_done == dense.steps_done == n
    for name in ("q", "u", "P", "rail"):
        x, y = getattr(banded, name), getattr(dense, name)
        scale = np.abs(y).max()
        assert scale > 0.0
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-10 * scale)


def test_the_compile_message_reads_the_loop_a_run_takes():
    """`vbi3d run` says it compiles when the loop it will run is not yet compiled or cached:
    for a run on track structures the track loop's functions, else the point loop's (a stale
    point loop must not announce a track run's compile, nor a cached one hide it)."""
    from vbi3d.solve import track_kernel  # noqa: F401  (lists the track loop's functions)
    from vbi3d.solve.compiled import jit

    track, point = jit._loop(True), jit._loop(False)
    assert track and point
    assert all(f.py_func.__module__ == "vbi3d.solve.track_kernel" for f in track)
    assert not any(f.py_func.__module__ == "vbi3d.solve.track_kernel" for f in point)
    assert "_kernel" in {f.py_func.__name__ for f in track}
