"""Validation of the coupled (VBI) engine against independent answers.

* Yang-Wu sprung mass crossing a simple beam vs a monolithic ODE (bridge modes + sprung mass)
  integrated with scipy's ``solve_ivp``, and the numbers of benchmarks.md sec. 2;
* iterative vs direct coupling, time-step convergence;
* 2D vs 3D for a symmetric car on a centred smooth track; static twist under an eccentric load
  at crawl speed vs ``FrameBridge.static`` and T L / (4 G J);
* wheel lift over an isolated dip (car27, one-sided Hertz contact).
"""

from __future__ import annotations

import dataclasses
import functools
import inspect

import numpy as np
import pytest
from dips import CosineDip as IsolatedDip
from scipy.integrate import solve_ivp

import vbi3d
from vbi3d.config import load_toml
from vbi3d.scenario import Scenario
from vbi3d.solve.engine import integrate
from vbi3d.solve.result import build_result
from vbi3d.solve.system import TrainRun, build_system
from vbi3d.vehicle import Train, build_vehicle, find_model

# The runs here pick time steps that resolve the modes that matter (mode 1, the vehicle), not the
# highest bridge mode kept, which then acts quasi-statically: the engine's warning is expected.
pytestmark = pytest.mark.filterwarnings("ignore:time step")

# Yang-Wu benchmark (benchmarks.md sec. 2)
L = 25.0
E = 2.943e10
I_Y = 3.81
MU = 2303.0
EI = E * I_Y
M_V = 5750.0
K_V = 1.595e6
G = 9.81  # the sprung-mass model's gravity (its static axle load is 5750 x 9.81)
V = 100.0 / 3.6


def yang_wu(n_modes: int, dt: float, coupling: str = "iterative") -> dict:
    return {
        # lateral, torsional and axial stiffness large: the lowest modes are vertical bending
        "bridge": {"n_modes": n_modes, "damping_ratio": 0.0, "beam": {
            "spans_m": [L], "elements_per_span": 20,
            "section": {"E_Pa": E, "G_Pa": 1.0e13, "A_m2": 1.0e3, "Iy_m4": I_Y, "Iz_m4": 1.0e4,
                        "J_m4": 1.0e3, "mass_kg_per_m": MU, "polar_mass_kgm2_per_m": 1.0}}},
        "train": [{"model": "sprung-mass", "speed_kmh": 100.0}],
        # no approach, no free vibration: the vehicle is on the beam for 0 <= t <= L/V = 0.9 s
        "analysis": {"interaction": "vbi", "dimension": "2d", "dt_s": dt, "coupling": coupling,
                     "free_vibration_s": 0.0, "approach_m": 0.0},
        "output": {"sections_m": [L / 2], "section_names": ["mid"]},
    }


@functools.cache
def run_yang_wu(n_modes: int, dt: float, coupling: str = "iterative"):
    res = vbi3d.run(yang_wu(n_modes, dt, coupling))
    assert res.success, res.message
    acc = next(iter(res.vehicles.values()))["acceleration"]["body.z"]
    return res, res.sections["mid"]["uz"], acc


@functools.cache
def monolithic_oracle(n_modes: int):
    """Max mid-span deflection [m] and max |sprung-mass acceleration| [m/s2] over the crossing.

    Exact sine modes a_j (w = sum a_j sin(j pi x / L)), sprung-mass displacement z from its
    static equilibrium; contact force F = M g - k (z - w(Vt)) (downward on the beam):
        a_j'' + w_j^2 a_j = -(2 / (mu L)) F sin(j pi V t / L),     M z'' = -k (z - w(Vt)).
    """
    j = np.arange(1, n_modes + 1)
    wj = (j * np.pi / L) ** 2 * np.sqrt(EI / MU)
    n = n_modes

    def rhs(t, y):
        a, ad, z, zd = y[:n], y[n:2 * n], y[2 * n], y[2 * n + 1]
        s = np.sin(j * np.pi * V * t / L)
        w = s @ a
        force = M_V * G - K_V * (z - w)
        return np.concatenate([ad, -wj**2 * a - 2.0 / (MU * L) * force * s,
                               [zd, -K_V * (z - w) / M_V]])

    t = np.linspace(0.0, L / V, 4501)
    sol = solve_ivp(rhs, (0.0, L / V), np.zeros(2 * n + 2), method="DOP853", rtol=1e-10,
                    atol=1e-14, t_eval=t)
    a = sol.y[:n]
    s = np.sin(j[:, None] * np.pi * V * t / L)
    w = np.sum(s * a, axis=0)
    z_acc = -K_V * (sol.y[2 * n] - w) / M_V
    return float(-np.min(np.sin(j * np.pi / 2) @ a)), float(np.max(np.abs(z_acc)))


