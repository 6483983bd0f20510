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
