"""Horizontal deformation of the deck (EN 1990 A2.4.4.2.4, Table A2.8) against beam theory.

A simply supported span of lateral bending stiffness EI_z (fork bearings: u_y and the torsion
held at both ends), Euler-Bernoulli closed forms (e.g. Timoshenko & Gere, Mechanics of
Materials, beam tables): a force P at mid-span gives delta = P L^3 / (48 EI_z) there and the end
rotation P L^2 / (16 EI_z); a uniform load q gives 5 q L^4 / (384 EI_z) and q L^3 / (24 EI_z);
a force at distance a from an end rotates that end by P a b (L + b) / (6 EI_z L), b = L - a,
largest at a = L (1 - 1/sqrt 3): P L^2 / (9 sqrt 3 EI_z).  With all the modes of the frame, the
modal static solution is the frame's static solution, exact at the nodes for Hermite elements
(a force at a node; a uniform load as consistent nodal loads): tolerance 1e-6, 2e-4 where the
uniform load is integrated by the trapezoid rule at 0.1 m over the cubic shapes.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from vbi3d.bridge.frame import FrameBridge
from vbi3d.bridge.modal import ModalBridge
from vbi3d.bridge.section import Section
from vbi3d.post import deck as dk
from vbi3d.post.checks import check_result
from vbi3d.post.deck_model import deck_of
from vbi3d.post.verdict import NotEvaluated
from vbi3d.scenario import Scenario
from vbi3d.solve.result import Result

L = 20.0
SECTION = Section(E=3.5e10, G=1.5e10, A=5.0, Iy=2.0, Iz=3.0, J=4.0, mass=15000.0,
                  polar_mass=1.0e5)
EI_Z = SECTION.E * SECTION.Iz
GJ = SECTION.G * SECTION.J
P = 100e3  # the nosing force of EN 1991-2 6.5.2 [N]
Q = 2.0e3  # a line load [N/m]


def make_result(b: ModalBridge, *, spans=(L,), height=0.0, speed_kmh=250.0, dimension="3d"):
    """A Result holding b's shapes as a run writes them (the check needs no time history)."""
    line = b.lines["axis"]
    q = np.zeros((3, b.n_modes))
    data = {
        "time": np.arange(3) * 0.01,
        "bridge": {"modal": {"q": q, "qd": q, "qa": q, "frequencies_hz": b.frequencies,
                             "damping_ratio": b.damping, "types": np.array(b.types)},
                   "shapes": {"axis": {"x0_m": line.x0, "length_m": line.length,
                                       **{f"coef_{k}": c for k, c in line.coef.items()}}},
                   "sections": {},
                   "tracks": {"T1": {"line": np.array("axis"), "eccentricity_m": np.float64(0.0),
                                     "height_m": np.float64(height)}}},
        "solver": {"iterations": np.ones(3, int)},
    }
    scenario = {"bridge": {"beam": {"spans_m": list(spans)}}, "train": [{"speed_kmh": speed_kmh}]}
    return Result(data, {}, {"status": "finished", "dt_s": 0.01, "dimension": dimension,
                             "scenario": json.dumps(scenario)})


@pytest.fixture(scope="module")
def span():
    frame = FrameBridge.from_spans([L], SECTION, elements_per_span=10)
    return ModalBridge.from_frame(frame, max_frequency=1e7)  # every mode of the frame


def test_point_and_uniform_load_static_answers(span):
    deck = deck_of(make_result(span))
    mid = dk.lateral_static(deck, [0.5 * L], point_N=P, at_m=0.5 * L)[0]
    assert mid == pytest.approx(P * L**3 / (48 * EI_Z), rel=1e-6)
    end = dk.lateral_static(deck, [1e-9], point_N=P, at_m=0.5 * L, derivative=1)[0]
    assert end == pytest.approx(P * L**2 / (16 * EI_Z), rel=1e-6)
    mid = dk.lateral_static(deck, [0.5 * L], line_N_per_m=Q)[0]
    assert mid == pytest.approx(5 * Q * L**4 / (384 * EI_Z), rel=2e-4)
    end = dk.lateral_static(deck, [1e-9], line_N_per_m=Q, derivative=1)[0]
    assert end == pytest.approx(Q * L**3 / (24 * EI_Z), rel=2e-4)


def test_rail_height_adds_the_torsion_of_the_nosing_force():
    """A force at rail height h above the axis twists the deck too: at rail level delta =
    P L^3/(48 EI_z) + P h^2 L/(4 GJ) (fork bearings hold the torsion at both ends)."""
    h = 1.5
    frame = FrameBridge.from_spans([L], SECTION, elements_per_span=10)
    b = ModalBridge.from_frame(frame, max_frequency=1e7)
    deck = deck_of(make_result(b, height=h))
    mid = dk.lateral_static(deck, [0.5 * L], point_N=P, at_m=0.5 * L)[0]
    assert mid == pytest.approx(P * L**3 / (48 * EI_Z) + P * h**2 * L / (4 * GJ), rel=1e-6)