# 3 vertical modes on both sides; dt = 0.5 ms (57 steps per period of mode 1).
# Tolerances of issue 5: 1 % (deflection), 3 % (acceleration); measured ~0.02 % and ~0.01 %.
def test_sprung_mass_matches_monolithic_ode():
    _, uz, acc = run_yang_wu(3, 5e-4)
    want_uz, want_acc = monolithic_oracle(3)
    assert -uz.min() == pytest.approx(want_uz, rel=0.01)
    assert np.abs(acc).max() == pytest.approx(want_acc, rel=0.03)


@pytest.mark.parametrize("n_modes, uz_mm, acc", [(1, 0.16671, 0.0101), (3, 0.16863, 0.0128)])
def test_monolithic_oracle_reproduces_benchmark_table(n_modes, uz_mm, acc):
    """The oracle itself vs benchmarks.md sec. 2 (5 and 3 digits given)."""
    got_uz, got_acc = monolithic_oracle(n_modes)
    assert got_uz * 1e3 == pytest.approx(uz_mm, abs=1e-5)
    assert got_acc == pytest.approx(acc, abs=1e-4)


def test_sprung_mass_benchmark_ten_modes():
    """benchmarks.md sec. 2, 10 modes: 0.16897 mm (0.5 %, the table's 10-mode modal ODE vs
    FE modes and Newmark at 0.5 ms) and 0.0124 m/s2 (3 %, the table gives 3 digits)."""
    res, uz, acc = run_yang_wu(11, 5e-4)  # the 11 lowest modes hold 10 vertical ones
    assert res["bridge/modal/types"].tolist().count("vertical") == 10
    assert -uz.min() * 1e3 == pytest.approx(0.16897, rel=0.005)
    assert res.time[np.argmin(uz)] == pytest.approx(0.442, abs=0.002)
    assert np.abs(acc).max() == pytest.approx(0.0124, rel=0.03)
    # no lift-off: minimum contact force / (M g) = 0.9987 (benchmarks.md sec. 2)
    ratio = res["contact/vertical"][:, 0] / res["contact/static_vertical"][0]
    assert ratio.min() == pytest.approx(0.9987, abs=5e-4)


def test_iterative_and_direct_coupling_agree():
    """Same step equations, solved by Aitken iteration (tolerance 1e-8) or one linear solve:
    the histories agree to 1e-6 of their maxima (issue 5)."""
    it, uz_i, acc_i = run_yang_wu(3, 1e-3, "iterative")
    di, uz_d, acc_d = run_yang_wu(3, 1e-3, "direct")
    assert di["solver/iterations"][1:].max() == 1
    assert it["solver/iterations"][1:].max() > 1
    np.testing.assert_allclose(uz_i, uz_d, rtol=0, atol=1e-6 * np.abs(uz_d).max())
    np.testing.assert_allclose(acc_i, acc_d, rtol=0, atol=1e-6 * np.abs(acc_d).max())
    np.testing.assert_allclose(it["contact/vertical"], di["contact/vertical"], rtol=1e-6)


@functools.cache
def _creep_eccentric(coupling: str, tolerance: float = 1e-8):
    return vbi3d.run({
        "bridge": {"n_modes": 8, "damping_ratio": 0.02, "beam": {
            "spans_m": [24.0], "elements_per_span": 12, "section": BOX}},
        "track": [{"name": "T1", "eccentricity_m": 2.0, "height_m": 1.0, "structure": "none"}],
        "train": [{"model": "ktx-power-car", "speed_kmh": 250.0, "hunting_amplitude_m": 3e-3}],
        "irregularity": {"kind": "fra-psd", "fra_class": 6, "seed": 3},
        "analysis": {"coupling": coupling, "free_vibration_s": 0.1, "approach_m": 21.0,
                     "tolerance": tolerance},
        "output": {"sections_m": [12.0]},
    })


