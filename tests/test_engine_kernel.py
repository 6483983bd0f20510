"""The compiled loop (kernel.py, its modules in compiled/) against the reference NumPy loop (engine.py), and hunting.

The two implement the same algorithm; on the same problem they must agree to round-off amplified
by the iteration tolerance (1e-8): relative 1e-6 on displacements and forces, 1e-5 on
accelerations, which Newmark obtains from displacement differences times 4/dt^2 (seen: 1e-10 to
2e-6).
"""

import dataclasses

import numpy as np
import pytest

from vbi3d.scenario import Scenario
from vbi3d.solve import kernel
from vbi3d.solve.compiled import pack as packing
from vbi3d.solve.engine import integrate
from vbi3d.solve.system import build_system
from vbi3d.vehicle.train import Train

pytestmark = pytest.mark.skipif(not kernel.AVAILABLE, reason="numba not installed")

BOX = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 8.0, "Iz_m4": 30.0, "J_m4": 10.0,
       "mass_kg_per_m": 2.0e4, "polar_mass_kgm2_per_m": 3.0e5}


def scenario(model, *, dimension="3d", coupling="iterative", irregularity=True, dt=1e-3,
             hunting=0.0):
    d = {
        "bridge": {"n_modes": 12, "damping_ratio": 0.02,
                   "beam": {"spans_m": [24.0, 24.0], "elements_per_span": 8, "section": BOX}},
        # point contacts on the deck: this file holds kernel.py to engine.py (the loops on a
        # track structure are held to each other in test_track_kernel.py)
        "track": [{"name": "T1", "eccentricity_m": 2.0, "height_m": 1.0, "structure": "none"}],
        "train": [{"model": model, "track": "T1", "speed_kmh": 250.0,
                   "hunting_amplitude_m": hunting, "hunting_wavelength_m": 18.0}],
        "analysis": {"dimension": dimension, "coupling": coupling, "dt_s": dt,
                     "free_vibration_s": 0.1, "approach_m": 25.0},
        "output": {"sections_m": [12.0]},
    }
    if irregularity:
        d["irregularity"] = {"kind": "fra-psd", "fra_class": 5, "seed": 3}
    return Scenario.from_dict(d)


def both(sc, units=None):
    runs = list(sc.runs)
    if units is not None:
        runs = [dataclasses.replace(runs[0], train=Train("t", units))]
    out = []
    for compiled in (True, False):
        system = build_system(sc.bridge, list(sc.tracks), runs, sc.analysis)
        out.append(integrate(system, compiled=compiled))
    return out


def close(a, b):
    for name, tol in (("q", 1e-6), ("u", 1e-6), ("P", 1e-6), ("gap", 1e-6), ("qa", 1e-5),
                      ("ua", 1e-5)):
        x, y = getattr(a, name), getattr(b, name)
        scale = max(np.abs(y).max(), 1e-30)
        assert np.abs(x - y).max() <= tol * scale, name
    np.testing.assert_array_equal(a.lifted, b.lifted)


@pytest.mark.parametrize("dimension", ["3d", "2d"])
def test_rail_following_car_same_in_both_loops(dimension):
    sc = scenario("etr500y-passenger-car", dimension=dimension)
    a, b = both(sc, sc.runs[0].train.units * 2)
    close(a, b)
    assert a.iterations[1:].mean() == pytest.approx(b.iterations[1:].mean(), abs=0.05)


def test_direct_coupling_same_in_both_loops():
    sc = scenario("etr500y-passenger-car", coupling="direct")
    a, b = both(sc)
    close(a, b)


def test_wheelset_dofs_and_hunting_same_in_both_loops():
    sc = scenario("ktx-power-car", hunting=2e-3, dt=5e-4)
    a, b = both(sc)
    close(a, b)


