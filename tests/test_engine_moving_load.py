"""Validation of the engine with moving loads against independent answers.

* Fryba's closed-form series for a constant force crossing a simply supported beam (undamped),
  and direct modal integration with scipy's ``solve_ivp`` (damped); the DAF table of
  ``shared/reference/benchmarks.md`` sec. 1.
* Resonance and cancellation for a train of equidistant loads (benchmarks.md sec. 3).
* Superposition: two trains meeting on a double-track bridge give the sum of the single-train
  responses (exact for linear moving loads), and a symmetric meeting gives zero twist.

Oracles are written here from the formulas, independent of vbi3d's modes and Newmark.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import vbi3d
from vbi3d.scenario import Scenario

# Yang-Wu beam (benchmarks.md sec. 2): f1 = 17.537 Hz
L = 25.0
E = 2.943e10
I_Y = 3.81
MU = 2303.0
EI = E * I_Y
P = 56407.5
OMEGA1 = (np.pi / L) ** 2 * np.sqrt(EI / MU)
F1 = OMEGA1 / (2 * np.pi)
STATIC = P * L**3 / (48.0 * EI)  # exact static mid-span deflection
V0 = 2.0 * P * L**3 / (np.pi**4 * EI)  # first-mode static deflection (Fryba's v0)


def beam(spans=(L,), *, n_modes=5, damping=0.0, elements=20, mode_types=None, EIy=EI,
         mass=MU, G=None, J=1.0e3, polar=1.0):
    """A [bridge] table: lateral, torsional and axial stiffness made large unless given, so the
    lowest modes are the vertical bending modes."""
    b = {
        "n_modes": n_modes,
        "damping_ratio": damping,
        "beam": {
            "spans_m": list(spans),
            "elements_per_span": elements,
            "section": {"E_Pa": E, "G_Pa": G or 1.0e13, "A_m2": 1.0e3, "Iy_m4": EIy / E,
                        "Iz_m4": 1.0e4, "J_m4": J, "mass_kg_per_m": mass,
                        "polar_mass_kgm2_per_m": polar},
        },
    }
    if mode_types:
        b["mode_types"] = mode_types
    return b


# ----------------------------------------------------------------------------------------------
# oracles
# ----------------------------------------------------------------------------------------------
def fryba_series(alpha: float, t: np.ndarray, n_terms: int = 61) -> np.ndarray:
    """Undamped mid-span deflection / v0 (benchmarks.md sec. 1), forced and free phases.

    Mode j: a_j = [sin(j w t) - (alpha/j) sin(w_j t)] / (j^2 (j^2 - alpha^2)) while the force is
    on the beam (t <= l/c); afterwards free vibration from its state at t = l/c.
    """
    c = 2.0 * F1 * L * alpha
    t1 = L / c
    if abs(alpha - round(alpha)) < 1e-6:
        # term j = alpha is 0/0: take the limit by a 1e-7 shift of alpha in the series only
        # (numerator ~1e-7, round-off 1e-16: 1e-9 relative error)
        alpha = alpha * (1.0 + 1e-7)
    w = alpha * OMEGA1
    v = np.zeros_like(t)
    for j in range(1, n_terms + 1, 2):  # even modes vanish at mid-span
        wj = j * j * OMEGA1
        amp = 1.0 / (j * j * (j * j - alpha * alpha))

        def a(tt, j=j, wj=wj, amp=amp):
            return amp * (np.sin(j * w * tt) - alpha / j * np.sin(wj * tt))

        a1 = a(t1)
        ad1 = amp * (j * w * np.cos(j * w * t1) - alpha / j * wj * np.cos(wj * t1))
        tau = t - t1
        free = a1 * np.cos(wj * tau) + ad1 / wj * np.sin(wj * tau)
        v += np.sin(j * np.pi / 2) * np.where(t <= t1, a(t), free)
    return v


def modal_ivp(alpha: float, zeta: float, t_end: float, n_modes: int = 7) -> float:
    """Max mid-span deflection [m] by direct integration of the modal equations
    a'' + 2 zeta w_j a' + w_j^2 a = (2P/(mu l)) sin(j pi c t / l) (exact sine modes)."""
    c = 2.0 * F1 * L * alpha
    t1 = L / c
    t = np.linspace(0.0, t_end, 20001)
    total = np.zeros_like(t)
    for j in range(1, n_modes + 1, 2):
        wj = j * j * OMEGA1

        def rhs(tt, y, j=j, wj=wj):
            f = 2.0 * P / (MU * L) * np.sin(j * np.pi * c * tt / L) if tt <= t1 else 0.0
            return [y[1], f - 2.0 * zeta * wj * y[1] - wj * wj * y[0]]

        on = t <= t1
        s1 = solve_ivp(rhs, (0.0, t1), [0.0, 0.0], method="DOP853", rtol=1e-9, atol=1e-15,
                       dense_output=True)
        s2 = solve_ivp(rhs, (t1, t_end), s1.y[:, -1], method="DOP853", rtol=1e-9, atol=1e-15,
                       dense_output=True)
        a = np.concatenate([s1.sol(t[on])[0], s2.sol(t[~on])[0]])
        total += np.sin(j * np.pi / 2) * a
    return float(np.max(total))


