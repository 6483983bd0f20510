"""A wheel that leaves the rail, two ways (vbi3d.solve.contact_law, "Lifting").

Where the nonlinear contact law observes every force of a wheel's linear contact, the law
lifts the wheel within the step: its correction takes those forces away where the normal
force would not press, and the contact stays closed in the condensed matrices.  Otherwise the
loops condense the lifted wheel's contacts out and redo the step.  The two solve the same
equations (the contact force max(0, Hertz - damper) at the end of each step), so on a run whose
wheels lift hundreds of times they must give the same histories; the law's way is tested
against the condensing one here, in every loop, with the law's own lifting switched off by
``wheels.LAW_LIFTS``.
"""

from __future__ import annotations

import numpy as np
import pytest

from vbi3d.scenario import Scenario
from vbi3d.solve import contact_law as law
from vbi3d.solve import wheels
from vbi3d.solve.engine import integrate
from vbi3d.solve.system import build_system

BOX = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 6.0, "Iy_m4": 1.04, "Iz_m4": 19.6,
       "J_m4": 4.67, "mass_kg_per_m": 15000.0, "polar_mass_kgm2_per_m": 1.35e5}


def rough(structure, steps, model="ktx-power-car", yaw=False):
    """A car (the KTX power car; ``yaw``: its wheelsets yaw, with Kalker's rolling and spin
    creep) at 150 km/h over a 24 m span on the FRA class 6 semi-periodic profile with its
    sleeper-step harmonics: the wheels lift in most steps."""
    sc = Scenario.from_dict({
        "bridge": {"n_modes": 6, "damping_ratio": 0.02,
                   "beam": {"spans_m": [24.0], "elements_per_span": 8, "section": BOX}},
        "track": [{"name": "T1", "structure": structure}],
        "train": [{"model": model, "track": "T1", "speed_kmh": 150.0,
                   "parameters": {"wheelsets": "dofs", "wheelset_yaw": yaw}}],
        "irregularity": {"kind": "fra-semi-periodic", "fra_class": 6, "seed": 1,
                         "n_sleeper": 2},
        "analysis": {"dimension": "3d", "dt_s": 2e-4, "free_vibration_s": 0.0,
                     "approach_m": 2.0},
        "output": {"sections_m": [12.0]},
    })
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    system.time, system.x = system.time[:steps], system.x[:steps]
    system.irr = tuple(a[:steps] for a in system.irr)
    return system


@pytest.fixture
def condensed_lifts(monkeypatch):
    """Wheel laws that leave lifting to the loops' condensation (``wheels.LAW_LIFTS``)."""
    monkeypatch.setattr(wheels, "LAW_LIFTS", False)


@pytest.mark.parametrize("yaw", [False, True])
def test_the_law_lifts_every_wheel_of_the_car(yaw):
    """Every wheel of the car, with or without yawing wheelsets: each rolling creep term is
    observed, the spin moments as forces along the longitudinal row (whose generalised force
    is the wheelset's yaw over the wheel's lever)."""
    system = rough("none", 2, yaw=yaw)
    model = system.units[0].model
    assert (len(model.rolling) > 0) == yaw
    laws = wheels.wheel_laws(model)
    vertical = {j for j, c in enumerate(model.contacts) if c.direction == "z"}
    assert laws.separated == vertical and len(vertical) == 8
    assert (laws.par[:, law.PAR_SEPARATES] == 1.0).all()
    assert (np.abs(laws.Ov[law.OBS_SPIN::law.N_OBS]).max(axis=1) > 0).all() == yaw
    lateral = [c.k for c in model.contacts if c.direction == "y"]
    assert np.array_equal(laws.par[:, law.PAR_KY], lateral) and min(lateral) > 0.0


def test_a_lifted_wheel_carries_nothing():
    """The law's correction of a wheel above the rail is minus its linear contact's forces
    (normal spring and damper, lateral spring, creep, spin moment), with or without friction;
    pressed, it is the law's of a wheel that does not separate (Hertz minus the linear spring,
    the creep saturated, the spin moment linear)."""
    kz, cz, ky = 1.3e9, 2.0e4, 5.0e3
    for mu in (0.0, 0.3):
        par = np.zeros((1, law.N_PAR))
        par[0, [law.PAR_KZ, law.PAR_CZ, law.PAR_G, law.PAR_MU, law.PAR_KY,
                law.PAR_SEPARATES]] = kz, cz, 4.5e-8, mu, ky, 1.0
        c, J = np.zeros(law.N_CORR), np.zeros((law.N_CORR, law.N_OBS))
        gz, rz, gy, fx, fy, spin = 2e-4, -0.01, 1e-3, 300.0, -800.0, 150.0  # above the rail
        law.wheel_law(np.array([gz, rz, gy, fx, fy, spin]), par[0], True, c, J)
        linear_z = -kz * gz - cz * rz  # the linear contact's forces on the wheel
        linear_y = -ky * gy + fy
        assert c[law.CORR_Z] == pytest.approx(-linear_z, rel=1e-14)
        assert c[law.CORR_Y] == pytest.approx(-linear_y, rel=1e-14)
        assert c[law.CORR_X] == pytest.approx(-fx - spin, rel=1e-14)
        assert law.lifted_by_law(gz, rz, kz, cz, 4.5e-8)
        pressed = np.array([-1e-4, 0.0, gy, fx, fy, spin])
        law.wheel_law(pressed, par[0], True, c, J)
        par[0, law.PAR_SEPARATES] = 0.0
        c2 = np.zeros(law.N_CORR)
        law.wheel_law(pressed, par[0], True, c2, J)
        np.testing.assert_array_equal(c, c2)
        assert not law.lifted_by_law(-1e-4, 0.0, kz, cz, 4.5e-8)


