"""The HSLM-A study (EN 1991-2 6.4.6.1.1, Annex E): resonance, the envelope, resuming, input.

The bridge (examples/hslm_span20/span20.toml) is a 20 m simply supported beam (EI = 8.75e9
N m^2, m = 15 000 kg/m, 2 % damping), 2D, its vertical modes up to 60 Hz (four: f_max = 30 Hz
of EN 1990 A2.4.4.2.1 is reached), so n0 = pi / (2 L^2) sqrt(EI / m) = 3.0 Hz.  A train of
coaches of length D excites mode 1 at resonance when v = n0 D (EN 1991-2 Annex E; Fryba,
Dynamics of Railway Bridges, 1996): A1 (D = 18 m) at 194 km/h, A5 (22 m) at 238 km/h, A10
(27 m) at 292 km/h, at least 54 km/h apart (and their second resonances, v = n0 D / 2, are
below 150 km/h): the speeds 225 ... 250 km/h see A5's resonance only.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from vbi3d.config import InputError, load_toml
from vbi3d.post.envelope import Envelope
from vbi3d.post.hslm import hslm_scenario, hslm_study, plot_hslm
from vbi3d.scenario import Scenario
from vbi3d.vehicle.train import HSLM_A

L, MASS = 20.0, 15000.0
TRAINS = ("A1", "A5", "A10")
STEP = 5.0  # [km/h]
SPEEDS = [225.0 + STEP * i for i in range(6)]
ACC = "check.deck_vertical_acceleration_m_s2"
DYN = "check.dynamic_effect_vs_lm71_x_phi_m"
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "hslm_span20" / "span20.toml"


def beam(max_frequency_hz: float = 60.0) -> dict:
    """The example's scenario (its modes up to ``max_frequency_hz`` [Hz])."""
    data = load_toml(EXAMPLE)
    data["bridge"]["max_frequency_hz"] = max_frequency_hz
    return data


@pytest.fixture(scope="module")
def scenario():
    return Scenario.from_file(EXAMPLE)


@pytest.fixture(scope="module")
def study(scenario, tmp_path_factory):
    folder = tmp_path_factory.mktemp("hslm")
    return hslm_study(scenario, SPEEDS, folder, trains=TRAINS, workers=1)


def test_the_train_is_replaced_by_the_hslm_train():
    """Moving loads of Table E.1 (2N + 14 axles of P) on the first train's track and
    direction."""
    data = beam()
    data["train"][0]["direction"] = -1
    scenario = Scenario.from_dict(data, "beam.toml")
    sc = hslm_scenario(scenario, "a5")
    (run,) = sc.runs
    n, _, _, p = HSLM_A["A5"]
    assert run.train.n_axles == 2 * n + 14
    assert np.all(run.train.static_axle_loads() == p)
    assert run.direction == -1 and run.track == scenario.runs[0].track
    assert sc.analysis.interaction == "moving-load"
    assert np.array_equal(sc.bridge.frequencies, scenario.bridge.frequencies)


def test_resonance_of_the_train_whose_coach_length_matches(scenario, study):
    """At the grid speed nearest n0 D_A5 the governing train is A5 (its D is the closest to
    v/n0 of the three), and A5's own deck acceleration peaks within one grid step of
    n0 D_A5."""
    n0 = float(scenario.bridge.frequencies[0])
    assert n0 == pytest.approx(math.pi / (2 * L**2) * math.sqrt(3.5e10 * 0.25 / MASS), rel=2e-3)
    v_res = {t: 3.6 * n0 * HSLM_A[t][1] for t in TRAINS}
    env = study.envelope
    speed = np.asarray(env["speed_kmh"], float)
    i = int(np.argmin(np.abs(speed - v_res["A5"])))
    closest = min(TRAINS, key=lambda t: abs(HSLM_A[t][1] - speed[i] / 3.6 / n0))
    assert closest == "A5" and env[f"{ACC}.train"][i] == "A5"
    own = study.envelopes["A5"]
    peak = float(own["speed_kmh"][int(np.nanargmax(own[ACC]))])
    assert abs(peak - v_res["A5"]) <= STEP
    assert np.all(env[f"{ACC}.train"] == "A5")  # no other resonance in the range
    # the summary: governing train and speed, limit, utilisation
    s = study.summary
    acc = next(c for c in s["checks"] if "acceleration" in c["name"])
    assert (acc["train"], acc["speed_kmh"], acc["limit"]) == ("A5", peak, 3.5)
    assert acc["utilisation"] == pytest.approx(acc["value"] / 3.5)
    assert s["governing"][ACC]["train"] == "A5"