def test_iterative_and_direct_agree_with_creep_contacts_on_an_eccentric_track():
    """A 27-DOF car on Hertz + creep contacts (the creep dampers couple the cars to the rail
    *velocity*, whose sensitivity to q is 2/dt) over an eccentric track with an FRA class 6
    profile and hunting: iteration and direct solve agree to 1e-6 of the largest force
    (measured 8e-10 vertical, 5e-11 lateral)."""
    it, di = _creep_eccentric("iterative"), _creep_eccentric("direct")
    assert di["solver/iterations"][1:].max() == 1 and it["solver/iterations"][1:].max() > 1
    for key in ("contact/vertical", "contact/lateral"):
        scale = np.abs(di[key]).max()
        np.testing.assert_allclose(it[key], di[key], rtol=0, atol=1e-6 * scale)
    assert np.abs(di["contact/lateral"]).max() > 1e3  # the lateral contact is working


@pytest.mark.parametrize("tolerance", [1e-4, 1e-6])
def test_iteration_error_stays_within_the_tolerance(tolerance):
    """The iteration stops on an *estimate* of its error (docs/theory.md sec. 6). The forces of
    a whole run with a loose tolerance, against the exact solution of each step (the direct
    solve), then differ by less than that tolerance times the largest force.  Measured: 4e-5
    at 1e-4 and 4e-8 at 1e-6 vertically, 2e-6 and 1e-9 laterally."""
    it, di = _creep_eccentric("iterative", tolerance), _creep_eccentric("direct")
    for key in ("contact/vertical", "contact/lateral"):
        scale = np.abs(di[key]).max()
        np.testing.assert_allclose(it[key], di[key], rtol=0, atol=tolerance * scale)


def test_error_estimate_of_a_contracting_sequence():
    """For x_k = x* + theta^k e, the change x_k - x_(k-1) times theta / (1 - theta) is the
    error x_k - x* exactly, for fast (1e-3) and slow (0.9) contraction alike; before a
    contraction is known (theta = inf), or when the changes grow, the estimate is the change
    itself."""
    from vbi3d.solve.kernel import error_estimate

    for theta in (1e-3, 0.1, 0.4, 0.9):
        k = 4
        change = theta ** (k - 1) * (1.0 - theta)
        assert error_estimate(change, theta) == pytest.approx(theta**k, rel=1e-12)
    assert error_estimate(1e-5, np.inf) == 1e-5
    assert error_estimate(1e-5, 2.0) == 1e-5


def test_halving_the_time_step_changes_maxima_little():
    """dt = 1 ms -> 0.5 ms: maxima of mid-span deflection and sprung-mass acceleration change
    by < 0.5 % (issue 5)."""
    _, uz1, acc1 = run_yang_wu(3, 1e-3)
    _, uz2, acc2 = run_yang_wu(3, 5e-4)
    assert uz1.min() == pytest.approx(uz2.min(), rel=0.005)
    assert np.abs(acc1).max() == pytest.approx(np.abs(acc2).max(), rel=0.005)


# ----------------------------------------------------------------------------------------------
# 2D vs 3D, eccentric track
# ----------------------------------------------------------------------------------------------
BOX = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 8.0, "Iz_m4": 30.0, "J_m4": 10.0,
       "mass_kg_per_m": 20000.0, "polar_mass_kgm2_per_m": 3.0e5}


