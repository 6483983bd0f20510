"""The progress of a run whose wheels are condensed open as they lift (the linear contact;
the nonlinear law lifts its wheels itself, within the step): each change of contact state
returns to Python, where the bar hears how far the run is (not only at the end of a 500-step
chunk, which such a run may not reach for minutes), and the steps it hears only grow."""

import copy

import pytest

from vbi3d.scenario import Scenario
from vbi3d.solve.engine import integrate
from vbi3d.solve.system import build_system

BOX = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 4.0, "Iz_m4": 30.0, "J_m4": 3.0,
       "mass_kg_per_m": 1.5e4, "polar_mass_kgm2_per_m": 1e5}
BASE = {
    "bridge": {"n_modes": 6, "damping_ratio": 0.02,
               "beam": {"spans_m": [16.0], "elements_per_span": 8, "section": BOX}},
    "track": [{"name": "T1"}],
    "train": [{"model": "ktx-power-car", "speed_kmh": 150.0,
               "parameters": {"contact_model": "linear"}}],
    # sleeper-step harmonics: the wheels lift and land all the time
    "irregularity": {"kind": "fra-semi-periodic", "fra_class": 6, "seed": 1, "n_sleeper": 2},
    "analysis": {"dt_s": 2e-4, "approach_m": 4.0, "free_vibration_s": 0.0},
}


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("structure", ["none", "zhai-2004-ballasted"])
def test_progress_is_told_at_contact_changes(structure):
    data = copy.deepcopy(BASE)
    data["track"][0]["structure"] = structure
    sc = Scenario.from_dict(data)
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    heard = []
    h = integrate(system, progress=heard.append)
    assert h.status == "finished"
    changes = int((h.lifted[1:] != h.lifted[:-1]).any(axis=1).sum())
    assert changes > 10  # the premise: a run that changes contact often
    assert heard == sorted(heard) and heard[-1] == system.n_steps - 1
    assert len(heard) > system.n_steps // 500 + 5  # more often than once per chunk