@pytest.mark.parametrize("structure, compiled, steps, yaw", [
    ("none", True, 900, False), ("none", False, 900, False), ("none", True, 900, True),
    ("zhai-2004-ballasted", True, 2500, False), ("zhai-2004-ballasted", True, 2500, True)])
def test_lifting_by_the_law_is_lifting_by_condensation(structure, compiled, steps, yaw,
                                                       request):
    """The same rough run, the law lifting the wheels and the loops condensing them open:
    the same lifted samples (65 changes of the lifted set in 900 steps on point contacts, 475
    in 2,500 on the track), and the same histories.  The two stop Newton's method at the law's
    tolerance (1e-10 of the wheel load) in different states, which a lift-heavy run on point
    contacts amplifies about tenfold every 100 steps: within 900 steps to 1.5e-5 of the
    largest force and 1.5e-7 of the largest motion (the tolerances below allow 3x that; from
    ~1,000 steps on the two runs part, as any two round-offs of this run would).  The track
    structure filters the wheels' short waves: 3e-9 after 2,500 steps.  The same with yawing
    wheelsets (their rolling and spin creep cancelled by the law, or condensed out).  On the
    track only the compiled loop: the NumPy one is held to it in test_track_kernel.py."""
    by_law = integrate(rough(structure, steps, yaw=yaw), compiled=compiled)
    request.getfixturevalue("condensed_lifts")
    condensed = integrate(rough(structure, steps, yaw=yaw), compiled=compiled)
    assert by_law.status == condensed.status == "finished"
    changes = (np.diff(by_law.lifted.astype(int), axis=0) != 0).any(axis=1).sum()
    assert changes > 50 and by_law.lifted.any(axis=1).sum() > 350
    np.testing.assert_array_equal(by_law.lifted, condensed.lifted)
    loose = 1.0 if structure == "none" else 1e-3
    for name, tol in (("P", 5e-5), ("gap", 2e-5), ("u", 5e-7), ("q", 5e-7)):
        x, y = getattr(by_law, name), getattr(condensed, name)
        assert np.abs(x - y).max() <= loose * tol * np.abs(y).max(), name


@pytest.mark.parametrize("structure", ["none", "zhai-2004-ballasted"])
def test_wheels_the_law_lifts_are_never_condensed(structure, monkeypatch, request):
    """The compiled loops leave a wheel the law lifts closed in its unit's matrices: no
    condensation, no step redone, whatever lifts; condensing, the same run changes the set
    hundreds of times."""
    from vbi3d.solve import system as system_module

    calls = []
    condense = system_module.condense
    monkeypatch.setattr(system_module, "condense",
                        lambda *a, **k: calls.append(a[-1]) or condense(*a, **k))
    system = rough(structure, 2500)
    calls.clear()  # (the all-closed sets of the build)
    h = integrate(system, compiled=True)
    assert h.lifted.any(axis=1).sum() > 350 and calls == []
    request.getfixturevalue("condensed_lifts")
    integrate(rough(structure, 2500), compiled=True)
    assert len(calls) > 100


def test_a_wheel_the_law_lifts_is_written_with_no_load():
    """Results and checks read a lifted wheel's load as zero, as when it is condensed open:
    the law leaves its residual (1e-10 of the wheel load) on it, which the results write as 0,
    so no wheel load is in tension and the summary's smallest Q/Q0 is 0, not -1e-13."""
    from vbi3d.post.checks import check_result
    from vbi3d.solve.result import build_result

    system = rough("none", 900)
    r = build_result(system, integrate(system, compiled=True))
    q, lifted = r["contact/vertical"], r["contact/lifted"]
    assert lifted.sum() > 350 and (q[lifted] == 0.0).mean() > 0.9
    assert q.min() == 0.0 and r.summary()["min_wheel_load_ratio"] == 0.0
    rows = {row.name: row for row in check_result(r).rows}
    assert rows["wheel load in tension (lift)"].passed
