"""Result helpers: car bodies of single and articulated vehicles."""

import numpy as np
import pytest

from vbi3d.solve.result import Result, car_bodies


def test_car_bodies_of_single_and_articulated_units():
    a = np.array([0.0, -0.3, 0.2])
    vehicles = {"t": {
        "car01": {"acceleration": {"body.z": a, "body.y": a / 2, "bogie1.z": 10 * a}},
        "car02": {"acceleration": {"body1.z": 2 * a, "body12.pitch": a, "ws3.z": 9 * a}},
    }}
    bodies = car_bodies(vehicles)
    assert set(bodies) == {"t/car01/body", "t/car02/body1", "t/car02/body12"}
    assert set(bodies["t/car01/body"]) == {"z", "y"}
    summary = Result({"bridge": {"sections": {}}, "vehicles": vehicles,
                      "solver": {"iterations": np.ones(3)}}, {}, {}).summary()
    assert summary["vehicles"]["t/car01/body"] == {"max_abs_body_az_m_s2": 0.3,
                                                   "max_abs_body_ay_m_s2": 0.15}
    assert summary["vehicles"]["t/car02/body1"]["max_abs_body_az_m_s2"] == 0.6


def test_scenario_variations_follow_in_its_data():
    """with_speed / with_analysis change the scenario and its data alike, so a copy re-read from
    the data (what a sweep worker does) is the same scenario."""
    from vbi3d.scenario import Scenario

    d = {
        "bridge": {"n_modes": 6, "beam": {"spans_m": [20.0], "elements_per_span": 6, "section": {
            "E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 5.0, "Iy_m4": 2.0, "Iz_m4": 10.0,
            "J_m4": 4.0, "mass_kg_per_m": 1.5e4, "polar_mass_kgm2_per_m": 1.0e5}}},
        "train": [{"model": "etr500y-passenger-car", "speed_kmh": 100.0}],
    }
    sc = Scenario.from_dict(d).with_speed(250.0).with_analysis(interaction="moving-load",
                                                               dimension="2d", dt=2e-3)
    again = Scenario.from_dict(sc.data)
    assert again.runs[0].speed == sc.runs[0].speed == 250.0 / 3.6
    assert again.analysis == sc.analysis
    assert sc.analysis.interaction == "moving-load" and sc.analysis.dt == 2e-3
    assert set(sc.bridge.types) == {"vertical"}  # 2d: the vertical modes only
    assert sc.runs[0].train.dimension == "2d"
    assert d["train"][0]["speed_kmh"] == 100.0  # the original dict is untouched


@pytest.mark.parametrize("lateral_contact", ["spring", "creep"])
def test_lateral_wheel_rail_displacement_of_contact_springs(lateral_contact):
    """Cars with wheelset DOFs record the wheel - rail lateral displacement g at their lateral
    contacts, and the summary and sweeps report its maximum.  The lateral force on the rail
    is k_y g for a spring contact (no contact damping), and k_y g + (f22 / V) dg/dt for creep
    contact.  With Newmark's gamma = 1/2 the wheels' mean velocity over a step is exactly
    their (u[n+1] - u[n]) / dt; the rail's velocity is the exact derivative of its motion,
    whose step mean differs from the difference quotient by O(dt^2 d3r/dt3) (measured 6e-6
    of the peak force here), hence the 1e-4 tolerance of the creep identity.  The wheelsets do
    not yaw here: a yawing wheelset's lateral creep force also has its f22 psi and spin terms
    (tests/test_contact_wheelset.py)."""
    import vbi3d
    from vbi3d.vehicle.library import load_vehicle

    speed = 200.0 / 3.6
    d = {
        "bridge": {"n_modes": 4, "beam": {"spans_m": [20.0], "elements_per_span": 8, "section": {
            "E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 5.0, "Iy_m4": 4.0, "Iz_m4": 10.0,
            "J_m4": 4.0, "mass_kg_per_m": 1.5e4, "polar_mass_kgm2_per_m": 1.0e5}}},
        "track": [{"name": "T1", "eccentricity_m": 1.0, "height_m": 1.0, "rail_length_m": 0.8}],
        "train": [{"model": "ktx-power-car", "speed_kmh": 200.0, "hunting_amplitude_m": 2e-3,
                   "parameters": {"lateral_contact": lateral_contact, "wheelset_yaw": False,
                                  "contact_model": "linear"}}],
        "analysis": {"free_vibration_s": 0.0},
        "output": {"sections_m": [10.0]},
    }
    r = vbi3d.run(d)
    model = load_vehicle("ktx-power-car", {"lateral_contact": lateral_contact,
                                           "wheelset_yaw": False, "contact_model": "linear"})
    lateral = next(c for c in model.contacts if c.direction == "y")
    gap, force = r["contact/lateral_gap"], r["contact/lateral"]
    assert gap.shape == force.shape and np.abs(gap).max() > 1e-6
    scale = np.abs(force).max()
    if lateral_contact == "spring":
        assert lateral.creep == 0.0
        np.testing.assert_allclose(force, lateral.k * gap, atol=1e-6 * scale)
    else:
        assert 5e6 < lateral.creep < 15e6  # Kalker f22 of a ~80 kN wheel
        assert lateral.k < 1e5  # gravitational stiffness only: far softer than Hertz
        damper = (force - lateral.k * gap)[1:]  # step 0 holds the static forces only
        dt = np.diff(r.time)[1:, None]
        np.testing.assert_allclose(0.5 * (damper[1:] + damper[:-1]),
                                   lateral.creep / speed * np.diff(gap[1:], axis=0) / dt,
                                   atol=1e-4 * scale)
    assert r.summary()["max_wheel_rail_lateral_m"] == np.abs(gap).max()