# ----------------------------------------------------------------------------------------------
# the engine
# ----------------------------------------------------------------------------------------------
@functools.cache
def _bridge(n_modes=5, damping=0.0):
    return Scenario.from_dict(_single_force(0.3, damping, n_modes)).bridge


def _single_force(alpha, damping, n_modes=5):
    c = 2.0 * F1 * L * alpha
    return {
        "bridge": beam(n_modes=n_modes, damping=damping),
        "train": [{"speed_kmh": c * 3.6, "axle_positions_m": [0.0], "axle_loads_N": [P]}],
        # 100 steps per period of mode 1: peak sampling and Newmark period errors ~ 0.05 %
        "analysis": {"interaction": "moving-load", "dimension": "2d", "dt_s": 0.01 / F1,
                     "free_vibration_s": 1.0 / F1, "approach_m": 0.0},
        "output": {"sections_m": [L / 2], "section_names": ["mid"]},
    }


@functools.cache
def engine_max(alpha: float, damping: float = 0.0) -> tuple[float, float]:
    """(max downward mid-span deflection [m], time at which the force leaves the bridge)."""
    sc = Scenario.from_dict(_single_force(alpha, damping), bridge=_bridge(5, damping))
    with pytest.warns(UserWarning, match="time step"):  # dt does not resolve mode 5: by design
        res = vbi3d.run(sc)
    assert res.success, res.message
    return float(-res.sections["mid"]["uz"].min()), float(res.time[-1])


# Engine: 5 vertical modes (mode 7 would add < 0.05 % at mid-span), 100 steps per period of
# mode 1.  Oracle: 61 terms of the series (the rest < 1e-5).  1 % is the tolerance of issue 5; the measured
# differences are ~0.1 %.
@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.6, 1.0])
def test_constant_force_undamped_matches_fryba_series(alpha):
    got, t_end = engine_max(alpha)
    t = np.linspace(0.0, t_end, 20001)
    want = V0 * float(np.max(fryba_series(alpha, t)))
    assert got == pytest.approx(want, rel=0.01)


# Damped (zeta = 2 % on every mode): oracle by solve_ivp of the modal equations (modes 1-7; mode 9
# adds < 2e-4 of the static deflection).
@pytest.mark.parametrize("alpha", [0.1, 0.6])
def test_constant_force_damped_matches_modal_integration(alpha):
    got, t_end = engine_max(alpha, 0.02)
    want = modal_ivp(alpha, 0.02, t_end)
    assert got == pytest.approx(want, rel=0.01)