def test_envelope_is_the_max_over_the_trains(study):
    """Exact: every quantity at every speed is the largest of the trains' own study envelopes
    (read back from their folders), and its train the one that gives it; the CSV holds the
    same (7 digits of both, and rounding keeps the order)."""
    env = study.envelope
    own = {t: Envelope.read_study(study.folder / t) for t in TRAINS}
    quantities = [c for c in env.names if f"{c}.train" in env.columns]
    assert ACC in quantities and DYN in quantities and "mid.daf_1" in quantities
    csv = Envelope.read_csv(study.folder / "hslm_envelope.csv")
    for c in quantities:
        for i, v in enumerate(env["speed_kmh"]):
            values = {t: float(own[t][c][list(own[t]["speed_kmh"]).index(v)]) for t in TRAINS}
            full = {t: float(study.envelopes[t][c][i]) for t in TRAINS}
            assert env[c][i] == max(full.values())
            assert env[f"{c}.train"][i] == max(full, key=full.get)
            assert csv[c][i] == max(values.values())
            assert csv[f"{c}.train"][i] == env[f"{c}.train"][i]
    assert all(m == "" for m in env["trains_missing"])


def test_second_run_computes_nothing(scenario, study):
    cases = sorted((study.folder / "A1" / "cases").glob("*.json"))
    before = [p.stat().st_mtime_ns for p in cases]
    again = hslm_study(scenario, SPEEDS, study.folder, trains=TRAINS, workers=1,
                       track_type="direct")
    assert again.computed == {t: 0 for t in TRAINS}
    assert study.computed == {t: len(SPEEDS) for t in TRAINS}
    assert [p.stat().st_mtime_ns for p in cases] == before
    for c in study.envelope.names:
        assert list(again.envelope[c]) == list(study.envelope[c])
    acc = next(r for r in again.table.rows if "acceleration" in r.name)
    assert acc.limit == 5.0 and "direct" in acc.source
    summary = json.loads((study.folder / "hslm_summary.json").read_text())
    assert summary["track_type"] == "direct" and summary["trains"] == list(TRAINS)


def test_dynamic_effect_against_lm71(study):
    """EN 1991-2 6.4.6.5 (3): the row compares the envelope's dynamic effect with Phi_3 x LM71
    at mid-span, here Phi_3 (L = 20 m) = 2.16/(sqrt 20 - 0.2) + 0.73 times the LM71 deflection
    (the four 250 kN axles and 80 kN/m on a 20 m span: at least 4 x 250 kN at mid-span)."""
    row = next(r for r in study.table.rows if "dynamic effect" in r.name)
    assert row.value == pytest.approx(float(np.nanmax(study.envelope[DYN])))
    phi3 = 2.16 / (math.sqrt(L) - 0.2) + 0.73
    ei = 3.5e10 * 0.25
    assert row.limit > phi3 * 1e6 * L**3 / (48 * ei)  # more than the 1000 kN at mid-span
    assert "Phi_3" in row.source


def test_a_quantity_no_case_evaluates_is_not_evaluated(tmp_path):
    """Modes up to 20 Hz stop below f_max = 30 Hz: the acceleration is not evaluated (with the
    reason), never passed; the verdict cannot be PASS."""
    st = hslm_study(beam(max_frequency_hz=20.0), [240.0], tmp_path, trains=["A5"], workers=1)
    reasons = dict(st.table.skipped)
    assert "f_max" in reasons["deck vertical acceleration, HSLM-A"]
    assert not any("acceleration" in r.name for r in st.table.rows)
    assert st.summary["not_evaluated"][0]["name"] == "deck vertical acceleration, HSLM-A"
    assert "1 not evaluated" in st.summary["verdict"]


@pytest.mark.parametrize(("trains", "speeds", "key"), [
    (["A11"], [240.0], "trains"), (["A1", "B2"], [240.0], "trains"), ([], [240.0], "trains"),
    (["A1"], [], "speeds_kmh"), (["A1"], [-5.0], "speeds_kmh")])
def test_bad_input_is_one_line(scenario, tmp_path, trains, speeds, key):
    with pytest.raises(InputError, match=rf"\[{key}\]") as err:
        hslm_study(scenario, speeds, tmp_path, trains=trains, workers=1)
    assert len(str(err.value).splitlines()) == 1
    assert not any(tmp_path.iterdir())  # refused before any work


def test_cli(study, tmp_path, capsys):
    """The command over the study's folder: nothing computed again (the same scenario file),
    the verdict table first, the governing trains, the plot, exit status 1 (the resonance fails
    3.5 m/s^2)."""
    from vbi3d.cli import main

    toml = EXAMPLE
    png = tmp_path / "hslm.png"
    args = ["hslm", str(toml), "--speeds", "225:250:5", "-o", str(study.folder), "--trains",
            ",".join(TRAINS), "--workers", "1", "--quiet"]
    assert main([*args, "--plot", str(png)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("FAIL") and "governing train per quantity" in "\n".join(out)
    assert png.stat().st_size > 10_000
    assert main([*args, "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["governing"][ACC]["train"] == "A5"
    assert main(["hslm", str(toml), "--speeds", "240", "-o", str(tmp_path / "x"),
                 "--trains", "A1,A11"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("vbi3d: error: [--trains]") and len(err.splitlines()) == 1


def test_plot_function(study, tmp_path):
    path = plot_hslm(study, tmp_path / "acc.png")
    assert path.is_file() and path.stat().st_size > 10_000
