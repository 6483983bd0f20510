"""The nonlinear wheel-rail contact acts on track structures (rails on pads, sleepers, ballast).

A car with wheelset DOFs (the KTX power car, 27 DOFs, nonlinear contact by default) runs on
the Zhai et al. (2004) ballasted track over a 16 m deck, 0.08 s at 250 km/h (the wheels cross
the embankment onto the deck).  Independent answers:

* Hertz (Johnson 1985, sec. 4.2): the tread force P and the compression delta of every closed
  wheel satisfy P = (delta / G)^(3/2) at every step, the static start included, where the rails
  are deflected under the wheels.  The linear spring of the condensed matrices, the tangent at
  the static load Q0, would give delta = (2/3) G Q0^(2/3) there: a third less.  Tolerance
  1e-6 Q0: the law is solved to 1e-10 of the largest static wheel load, and the state written
  is the full step's solution, which differs from the law's by the rail receptance's truncation
  (1e-11 of its value at the load).  The car has no contact damping, so the tread force is the
  Hertz force alone;
* statics: the static wheel loads add up to the car's weight;
* Newton's Jacobian (the unit's response with its rails free within the step): with one car it
  is the step's exact response to the corrections (the step is linear in them), so the first
  pass's Newton solution meets the law at the solved state and a second pass only confirms it:
  at most two passes per step, lifts and landings included (with the rails held the dip took
  3 to 15);
* a lifted wheel carries no force: over a 10 mm dip the wheels lift and land; while lifted,
  vertical and lateral forces are exactly zero (the flanges stay far from the rail: the
  lateral play stays below the flangeway clearance), and no wheel load is ever tensile;
* the passes' end: three cars over a 40 m deck (two on it at once, 0.4 s) couple through the
  deck, and a step's passes stop where the deck's and the track's answer to the last changes
  would be within the tolerances (``accept_law_change``); the forces then stay within the
  tolerance asked of the coupling (1e-8 of the wheel load; measured 2e-10) of those solved
  to 1e-12, whose passes go on until every residual is within it;
* creep saturation (Shen, Hedrick & Elkins 1983): with the rails swayed by a 10 mm kinematic
  hunting over 4 m, the lateral force of a wheel within its flangeway clearance stays below
  mu Q plus the gravitational stiffness's share k_g |y| (k_g = Q0 lambda / b0, a linear spring
  of the contact, not a creep force), and reaches it; past the clearance the flange carries
  more (|Y| > mu Q), which the tread alone could not.
"""

import copy
import dataclasses

import numpy as np
import pytest
from dips import CosineDip as Dip

from vbi3d.scenario import Scenario
from vbi3d.solve.engine import integrate
from vbi3d.solve.system import build_system
from vbi3d.vehicle.train import Train

BOX = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 2.0, "Iz_m4": 30.0, "J_m4": 3.0,
       "mass_kg_per_m": 1.5e4, "polar_mass_kgm2_per_m": 1e5}
BASE = {
    "bridge": {"n_modes": 8, "damping_ratio": 0.02,
               "beam": {"spans_m": [16.0], "elements_per_span": 8, "section": BOX}},
    "track": [{"name": "T1", "structure": "zhai-2004-ballasted", "eccentricity_m": 2.0,
               "height_m": 1.0}],
    "train": [{"model": "ktx-power-car", "speed_kmh": 250.0}],
    "analysis": {"dimension": "3d", "dt_s": 2e-4, "approach_m": 4.0, "free_vibration_s": 0.0},
}
N_STEPS = 400


def _run(irregularity=None, dip=None, cars=1, analysis=None, span_m=16.0, steps=N_STEPS,
         **train):
    data = copy.deepcopy(BASE)
    if irregularity:
        data["irregularity"] = irregularity
    data["analysis"].update(analysis or {})
    data["bridge"]["beam"]["spans_m"] = [span_m]
    data["train"][0].update(train)
    sc = Scenario.from_dict(data)
    if dip is not None:
        sc = dataclasses.replace(sc, tracks=(dataclasses.replace(sc.tracks[0],
                                                                 irregularity=Dip(*dip)),))
    if cars > 1:
        run = sc.runs[0]
        train = Train("t", run.train.units * cars)
        sc = dataclasses.replace(sc, runs=(dataclasses.replace(run, train=train),))
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    assert system.structure is not None
    system.time, system.x = system.time[:steps], system.x[:steps]
    system.irr = tuple(a[:steps] for a in system.irr)
    h = integrate(system)
    assert h.status == "finished", h.message
    return system, h


def _wheels(system, h):
    """Per wheel: (contact z, Q (n,), Y (n,), lateral gap (n,), vertical gap (n,)), the gaps
    from the state (step 0 included)."""
    unit = system.units[0]
    model = unit.model
    names = list(model.rail_names)
    out = []
    for c in model.contacts:
        if c.direction != "z":
            continue
        iz = unit.inputs[names.index(c.rail)]
        iy = unit.inputs[names.index(c.rail[:-1] + "y")]
        full = np.hstack([h.u[:, unit.dofs], h.rail[:, unit.inputs]])
        cy = next(d for d in model.contacts if d.rail == c.rail[:-1] + "y")
        out.append((c, cy, -h.P[:, iz], h.P[:, iy], full @ cy.w, full @ c.w))
    return out