def test_modal_truncation_converges_to_the_closed_form(span):
    """With the first k lateral modes only: the mid-span deflection and the end rotation under
    P at mid-span converge as the series 96/pi^4 sum 1/n^4 and 32/pi^3 sum +-1/n^3 (odd n):
    1.5 % and 3.2 % off with the first mode, within 0.5 % with the lateral modes up to the
    fifth (0.08 % and 0.22 % from the series, plus the frame's discretisation)."""
    lateral = np.flatnonzero(np.array(span.types) == "lateral")
    errors = []
    for k in (1, 3, 5):
        keep = np.zeros(span.n_modes, bool)
        keep[lateral[:k]] = True
        deck = deck_of(make_result(span.select(keep)))
        d = dk.lateral_static(deck, [0.5 * L], point_N=P, at_m=0.5 * L)[0]
        a = dk.lateral_static(deck, [1e-9], point_N=P, at_m=0.5 * L, derivative=1)[0]
        errors.append((abs(d / (P * L**3 / (48 * EI_Z)) - 1),
                       abs(a / (P * L**2 / (16 * EI_Z)) - 1)))
    assert errors[0][0] == pytest.approx(1 - 96 / math.pi**4, rel=0.05)
    assert errors[0][1] == pytest.approx(32 / math.pi**3 - 1, rel=0.05)
    assert errors[0][0] > errors[1][0] > errors[2][0] and errors[0][1] > errors[2][1]
    assert max(errors[2]) < 5e-3


def rows(table) -> dict:
    return {r.name: r for r in table.rows}


def test_check_of_one_span_nosing_and_line_load(span):
    """The check's worst positions: the rotation of an end under the nosing force anywhere,
    P L^2/(9 sqrt 3 EI_z) (load grid 0.1 m: 1e-4), the deflection under it at mid-span;
    the line load adds q L^3/(24 EI_z) and 5 q L^4/(384 EI_z)."""
    result = make_result(span)
    r = rows(check_result(result))
    rot, rad = r["deck horizontal rotation"], r["deck horizontal radius"]
    a_nose = P * L**2 / (9 * math.sqrt(3) * EI_Z)
    d_nose = P * L**3 / (48 * EI_Z)
    assert rot.value == pytest.approx(a_nose, rel=1e-4)
    assert rad.value == pytest.approx(L**2 / (8 * d_nose), rel=1e-6)
    assert rad.bound == "lower" and rot.bound == "upper"
    assert (rot.limit, rad.limit) == (0.0015, 14000.0)  # V = 250 km/h > 200, single deck
    assert "nosing" in rot.note and "wind, centrifugal force and temperature are not" in rot.note
    r = rows(check_result(result, lateral_load_N_per_m=Q, horizontal_decks="multi"))
    rot, rad = r["deck horizontal rotation"], r["deck horizontal radius"]
    assert rot.value == pytest.approx(a_nose + Q * L**3 / (24 * EI_Z), rel=2e-4)
    d = d_nose + 5 * Q * L**4 / (384 * EI_Z)
    assert rad.value == pytest.approx(L**2 / (8 * d), rel=2e-4)
    assert rad.limit == 17500.0 and "multi-deck" in rad.source
    assert "given line load" in rad.note and "2 kN/m" in rad.note


def test_check_at_the_joint_of_two_spans_is_the_change_of_angle():
    """Two simply supported spans in series: at the joint the decks turn the opposite way under
    the line load, so the change of angle is q L^3/(12 EI_z); the nosing force, on one span,
    adds its worst end rotation."""
    frame = FrameBridge.from_spans([L, L], SECTION, elements_per_span=10)
    b = ModalBridge.from_frame(frame, max_frequency=1e7)
    result = make_result(b, spans=(L, L))
    rot = rows(check_result(result, lateral_load_N_per_m=Q))["deck horizontal rotation"]
    want = P * L**2 / (9 * math.sqrt(3) * EI_Z) + Q * L**3 / (12 * EI_Z)
    assert rot.value == pytest.approx(want, rel=2e-4)
    assert "joint" in rot.where and "x = 20.00 m" in rot.where


@pytest.mark.parametrize(("speed", "single", "multi"), [
    (80.0, (0.0035, 1700.0), (0.0035, 3500.0)), (120.0, (0.0035, 1700.0), (0.0035, 3500.0)),
    (160.0, (0.0020, 6000.0), (0.0020, 9500.0)), (200.0, (0.0020, 6000.0), (0.0020, 9500.0)),
    (300.0, (0.0015, 14000.0), (0.0015, 17500.0))])