def test_2d_and_3d_agree_for_a_symmetric_car_on_a_centred_track():
    """ICE-3 trailer car (car15), smooth centred track: the 3D run excites no lateral or
    torsional mode and gives the 2D vertical response (to the iteration tolerance; 1e-6)."""
    out = {}
    for dim in ("2d", "3d"):
        sc = {"bridge": {"max_frequency_hz": 40.0, "damping_ratio": 0.02, "beam": {
                  "spans_m": [30.0], "elements_per_span": 12, "section": BOX}},
              "train": [{"model": "ice3-trailer-car", "speed_kmh": 250.0}],
              "analysis": {"interaction": "vbi", "dimension": dim, "dt_s": 2e-3,
                           "free_vibration_s": 0.2, "approach_m": 5.0},
              "output": {"sections_m": [15.0], "section_names": ["mid"]}}
        res = vbi3d.run(sc)
        assert res.success, res.message
        out[dim] = res
    r2, r3 = out["2d"], out["3d"]
    assert set(r3["bridge/modal/types"]) >= {"vertical", "lateral", "torsional"}
    uz2, uz3 = r2.sections["mid"]["uz"], r3.sections["mid"]["uz"]
    np.testing.assert_allclose(uz3, uz2, rtol=0, atol=1e-6 * np.abs(uz2).max())
    assert np.abs(r3.sections["mid"]["rx"]).max() < 1e-12
    assert np.abs(r3.sections["mid"]["uy"]).max() < 1e-12
    a2 = next(iter(r2.vehicles.values()))["acceleration"]
    a3 = next(iter(r3.vehicles.values()))["acceleration"]
    for dof in ("body.z", "body.pitch", "bogie1.z", "bogie2.pitch"):
        np.testing.assert_allclose(a3[dof], a2[dof], rtol=0, atol=1e-6 * np.abs(a2[dof]).max())
    # the 2D wheel load is the sum of the left and right wheels of the axle
    q3 = r3["contact/vertical"]
    np.testing.assert_allclose(q3[:, 0::2] + q3[:, 1::2], r2["contact/vertical"], rtol=1e-6)


def test_eccentric_loads_at_crawl_speed_give_the_static_twist():
    """Two axles on a track at e = 2 m, 1 m/s over a 10 m span (alpha = v/(2 f1 L) ~ 0.003):
    mid-span twist and deflection when the axles straddle mid-span equal FrameBridge.static
    under the axle loads and their moments -P e (all vertical and torsional modes of the
    4-element frame are kept, so the modal static solution is the FE one); 0.5 % covers the
    dynamic increment of order alpha.  One load (the front axle at a = 2 m, the rear one still
    off the span): torque T = -P e at a twists mid-span by T a / (2 G J) (closed form for a bar
    fixed in torsion at both ends; exact at the nodes of linear torsion elements)."""
    span, e, P, GJ = 10.0, 2.0, 1.0e5, 1.5e10 * 0.5
    sc = Scenario.from_dict({
        "bridge": {"max_frequency_hz": 1.0e6, "mode_types": ["vertical", "torsional"],
                   "damping_ratio": 0.05, "beam": {
                       "spans_m": [span], "elements_per_span": 4,
                       "section": dict(BOX, Iy_m4=2.0, J_m4=0.5, mass_kg_per_m=1.0e4,
                                       polar_mass_kgm2_per_m=5.0e4)}},
        "track": [{"name": "T1", "eccentricity_m": e, "height_m": 0.5}],
        "train": [{"speed_kmh": 3.6, "axle_positions_m": [0.0, 2.5], "axle_loads_N": [P, P]}],
        "analysis": {"interaction": "moving-load", "dimension": "3d", "dt_s": 0.05,
                     "free_vibration_s": 0.0, "approach_m": 0.0},
        "output": {"sections_m": [span / 2], "section_names": ["mid"]},
    })
    res = vbi3d.run(sc)
    assert res.success, res.message
    frame = sc.bridge.frame
    node = int(np.argmin(np.abs(frame.x - span / 2)))
    x_axles = res["contact/x"][:, [0, 2]]  # left wheel of each axle (3D: two wheels per axle)
    for front in (2.0, span / 2, span / 2 + 1.25):
        i = int(np.argmin(np.abs(x_axles[:, 0] - front)))
        assert x_axles[i, 0] == pytest.approx(front, abs=1e-9)
        load = sum(frame.point_load(x, Fz=-P, Mx=-P * e) for x in x_axles[i] if 0 <= x <= span)
        u = frame.static(load)
        assert res.sections["mid"]["rx"][i] == pytest.approx(u[6 * node + 3], rel=0.005)
        assert res.sections["mid"]["uz"][i] == pytest.approx(u[6 * node + 2], rel=0.005)
        if front == 2.0:
            assert res.sections["mid"]["rx"][i] == pytest.approx(-P * e * front / (2 * GJ),
                                                                 rel=0.005)