def test_hunting_adds_a_sine_of_the_stated_wavelength():
    # seed 004 Eq. 10: y_h(x) = A sin(2 pi x / L_h + phi) on the lateral rail inputs; on a smooth
    # track it is all there is, exactly, once the run-in (the first wavelength travelled, where
    # the amplitude grows from zero so that the train starts at rest) is behind.
    sc = scenario("etr500y-passenger-car", irregularity=False, hunting=3e-3)
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    r, rd, _ = system.irr
    lateral = ~system.input_vertical
    x_all = system.x[:, lateral]
    assert np.all(r[0, lateral] == 0.0) and np.all(rd[0, lateral] == 0.0)
    run_in = np.abs(x_all - x_all[0]) < 18.0
    assert np.abs(r[:, lateral][run_in]).max() < 3e-3
    after = ~run_in.any(axis=1)
    x = x_all[after]
    y = r[:, lateral][after]
    assert np.abs(y).max() == pytest.approx(3e-3, rel=1e-3)
    k = 2 * np.pi / 18.0
    # fit A sin(k x + phi) = a sin(k x) + b cos(k x) per input: residual must vanish
    for i in range(y.shape[1]):
        basis = np.column_stack([np.sin(k * x[:, i]), np.cos(k * x[:, i])])
        coef, *_ = np.linalg.lstsq(basis, y[:, i], rcond=None)
        assert np.hypot(*coef) == pytest.approx(3e-3, rel=1e-9)
        assert np.abs(basis @ coef - y[:, i]).max() < 1e-12
    # left and right wheels of an axle share the phase; axles differ
    np.testing.assert_allclose(y[:, 0], y[:, 1])
    assert not np.allclose(y[:, 0], y[:, 2])
    # the rail velocity is V dy/dx
    dx = x[1] - x[0]
    np.testing.assert_allclose(rd[after][1:-1, lateral][:, 0],
                               (y[2:, 0] - y[:-2, 0]) / (2 * dx[0] / 250.0 * 3.6), rtol=2e-3,
                               atol=1e-6)
    # in the run-in too, the rail velocity is the derivative of the ramped sine
    y0, t = r[:, lateral][:, 0], system.time
    np.testing.assert_allclose(rd[1:-1, lateral][:, 0], (y0[2:] - y0[:-2]) / (t[2:] - t[:-2]),
                               rtol=0, atol=2e-3 * np.abs(rd[:, lateral][:, 0]).max())


@pytest.mark.parametrize("compiled", [True, False])
def test_interrupted_run_keeps_its_finished_steps(compiled):
    """Ctrl-C (a KeyboardInterrupt raised in the progress callback) ends the loop with status
    "interrupted"; the steps done equal those of an uninterrupted run, bit for bit."""
    sc = scenario("etr500y-passenger-car", irregularity=False)
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    full = integrate(system, compiled=compiled)

    def stop(step):
        if step >= 600:
            raise KeyboardInterrupt

    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    part = integrate(system, stop, compiled=compiled)
    assert part.status == "interrupted" and "interrupted after" in part.message
    n = part.steps_done
    assert 600 <= n < system.n_steps
    np.testing.assert_array_equal(part.q[:n], full.q[:n])
    np.testing.assert_array_equal(part.P[:n], full.P[:n])


@pytest.mark.parametrize("compiled", [True, False])
def test_moving_load_run_of_a_model_train_keeps_vehicles_static(compiled):
    """interaction = "moving-load" applies the static axle loads of a model train; its vehicles
    are not integrated: they stay in their static state (no acceleration), and the result
    carries no vehicle histories."""
    sc = scenario("etr500y-passenger-car", irregularity=False).with_analysis(
        interaction="moving-load")
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    h = integrate(system, compiled=compiled)
    # static state from two solves of the same system: equal to round-off (1e-15 m), which
    # Newmark turns into accelerations of order 1e-15 m x 4 / dt^2 = 4e-9 m/s2
    assert np.abs(h.ua).max() < 1e-6
    np.testing.assert_allclose(h.u[-1], h.u[0], atol=1e-12)
    loads = -h.P[:, system.input_vertical]
    np.testing.assert_allclose(loads, np.broadcast_to(loads[0], loads.shape), rtol=1e-12)
    from vbi3d.solve.result import build_result

    res = build_result(system, h, sc)
    assert res.vehicles == {} and res.summary()["vehicles"] == {}


def test_default_time_step_resolves_what_matters():
    """dt = min(1 / (20 f_bridge,max), 1 / (10 f_contact), 1 / (10 v / lambda_min)), and a user
    dt coarser than twice that is warned about."""
    sc = scenario("etr500y-passenger-car")  # FRA class 5 PSD: shortest wavelength 1.524 m
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    v = 250.0 / 3.6
    assert system.tracks[0].shortest_wavelength == pytest.approx(1.524, rel=1e-3)
    from vbi3d.solve.system import default_time_step

    dt, what = default_time_step(sc.bridge, system.units, sc.analysis, system.tracks, sc.runs)
    expected = min(1 / (20 * max(sc.bridge.frequencies)), 1 / (10 * v / 1.524),
                   1 / (20 * system.units[0].model.natural_frequencies().max()))
    assert dt == pytest.approx(expected, rel=1e-9)
    assert dt > 0.5e-3 and not system.warnings  # the scenario's 1 ms is within twice dt
    car27 = scenario("ktx-power-car")
    s27 = build_system(car27.bridge, list(car27.tracks), list(car27.runs), car27.analysis)
    dt27, what27 = default_time_step(car27.bridge, s27.units, car27.analysis, s27.tracks,
                                     car27.runs)
    f_contact = s27.units[0].model.natural_frequencies().max()
    assert "contact springs" in what27 and dt27 == pytest.approx(1 / (10 * f_contact))
    assert dt27 < 0.5e-3 and "coarse" in s27.warnings[0]  # 1 ms misses the contact modes