# benchmarks.md sec. 1, max mid-span deflection / (P l^3 / 48 EJ), 40 modes [C]; the table has
# 4 digits and the engine 5 modes: 0.5 % (the bound suggested in benchmarks.md sec. 6).
@pytest.mark.parametrize(
    "alpha, daf, zeta",
    [(0.1, 1.097, 0.0), (0.3, 1.411, 0.0), (0.6, 1.731, 0.0), (0.1, 1.068, 0.02),
     (0.6, 1.684, 0.02)],
)
def test_daf_table(alpha, daf, zeta):
    got, _ = engine_max(alpha, zeta)
    assert got / STATIC == pytest.approx(daf, rel=0.005)


def test_series_oracle_reproduces_daf_table():
    """The oracle itself against the table (and the undamped peak 1.732 at alpha = 0.615)."""
    for alpha, daf in [(0.1, 1.097), (0.3, 1.411), (0.6, 1.731), (0.9, 1.613), (0.615, 1.732)]:
        t = np.linspace(0.0, 1.0 / (2 * F1 * alpha) + 1.0 / F1, 20001)
        assert V0 * np.max(fryba_series(alpha, t)) / STATIC == pytest.approx(daf, abs=1.5e-3)


# ----------------------------------------------------------------------------------------------
# train of equidistant loads: resonance and cancellation (benchmarks.md sec. 3)
# ----------------------------------------------------------------------------------------------
D_LOADS = 20.0  # load spacing d [m]
F_RES = 5.0  # bridge frequency f1 [Hz]
MU_RES = 10000.0


def _load_train(span: float, speed: float, n_loads: int = 10) -> float:
    """Peak |mid-span deflection| (mode 1 only, zeta = 1 %) / first-mode static deflection of
    one load, for n equal loads at spacing d; EJ chosen so that f1 = 5 Hz."""
    ei = (2 * np.pi * F_RES) ** 2 * MU_RES * span**4 / np.pi**4
    sc = {
        "bridge": beam((span,), n_modes=1, damping=0.01, elements=10, EIy=ei, mass=MU_RES),
        "train": [{"speed_kmh": speed * 3.6,
                   "axle_positions_m": [D_LOADS * k for k in range(n_loads)],
                   "axle_loads_N": [1.0e5] * n_loads}],
        # 50 steps per period of the one mode (Newmark period error 0.13 %)
        "analysis": {"interaction": "moving-load", "dimension": "2d", "dt_s": 0.02 / F_RES,
                     "free_vibration_s": 2.0 / F_RES, "approach_m": 0.0},
        "output": {"sections_m": [span / 2], "section_names": ["mid"]},
    }
    res = vbi3d.run(sc)
    assert res.success, res.message
    v0 = 2.0 * 1.0e5 * span**3 / (np.pi**4 * ei)
    return float(np.max(np.abs(res.sections["mid"]["uz"]))) / v0


# Table of benchmarks.md sec. 3 [C] (10 loads, d = 20 m, f1 = 5 Hz, zeta = 1 %, v = f1 d, mode
# 1): 1 % tolerance (the table's 3 digits, the FE mode shape, Newmark's period error;
# measured: within 0.3 %).
RESONANCE_TABLE = {1.0: 10.34, 1.5: 1.48, 2.0: 5.00, 2.5: 2.07, 3.0: 4.20}


def test_resonance_cancellation_table():
    got = {ratio: _load_train(ratio * D_LOADS, F_RES * D_LOADS) for ratio in RESONANCE_TABLE}
    for ratio, want in RESONANCE_TABLE.items():
        assert got[ratio] == pytest.approx(want, rel=0.01), ratio
    # cancellation at L/d = j - 1/2: well below both neighbours
    assert got[1.5] < 0.3 * min(got[1.0], got[2.0])
    assert got[2.5] < 0.5 * min(got[2.0], got[3.0])