# ----------------------------------------------------------------------------------------------
# wheel lift
# ----------------------------------------------------------------------------------------------


SPEED_LIFT = 200.0 / 3.6


@functools.cache
def _car27(contact_model: str = "nonlinear"):
    """The ICE-3 trailer car's data on the 27-DOF template (wheelsets on one-sided Hertz
    contacts: nonlinear with saturated creep and flanges, or linearised at the static load)."""
    params = dict(load_toml(find_model("ice3-trailer-car"))["parameters"],
                  contact_model=contact_model)
    return build_vehicle("car27", params, dimension="3d", name=f"ice3-27-{contact_model}")


def _over_dip(depth: float, contact_damping: float = 0.0, reference_loop: bool = False,
              dt: float = 2e-4, hunting: float = 0.0, contact_model: str = "nonlinear"):
    sc = Scenario.from_dict({
        "bridge": {"max_frequency_hz": 40.0, "damping_ratio": 0.02, "beam": {
            "spans_m": [15.0], "elements_per_span": 8, "section": dict(BOX, Iy_m4=4.0)}},
        "train": [{"speed_kmh": 200.0, "axle_positions_m": [0.0], "axle_loads_N": [1.0]}],
        # 0.2 ms: about 30 steps per period of the wheelsets on their Hertz springs (~170 Hz)
        "analysis": {"interaction": "vbi", "dimension": "3d", "dt_s": dt,
                     "free_vibration_s": 0.0, "approach_m": 2.0},
        "output": {"sections_m": [7.5], "section_names": ["mid"]},
    })
    track = dataclasses.replace(sc.tracks[0], irregularity=IsolatedDip(5.0, 2.0, depth))
    car = _car27(contact_model)
    if contact_damping:
        params = dict(load_toml(find_model("ice3-trailer-car"))["parameters"],
                      contact_c_Ns_m=contact_damping)
        car = build_vehicle("car27", params, dimension="3d", name="ice3-27-damped")
    run = TrainRun(train=Train("car27", (car,)), track=track.name, speed=SPEED_LIFT, name="t",
                   hunting_amplitude=hunting, hunting_wavelength=3.0)
    sc = dataclasses.replace(sc, tracks=(track,), runs=(run,))
    if reference_loop:
        # the reference NumPy loop of engine.py (the compiled kernel, where there is one, is
        # meant to mirror it)
        system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
        kw = {"compiled": False} if "compiled" in inspect.signature(integrate).parameters else {}
        res = build_result(system, integrate(system, **kw), sc)
    else:
        res = vbi3d.run(sc)
    assert res.success, res.message
    return res


@pytest.mark.parametrize("contact_model", ["linear", "nonlinear"])
@pytest.mark.parametrize("reference_loop", [False, True])
def test_lifted_wheel_carries_no_lateral_creep_force(reference_loop, contact_model):
    """With the rails swaying (kinematic hunting, 2 mm over 3 m) the creep contacts carry
    lateral force, except at a wheel that has lifted: no normal load, no creep force.  On the
    nonlinear contact a lifted wheel may still bear on its flange: the statement holds where
    the wheel is within the flangeway clearance of the rail.  The nonlinear law lifts the wheel
    itself, taking its linear contact's forces away within Newton's tolerance (1e-10 of the
    wheel load): zero to 1e-9 of the static wheel load."""
    res = _over_dip(0.010, hunting=2e-3, reference_loop=reference_loop,
                    contact_model=contact_model)
    lifted = res["contact/lifted"]
    wheels = [str(n) for n in res["contact/wheel_names"]]
    lateral = {str(n): j for j, n in enumerate(res["contact/lateral_names"])}
    cols = [lateral[n[:-2] + ".y"] for n in wheels]
    y = res["contact/lateral"][:, cols]
    assert lifted.any() and np.abs(y[~lifted]).max() > 1e3
    free = lifted
    if contact_model == "nonlinear":
        clearance = next(c for c in _car27(contact_model).contacts
                         if c.direction == "y").flange_clearance
        assert clearance > 0.0
        free = lifted & (np.abs(res["contact/lateral_gap"][:, cols]) < clearance)
        assert free.sum() > 0.5 * lifted.sum()
    zero = 1e-9 * res["contact/static_vertical"].max()
    assert np.abs(y[free]).max() <= zero and np.abs(res["contact/vertical"][free]).max() <= zero