@pytest.fixture(scope="module")
def rough():
    return _run({"kind": "fra-psd", "fra_class": 5, "seed": 2})


def test_hertz_force_of_every_closed_wheel_on_the_track(rough):
    system, h = rough
    q0 = max(-system.units[0].model.static_rail_forces().min(), 1.0)
    wheels = _wheels(system, h)
    for c, _, Q, _, _, gz in wheels:
        assert c.hertz_G > 0.0 and c.c == 0.0
        closed = gz < 0.0
        assert closed.all()  # (the rough track lifts no wheel at this speed)
        np.testing.assert_allclose(Q, (-gz / c.hertz_G) ** 1.5, rtol=0, atol=1e-6 * q0)
        # at rest on a deflected track: delta = G Q^(2/3), not the tangent's 2/3 of it
        assert -gz[0] == pytest.approx(c.hertz_G * Q[0] ** (2.0 / 3.0), rel=1e-8)
        assert h.rail[0, system.units[0].inputs].min() < -2e-4  # rails down > 0.2 mm
    assert h.iterations[1:].max() <= 2
    # the loads vary on the rough track (the law is tested beyond the static point)
    assert max(np.ptp(Q) for _, _, Q, *_ in wheels) > 0.1 * q0


def test_static_wheel_loads_carry_the_car(rough):
    system, h = rough
    model = system.units[0].model
    weight = model.static_axle_loads().sum()  # rails fixed: the car's weight
    total = sum(Q[0] for _, _, Q, *_ in _wheels(system, h))
    assert total == pytest.approx(weight, rel=1e-9)


def test_lifted_wheel_carries_no_force():
    system, h = _run(dip=(-2.0, 2.0, 0.010), speed_kmh=250.0)
    wheels = _wheels(system, h)
    lifted_any = landed = False
    for c, cy, Q, Y, gy, gz in wheels:
        i = system.units[0].inputs[list(system.units[0].model.rail_names).index(c.rail)]
        lifted = h.lifted[:, i]
        lifted_any |= lifted.any()
        assert np.abs(gy).max() < cy.flange_clearance  # the flanges stay off
        # (the law lifts the wheel itself: its forces go within Newton's tolerance, 1e-10 of
        # the wheel load)
        zero = 1e-9 * Q.max()
        assert np.abs(Q[lifted]).max(initial=0.0) <= zero
        assert np.abs(Y[lifted]).max(initial=0.0) <= zero
        assert np.all(gz[lifted] >= 0.0)  # above the rail
        assert Q.min() >= -zero
        landed |= (np.diff(lifted.astype(int)) < 0).any()
    assert lifted_any and landed
    assert h.iterations[1:].max() <= 2


def test_creep_saturates_at_mu_q_and_the_flange_takes_more():
    system, h = _run(hunting_amplitude_m=0.010, hunting_wavelength_m=4.0)
    ratios, beyond = [], []
    for _, cy, Q, Y, gy, gz in _wheels(system, h):
        mu, e0 = cy.friction, cy.flange_clearance
        assert mu > 0.0 and e0 > 0.0 and cy.flange_k > 0.0
        # the flange face, at flange_angle, meets the rail a little before |y| = e0 when the
        # wheel is pressed into the rail (gz < 0): the law's own engagement test
        tread = np.abs(gy) < e0 + gz / np.tan(cy.flange_angle)
        bound = mu * Q[tread] + cy.k * np.abs(gy[tread])  # (cy.k: the gravitational stiffness)
        assert np.all(np.abs(Y[tread]) <= bound + 1e-6 * Q.max())
        ratios.append((np.abs(Y[tread]) / bound).max())
        beyond.append((np.abs(Y[~tread]) / (mu * Q[~tread])).max(initial=0.0))
    assert h.iterations[1:].max() <= 2
    assert max(ratios) > 0.99  # saturated
    assert max(beyond) > 1.5  # the flanges bear


def test_passes_end_within_the_tolerance_with_coupled_units():
    rough = {"kind": "fra-psd", "fra_class": 5, "seed": 2}
    case = dict(cars=3, span_m=40.0, steps=1000)
    system, h = _run(rough, analysis={"dt_s": 4e-4}, **case)
    _, tight = _run(rough, analysis={"dt_s": 4e-4, "tolerance": 1e-12}, **case)
    q0 = max(-system.units[0].model.static_rail_forces().min(), 1.0)
    assert system.analysis.tolerance == 1e-8
    assert h.iterations[1:].max() >= 3  # (units that couple: a pass beyond the second)
    assert (h.iterations[1:] < tight.iterations[1:]).any()
    np.testing.assert_allclose(h.P, tight.P, rtol=0, atol=1e-8 * q0)
    np.testing.assert_allclose(h.u, tight.u, rtol=0, atol=1e-8 * np.abs(tight.u).max())