@pytest.mark.parametrize("i", [1, 2])
def test_resonance_speed(i):
    """The peak of a speed sweep is at V = f1 d / i (L/d = 1, no cancellation); +-5 % of the
    resonance speed already lowers it clearly (10 loads: a resonance band of about 1/10)."""
    v_res = F_RES * D_LOADS / i
    peaks = [_load_train(D_LOADS, f * v_res) for f in (0.95, 1.0, 1.05)]
    assert peaks[1] > 1.2 * max(peaks[0], peaks[2]), peaks


# ----------------------------------------------------------------------------------------------
# two trains meeting on a double-track bridge
# ----------------------------------------------------------------------------------------------
ECC = 2.5


def _double_track(trains):
    sc = {
        # a box girder: vertical, lateral and torsional modes (4 torsional modes below 60 Hz)
        "bridge": {"max_frequency_hz": 60.0, "damping_ratio": 0.02, "beam": {
            "spans_m": [30.0], "elements_per_span": 12,
            "section": {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 8.0,
                        "Iz_m4": 30.0, "J_m4": 10.0, "mass_kg_per_m": 20000.0,
                        "polar_mass_kgm2_per_m": 3.0e5}}},
        "track": [{"name": "T1", "eccentricity_m": ECC, "height_m": 1.0},
                  {"name": "T2", "eccentricity_m": -ECC, "height_m": 1.0}],
        "train": trains,
        "analysis": {"interaction": "moving-load", "dimension": "3d", "dt_s": 2e-3,
                     "free_vibration_s": 0.3, "approach_m": 5.0},
        "output": {"sections_m": [7.5, 15.0], "section_names": ["quarter", "mid"]},
    }
    res = vbi3d.run(sc)
    assert res.success, res.message
    return res


def _train(track, direction, speed_kmh, entry=0.0):
    return {"track": track, "direction": direction, "speed_kmh": speed_kmh,
            "entry_time_s": entry, "axle_positions_m": [0.0, 2.5, 17.5, 20.0],
            "axle_loads_N": [170e3, 170e3, 150e3, 150e3]}


# superposition and symmetry hold for any time step: a coarse one, warned about, is fine here
@pytest.mark.filterwarnings("ignore:time step")
def test_meeting_trains_superpose():
    """Moving loads are linear: the two-train response is the sum of the single-train ones
    (to round-off; checked on the common time span of the three runs)."""
    a = _train("T1", 1, 250.0)
    b = _train("T2", -1, 180.0, entry=0.1)
    both, only_a, only_b = _double_track([a, b]), _double_track([a]), _double_track([b])
    n = min(len(r.time) for r in (both, only_a, only_b))
    for sec in ("quarter", "mid"):
        for key in ("uz", "rx", "az"):
            total = both.sections[sec][key][:n]
            parts = only_a.sections[sec][key][:n] + only_b.sections[sec][key][:n]
            scale = np.max(np.abs(total))
            assert scale > 0
            np.testing.assert_allclose(total, parts, rtol=0, atol=1e-9 * scale)


@pytest.mark.filterwarnings("ignore:time step")
def test_symmetric_meeting_cancels_midspan_twist():
    """Equal trains entering at the same time from opposite ends on tracks at +e and -e: by
    the symmetry of the simple span the mid-span twists of the two cancel at every instant,
    while one train alone twists the deck, and the vertical deflection doubles."""
    a = _train("T1", 1, 200.0)
    b = _train("T2", -1, 200.0)
    both, alone = _double_track([a, b]), _double_track([a])
    twist_one = np.max(np.abs(alone.sections["mid"]["rx"]))
    assert twist_one > 1e-6
    assert np.max(np.abs(both.sections["mid"]["rx"])) < 1e-9 * twist_one
    n = len(alone.time)
    np.testing.assert_allclose(both.sections["mid"]["uz"][:n], 2 * alone.sections["mid"]["uz"],
                               rtol=0, atol=1e-9 * np.max(np.abs(alone.sections["mid"]["uz"])))