def test_wheel_lifts_over_a_deep_dip():
    """A 10 mm dip 2 m long at 200 km/h asks the rail to accelerate downwards at
    V^2 (D/2) (2 pi / lam)^2 = 152 m/s2 at its start, while a free wheelset can only fall at
    Q_axle / m_wheelset = 65 m/s2: the wheels lift, the result says so, and the contact force
    is zero while a wheel is lifted (to 1e-9 of the static load: the nonlinear law lifts the
    wheel itself, within Newton's tolerance) and never tensile."""
    car = _car27()
    res = _over_dip(0.010)
    lifted = res["contact/lifted"]
    q = res["contact/vertical"]
    q0 = res["contact/static_vertical"]
    x = res["contact/x"]
    gap = res["contact/gap"]
    assert lifted.any(axis=0).all()  # every wheel of the car lifts
    assert np.abs(q[lifted]).max() <= 1e-9 * q0.max()
    assert q.min() >= -1e-9 * q0.max()
    assert np.all(gap[lifted] >= 0.0)  # lifted: the wheel is above the rail
    # each wheel first lifts in the falling half of the dip (where the rail's downward
    # acceleration is largest)
    first = np.argmax(lifted, axis=0)
    assert np.all(x[first, np.arange(x.shape[1])] >= 5.0)
    assert np.all(x[first, np.arange(x.shape[1])] <= 6.0)  # in the dip's falling half
    # while both wheels of axle 1 are off, wheelset 1 falls at Q_axle / m_w (the change of the
    # primary spring forces over the lift height is a few %: 5 %)
    both = lifted[:, 0] & lifted[:, 1]
    a_ws = next(iter(res.vehicles.values()))["acceleration"]["ws1.z"][both]
    q_axle = car.static_axle_loads()[0]
    assert np.median(a_ws) == pytest.approx(-q_axle / 2400.0, rel=0.05)
    summary = res.summary()
    assert summary["wheel_lift_steps"] > 0
    assert summary["max_lift_m"] > 0.0
    assert summary["min_wheel_load_ratio"] == pytest.approx(0.0, abs=1e-9)


def test_no_lift_over_a_shallow_dip():
    """2 mm (rail acceleration 30 m/s2 < 65 m/s2): the wheels stay on the rail."""
    res = _over_dip(0.002)
    assert not res["contact/lifted"].any()
    assert res["contact/vertical"].min() > 0.0
    assert res.summary()["wheel_lift_steps"] == 0


def test_damped_contact_lifts_and_lands_without_chatter():
    """With wheel-rail damping (2e4 N s/m per wheel) a wheel below the rail but leaving it fast
    is pulled by its contact: it must stay open rather than be closed (gap < 0) and opened
    (tension) over and over -- that stopped the run with "contact set did not settle" before
    the fix in contact_set.update_contacts.  The run finishes, the wheels lift and land, and the
    contact force is zero while lifted and never tensile."""
    res = _over_dip(0.010, contact_damping=2.0e4, reference_loop=True, dt=5e-4)
    lifted = res["contact/lifted"]
    q = res["contact/vertical"]
    assert lifted.any(axis=0).all()
    assert (~lifted[-1]).any() or (np.diff(lifted.astype(int), axis=0) < 0).any()  # landings
    assert np.all(q[lifted] == 0.0)
    assert q.min() >= -1e-9 * res["contact/static_vertical"].max()