def test_model_file_path_is_relative_to_the_scenario(tmp_path, monkeypatch):
    """A [[train]] model given as a .toml path is found next to the scenario, wherever the
    command runs from (so an example can ship its own vehicle file)."""
    import shutil

    from vbi3d.scenario import Scenario
    from vbi3d.vehicle.library import MODELS_DIR

    shutil.copy(MODELS_DIR / "vehicles" / "sprung-mass.toml", tmp_path / "my-car.toml")
    (tmp_path / "s.toml").write_text('''
[bridge]
n_modes = 2
[bridge.beam]
spans_m = [20.0]
elements_per_span = 6
[bridge.beam.section]
E_Pa = 3.5e10
G_Pa = 1.5e10
A_m2 = 8.0
Iy_m4 = 8.0
Iz_m4 = 30.0
J_m4 = 10.0
mass_kg_per_m = 20000.0
polar_mass_kgm2_per_m = 3.0e5
[[train]]
model = "my-car.toml"
speed_kmh = 100.0
''')
    monkeypatch.chdir("/")
    sc = Scenario.from_file(tmp_path / "s.toml")
    assert sc.runs[0].train.units[0].n_dofs == 1


@pytest.mark.parametrize("threads", [1, 2])
def test_histories_compressed_chunk_by_chunk_read_back_exactly(tmp_path, monkeypatch, threads):
    """The results writer compresses the chunks itself (byte shuffle, then zlib at level 4, on
    several threads) and writes them as HDF5 stores them: h5py (libhdf5's filters) and pyfive
    (its own decoder, no libhdf5) read back every value, bit for bit, of 2-D arrays whose
    chunks overhang their edges, 1-D, boolean, transposed and big-endian arrays; the datasets
    declare exactly those two filters."""
    import h5py

    from vbi3d.solve import result as result_module

    monkeypatch.setattr(result_module, "COMPRESS_THREADS", threads)
    rng = np.random.default_rng(3)
    tree = {"h": {"two_d": rng.standard_normal((11_726, 37)),
                  "one_d": np.cumsum(rng.standard_normal(9_999)),
                  "lifted": rng.random((5_000, 3)) < 0.1,
                  "transposed": rng.standard_normal((40, 3_000)).T,
                  "big_endian": rng.standard_normal(6_000).astype(">f8")},
            "small": np.arange(5.0)}
    path = tmp_path / "r.h5"
    with h5py.File(path, "w") as f:
        chunks = []
        result_module._write_group(f, tree, {}, "", None, chunks)
        result_module._write_chunks(chunks)
    readers = [lambda: h5py.File(path, "r")]
    try:
        import pyfive

        readers.append(lambda: pyfive.File(str(path)))
    except ImportError:
        pass
    for open_ in readers:
        f = open_()
        for key, want in tree["h"].items():
            got = f["h"][key][()]
            np.testing.assert_array_equal(got, want)
            assert got.shape == want.shape
        np.testing.assert_array_equal(f["small"][()], tree["small"])
    with h5py.File(path, "r") as f:
        plist = f["h/two_d"].id.get_create_plist()
        filters = {plist.get_filter(i)[0] for i in range(plist.get_nfilters())}
        assert filters == {h5py.h5z.FILTER_DEFLATE, h5py.h5z.FILTER_SHUFFLE}
        assert f["h/two_d"].chunks[0] < 11_726  # (several chunks, the last overhanging)