def test_limits_per_speed_band(span, speed, single, multi):
    """EN 1990 Table A2.8: V <= 120, 120 < V <= 200, V > 200 km/h; the row follows the run's
    speed."""
    assert dk.horizontal_limits(speed) == single
    assert dk.horizontal_limits(speed, "multi") == multi
    r = rows(check_result(make_result(span, speed_kmh=speed)))
    assert r["deck horizontal rotation"].limit == single[0]
    assert r["deck horizontal radius"].limit == single[1]


def test_not_evaluated_without_lateral_modes(span):
    table = check_result(make_result(span, dimension="2d"))
    assert "2D" in dict(table.skipped)["horizontal deformation of the deck"]
    vertical = np.array(span.types) == "vertical"
    with pytest.raises(NotEvaluated, match="laterally"):
        res = make_result(span.select(vertical))
        dk.lateral_deformation(res, deck_of(res))


def run_scenario(n_modes: int = 40) -> dict:
    """The span, 3D, two 100 kN axles as moving loads at 150 km/h (the run itself does not
    enter the check: it is static)."""
    return {"bridge": {"n_modes": n_modes, "damping_ratio": 0.02,
                       "beam": {"spans_m": [L], "elements_per_span": 10,
                                "section": {"E_Pa": SECTION.E, "G_Pa": SECTION.G,
                                            "A_m2": SECTION.A, "Iy_m4": SECTION.Iy,
                                            "Iz_m4": SECTION.Iz, "J_m4": SECTION.J,
                                            "mass_kg_per_m": SECTION.mass,
                                            "polar_mass_kgm2_per_m": SECTION.polar_mass}}},
            "train": [{"axle_positions_m": [0.0, 10.0], "axle_loads_N": [1e5, 1e5],
                       "speed_kmh": 150.0}],
            "analysis": {"interaction": "moving-load", "dimension": "3d", "dt_s": 5e-3,
                         "free_vibration_s": 0.0, "approach_m": 1.0},
            "output": {"sections_m": [10.0]}}


def test_results_file_of_a_run_and_the_command(tmp_path, capsys):
    """A run's results file (40 modes, 10 of them lateral) through ``vbi3d check``: the
    rotation and radius of the closed forms within the modal truncation (5e-4), the limits of
    150 km/h, the line load passed on; a negative line load is one line, exit status 2."""
    import warnings

    import vbi3d
    from vbi3d.cli import main

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a coarse dt for the highest modes: not checked here
        path = vbi3d.run(Scenario.from_dict(run_scenario())).to_hdf5(tmp_path / "r.h5")
    assert main(["check", str(path), "--json", "--lateral-load", "2000",
                 "--horizontal-decks", "multi"]) in (0, 1)
    out = {c["name"]: c for c in json.loads(capsys.readouterr().out)["checks"]}
    rot, rad = out["deck horizontal rotation"], out["deck horizontal radius"]
    assert rot["value"] == pytest.approx(P * L**2 / (9 * math.sqrt(3) * EI_Z)
                                         + Q * L**3 / (24 * EI_Z), rel=5e-4)
    d = P * L**3 / (48 * EI_Z) + 5 * Q * L**4 / (384 * EI_Z)
    assert rad["value"] == pytest.approx(L**2 / (8 * d), rel=5e-4)
    assert (rot["limit"], rad["limit"]) == (0.0020, 9500.0)  # 120 < V <= 200 km/h, multi-deck
    assert "2 kN/m" in rad["note"] and "10 of them typed lateral" in rad["note"]
    assert main(["check", str(path), "--lateral-load", "-5"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--lateral-load" in err and len(err.splitlines()) == 1


def test_a_radius_is_shown_in_metres_and_a_deflection_in_mm():
    """The check table and envelope plots show lengths of 10 m and more (a radius of
    curvature, Table A2.8) in metres, deflections in mm; the data stay SI either way."""
    from vbi3d.post import plots
    from vbi3d.post.verdict import CheckTable, display, make_row

    table = CheckTable(run_finished=True)
    table.rows.append(make_row("deck horizontal radius", 2.0e4, 1.4e4, "m", bound="lower"))
    table.rows.append(make_row("vertical deflection", 0.004, 0.05, "m"))
    text = table.format()
    radius = next(line for line in text.splitlines() if line.startswith("deck horizontal"))
    deflection = next(line for line in text.splitlines() if line.startswith("vertical defl"))
    assert "2e+04" in radius and "≥ 1.4e+04 m " in radius
    assert " 4 " in deflection and " mm " in deflection
    assert display("m", 1.4e4) == (1.0, "m") == plots.display("m", 1.4e4)
    assert display("m", 0.05) == (1e3, "mm") == plots.display("m")
    assert table.to_dict()["checks"][0]["value"] == 2.0e4