def test_kernel_packs_rail_rates_only_where_units_feel_them():
    """The kernel differentiates the rail motion only as far as some unit needs: wheelsets on
    creep dampers feel the lateral rail velocity (level 1: r and the lateral r' in their rail
    state), rail-following wheelsets with mass also the acceleration (level 2), and the direct
    coupling always forms both."""
    def packed(model, **kw):
        sc = scenario(model, **kw)
        system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
        return system, kernel.pack(system)

    system, arr = packed("ktx-power-car")
    assert arr["derivatives"] == 1
    unit = system.units[0]
    nr = unit.model.n_rail
    # the rail state: every r, and r' where H_v or S_v has a non-zero column (lateral inputs)
    used_v = np.flatnonzero(np.any(unit.H[1] != 0, axis=0) | np.any(unit.S[1] != 0, axis=0))
    assert 0 < len(used_v) < nr
    assert arr["x_n"][arr["u_tab"][0]] == nr + len(used_v)
    assert packed("etr500y-passenger-car")[1]["derivatives"] == 2
    assert packed("etr500y-passenger-car", coupling="direct")[1]["derivatives"] == 2


def test_points_hold_at_most_four_rows():
    """Inputs at the same x share a point, one row per input class and one per class and
    order of x-derivative its inputs need; a point with more than four rows is split into
    points at the same x (the kernel evaluates four rows at once)."""
    from types import SimpleNamespace

    n, w = 5, 7
    x = np.tile(np.linspace(0.0, 1.0, n)[:, None], (1, w))
    x[:, 6] += 0.5  # the last input is elsewhere
    system = SimpleNamespace(x=x, n_inputs=w, input_track=np.zeros(w, dtype=int),
                             input_path=np.array([0, 0, 0, 0, 0, 0, 1]))
    in_class = np.array([0, 1, 2, 3, 4, 1, 0])
    pts = kernel._points(system, in_class)
    assert len(pts["p_col"]) == 3 and list(pts["p_nrow"]) == [4, 1, 1]
    rows = pts["in_row"].astype(int)
    # inputs of one class at one x share a row; every row holds its input's class
    assert rows[1] == rows[5] and len(set(rows[:5])) == 5
    for i in range(w):
        assert pts["kinds"][pts["row_kind"][rows[i] // 4, rows[i] % 4]] == (in_class[i], 0)
        assert np.array_equal(x[:, pts["p_col"][rows[i] // 4]], x[:, i])
    # no rates asked for: every derivative row is the zero entry 4 nP
    assert set(pts["in_drow"]) == set(pts["in_ddrow"]) == {4 * len(pts["p_col"])}

    # input 1 needs its velocity (class 1), input 6 its acceleration (class 0, elsewhere)
    pts = kernel._points(system, in_class, np.array([0, 1, 0, 0, 0, 0, 2]))
    zero = 4 * len(pts["p_col"])
    assert list(pts["p_nrow"]) == [4, 2, 3]  # 5 classes and the rate row of class 1
    for i, order in ((1, 1), (5, 1), (6, 1), (6, 2)):  # (input 5 shares input 1's class)
        row = (pts["in_row"], pts["in_drow"], pts["in_ddrow"])[order][i]
        assert row != zero
        assert pts["kinds"][pts["row_kind"][row // 4, row % 4]] == (in_class[i], order)
        assert np.array_equal(x[:, pts["p_col"][row // 4]], x[:, i])
    assert pts["in_drow"][0] == zero and pts["in_ddrow"][1] == zero


def test_lanes_give_the_per_unit_results(monkeypatch):
    """A table entry with LANES_MIN or more units has its dense products done side by side, as
    matrix products (compiled.vehicles._lane_histories, _lane_update): the same numbers as one small
    product per unit, to round-off (the sums run in another order), and the same iterations."""
    sc = scenario("ktx-power-car")
    units = sc.runs[0].train.units * packing.LANES_MIN
    runs = [dataclasses.replace(sc.runs[0], train=Train("t", units))]
    out = []
    for lanes_min in (packing.LANES_MIN, 10**9):
        monkeypatch.setattr(packing, "LANES_MIN", lanes_min)
        system = build_system(sc.bridge, list(sc.tracks), runs, sc.analysis)
        groups = kernel.pack(system)["g_start"]
        assert list(groups) == ([0, len(units)] if lanes_min < 10**9 else [0])
        out.append(integrate(system, compiled=True))
    a, b = out
    for name in ("q", "u", "ua", "P", "gap"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= 1e-9 * np.abs(y).max(), name
    np.testing.assert_array_equal(a.iterations, b.iterations)
    np.testing.assert_array_equal(a.lifted, b.lifted)


def test_lanes_follow_the_contact_changes(monkeypatch):
    """Wheels lifting on a rough track move their unit to another table entry and out of its
    lane group (the tables and groups are rebuilt at each change): lanes and per-unit products
    still give the same run.  Compared over 200 steps with 46 contact changes, while the
    round-off of the two summation orders (1e-16) has grown to ~1e-8 in the forces; a lift-heavy
    run amplifies it about tenfold every 25 steps, so a longer comparison would see chaos.  On
    the linearised contact: the nonlinear law's Newton loop stops on its tolerance (1e-10 of the
    wheel load), so the two orders may stop one iteration apart, which this run amplifies to
    1e-6 of the forces in 200 steps."""
    sc = scenario("ktx-power-car")
    data = sc.data
    data["irregularity"] = {"kind": "fra-semi-periodic", "fra_class": 6, "seed": 1,
                            "n_sleeper": 2}  # sleeper-step harmonics: the wheels lift
    data["train"][0]["speed_kmh"] = 150.0
    data["train"][0]["parameters"] = {"contact_model": "linear"}
    sc = Scenario.from_dict(data)
    units = sc.runs[0].train.units * (packing.LANES_MIN + 4)
    runs = [dataclasses.replace(sc.runs[0], train=Train("t", units))]
    out = []
    for lanes_min in (packing.LANES_MIN, 10**9):
        monkeypatch.setattr(packing, "LANES_MIN", lanes_min)
        system = build_system(sc.bridge, list(sc.tracks), runs, sc.analysis)
        n = 200
        system.time, system.x = system.time[:n], system.x[:n]
        system.irr = tuple(a[:n] for a in system.irr)
        out.append(integrate(system, compiled=True))
    a, b = out
    assert (np.diff(a.lifted.astype(int), axis=0) != 0).any(axis=1).sum() > 20
    np.testing.assert_array_equal(a.lifted, b.lifted)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    for name, tol in (("u", 1e-8), ("P", 1e-6), ("gap", 1e-6)):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= tol * np.abs(y).max(), name


def test_row_forces_hold_for_one_model_at_two_speeds():
    """After a step's first pass the kernel takes each unit's rail forces from the rows of its
    points, through H_s = H_x times the map from the rows to its rail state; that map holds the
    unit's speed (r'' = c0 r + 2 c1 v dr/dx + v^2 d2r/dx2 for the ETR500Y's wheelsets that
    follow the rail).  Two trains of one model in opposite directions and at two speeds,
    meeting on a double-track deck, share the model's step matrices but not H_s, and the
    compiled run is the NumPy loop's."""
    sc = scenario("etr500y-passenger-car")
    data = sc.data
    data["track"] = [{"name": "T1", "eccentricity_m": 2.0, "height_m": 1.0},
                     {"name": "T2", "eccentricity_m": -2.0, "height_m": 1.0}]
    data["train"] = [{"model": "etr500y-passenger-car", "track": "T1", "speed_kmh": 250.0},
                     {"model": "etr500y-passenger-car", "track": "T2", "speed_kmh": 160.0,
                      "direction": -1}]
    sc = Scenario.from_dict(data)
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    arr = kernel.pack(system)
    assert arr["u_tab"][0] == arr["u_tab"][1] and arr["u_hs"][0] != arr["u_hs"][1]
    a, b = both(sc)
    close(a, b)
    # both trains were on the bridge: their wheels moved the deck, which moved them back
    for unit in system.units:
        assert np.ptp(a.P[:, unit.inputs], axis=0).max() > 0.0
    np.testing.assert_array_equal(a.iterations, b.iterations)