# ----------------------------------------------------------------------------------------------
# lateral creep contact
# ----------------------------------------------------------------------------------------------
class LateralWave:
    """Both rails displaced laterally by A sin(2 pi x / lam) (irregularity contract)."""

    is_zero = False

    def __init__(self, amplitude: float, wavelength: float):
        self.amplitude, self.wavelength = amplitude, wavelength

    def rails(self, x):
        x = np.asarray(x, dtype=float)
        k = 2 * np.pi / self.wavelength
        y, dy = self.amplitude * np.sin(k * x), self.amplitude * k * np.cos(k * x)
        zero = np.zeros_like(x)
        return np.stack([zero, zero, y, y]), np.stack([zero, zero, dy, dy])


def test_wheelset_on_creep_contacts_filters_a_lateral_wave_as_its_transfer_function():
    """A free wheelset (mass m, lateral y on two creep contacts: damper c = 2 f22 / V and
    gravitational stiffness k, vertical z on Hertz springs) rolls over a lateral rail wave
    A sin(omega t).  In steady state its relative displacement y_w - y_r has the amplitude
    A m omega^2 / |k - m omega^2 + i c omega| and the lateral force on the rail the amplitude
    A m omega^2 |k + i c omega| / |k - m omega^2 + i c omega| (one-DOF closed form).  Here
    omega = 2 pi 50 Hz, so that c omega and m omega^2 are alike and the wheelset follows only
    0.65 of the wave.  Tolerance 1 % (measured 0.02 %): 80 steps per period (Newmark's period
    error 0.05 %), a stiff bridge (static lateral deflection under the 96 kN force amplitude
    3e-4 of A), the fit over whole periods of the last 0.3 s."""
    from vbi3d.vehicle.multibody import Assembly

    m, f22, b0, A, lam, V = 1500.0, 1.0e7, 0.75, 1.0e-3, 1.0, 50.0
    asm = Assembly(dimension="3d")
    ws = asm.add_wheelset("ws", x=0.0, mass=m, b0=b0, follow_rail=False, dofs=("y", "z"))
    q0 = 0.5 * m * 9.81
    kg = q0 * 0.05 / b0  # per wheel
    for side, s in (("left", 1.0), ("right", -1.0)):
        at = asm.point(ws, (0.0, s * b0, 0.0))
        asm.contact(at, 0, side, "z", k=1.0e9)
        asm.contact(at, 0, side, "y", k=kg, creep=f22, one_sided=False)
    wheelset = asm.assemble(name="ws", length=1.0, front_x=0.5)
    sc = Scenario.from_dict({
        "bridge": {"n_modes": 4, "damping_ratio": 0.02, "beam": {
            "spans_m": [10.0], "elements_per_span": 8,
            "section": dict(BOX, Iy_m4=20.0, Iz_m4=200.0, J_m4=50.0)}},
        "train": [{"speed_kmh": 180.0, "axle_positions_m": [0.0], "axle_loads_N": [1.0]}],
        "analysis": {"interaction": "vbi", "dimension": "3d", "dt_s": 2.5e-4,
                     "free_vibration_s": 0.0, "approach_m": 40.0},
        "output": {"sections_m": [5.0]},
    })
    track = dataclasses.replace(sc.tracks[0], irregularity=LateralWave(A, lam))
    run = TrainRun(train=Train("ws", (wheelset,)), track=track.name, speed=V, name="t")
    res = vbi3d.run(dataclasses.replace(sc, tracks=(track,), runs=(run,)))
    assert res.success, res.message
    t = res.time
    gap = res["contact/lateral_gap"][:, 0]
    force = res["contact/lateral"].sum(axis=1)
    w, c, k = 2 * np.pi * V / lam, 2 * f22 / V, 2 * kg
    tail = t > t[-1] - 0.3
    basis = np.column_stack([np.sin(w * t[tail]), np.cos(w * t[tail]), np.ones(tail.sum())])

    def amplitude(signal):
        coef, *_ = np.linalg.lstsq(basis, signal[tail], rcond=None)
        return np.hypot(coef[0], coef[1])

    den = abs(k - m * w**2 + 1j * c * w)
    assert amplitude(gap) == pytest.approx(A * m * w**2 / den, rel=0.01)
    assert amplitude(force) == pytest.approx(A * m * w**2 * abs(k + 1j * c * w) / den, rel=0.01)
    assert 0.6 < abs(k + 1j * c * w) / den < 0.7
