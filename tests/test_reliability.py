"""A run that diverges stops; a run too big to hold is refused before it starts; valid but
absurd input warns; a bug inside vbi3d is one line.

The independent answers: Newmark's stability limit omega dt < 1 / sqrt(gamma / 2 - beta) (a
closed form) decides which runs must diverge; the step count of the budget is the time grid's
own (``build_system``); the memory figure scales with the steps.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

import vbi3d
from vbi3d.budget import estimate
from vbi3d.cli import main
from vbi3d.config import InputError, InputWarning
from vbi3d.scenario import Scenario
from vbi3d.solve.engine import StepFailure, integrate
from vbi3d.solve.system import build_system

BASE = {
    "bridge": {"n_modes": 3, "damping_ratio": 0.02, "beam": {
        "spans_m": [20.0], "elements_per_span": 8,
        "section": {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 4.0, "Iz_m4": 30.0,
                    "J_m4": 10.0, "mass_kg_per_m": 15000.0, "polar_mass_kgm2_per_m": 2.0e5}}},
    "train": [{"model": "sprung-mass", "speed_kmh": 150.0}],
    "analysis": {"dimension": "2d", "dt_s": 0.002, "free_vibration_s": 0.1},
    "output": {"sections_m": [10.0]},
}


def scenario(**changes) -> dict:
    d = copy.deepcopy(BASE)
    for path, value in changes.items():
        node = d
        *parents, key = path.split("__")
        for p in parents:
            node = node[p]
        if value is None:
            node.pop(key, None)
        else:
            node[key] = value
    return d


# -- divergence -------------------------------------------------------------------------------
def f_critical(beta, gamma, dt):
    """Highest frequency [Hz] Newmark's scheme integrates stably (beta < gamma / 2)."""
    return 1.0 / math.sqrt(gamma / 2.0 - beta) / (2.0 * math.pi * dt)


UNSTABLE = scenario(bridge__n_modes=30, analysis__dimension="3d", analysis__newmark_beta=0.01)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")  # (the divergence itself)
@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize("compiled", [True, False])
def test_unstable_newmark_stops_failed_with_step_time_and_quantity(compiled):
    """beta = 0.01, gamma = 1/2, dt = 2 ms is stable below 162 Hz; the beam's 30 modes reach
    over 1 kHz: the run must stop "failed" at the first exploded step, the steps before it
    finite and kept, the message naming the step, time, mode and the limit."""
    with pytest.warns(InputWarning, match="conditionally stable"):
        sc = Scenario.from_dict(UNSTABLE)
    f_lim = f_critical(0.01, 0.5, 0.002)
    assert np.max(sc.bridge.frequencies) > f_lim  # the premise: some modes are unstable
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    try:
        h = integrate(system, compiled=compiled)
    except StepFailure as exc:  # (how the compiled loop reports a failed run)
        h = exc.history
        h.status, h.message = "failed", str(exc)
    assert h.status == "failed"
    n = h.steps_done
    assert 1 < n < system.n_steps
    assert f"diverged at step {n} (t = {system.time[n]:.5f} s)" in h.message
    assert f"stable only below {f_lim:.4g} Hz" in h.message
    mode = int(h.message.split("of mode ")[1].split()[0])
    assert sc.bridge.frequencies[mode - 1] > f_lim  # the mode named is an unstable one
    for arr in (h.q, h.qd, h.qa, h.u, h.ua, h.P):
        assert np.isfinite(arr[:n]).all()


def test_a_diverging_vehicle_is_named_as_in_the_results_file():
    """A divergence in a vehicle DOF or at a rail input names them as the results file does
    (``train1/car01/body.z``, ``train1/car01/axle1.z``), not by internal labels."""
    from vbi3d.solve.divergence import first_bad
    from vbi3d.solve.engine import _start

    sc = Scenario.from_dict(scenario())
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    h = _start(system)
    for arr in (h.q, h.qd, h.qa, h.u, h.ua, h.P):
        arr[:4] = 0.0
    j = system.dof_names.index("train1/car01/body.z")
    h.u[3, j] = np.nan
    step, message = first_bad(system, h, 1, 4)
    assert step == 3 and "vehicle DOF train1/car01/body.z" in message
    h.u[3, j] = 0.0
    h.P[2, 0] = np.inf
    step, message = first_bad(system, h, 1, 4)
    assert step == 2 and f"wheel-rail force at {system.input_names[0]}" in message
    assert system.input_names[0].startswith("train1/car01/")


def test_unstable_run_from_the_cli_is_failed_exit_1(tmp_path, capsys):
    """``vbi3d run`` of the unstable scenario: exit 1, "failed" in the file, never NaN."""
    from test_fuzz import dumps

    path = tmp_path / "unstable.toml"
    path.write_text(dumps(UNSTABLE))
    out = tmp_path / "unstable.h5"
    assert main(["run", str(path), "-o", str(out), "--quiet"]) == 1
    err = capsys.readouterr()
    assert "the run diverged at step" in err.out and "Traceback" not in err.err
    r = vbi3d.load(out)
    assert r.status == "failed" and "diverged" in r.message
    assert np.isfinite(r["bridge/modal/q"]).all() and len(r.time) > 1


def test_conditionally_stable_run_below_the_limit_finishes():
    """The same beta with every mode below the limit (3 modes, highest 33 Hz < 162 Hz) is
    integrated to the end: the check does not stop a stable run."""
    with pytest.warns(InputWarning):
        sc = Scenario.from_dict(scenario(analysis__newmark_beta=0.01))
    assert np.max(sc.bridge.frequencies) < f_critical(0.01, 0.5, 0.002)
    r = vbi3d.run(sc)
    assert r.status == "finished"


# -- budget -----------------------------------------------------------------------------------
@pytest.mark.parametrize("changes", [{}, {"analysis__dt_s": None},
                                     {"analysis__approach_m": 300.0, "train__0": None}])
def test_budget_steps_are_the_time_grid_of_build_system(changes):
    """The estimate's step count is build_system's, with dt given or the default one."""
    d = scenario(**{k: v for k, v in changes.items() if k != "train__0"})
    if "train__0" in changes:
        d["train"][0]["entry_time_s"] = 0.3
    sc = Scenario.from_dict(d)
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    est = estimate(sc)
    assert est.n_steps == system.n_steps
    assert est.dt == pytest.approx(system.newmark.dt, rel=1e-12)


def test_budget_steps_on_a_track_structure_are_build_systems():
    """On a track structure the default step also resolves the wheels' passing of the rail
    elements (v / l_e): the quick start's 0.43 ms step, not the coarser step of the vehicles
    alone, which the estimate took before (9,549 steps instead of 11,726)."""
    sc = Scenario.from_file(Path(__file__).parents[1] / "examples" / "double_track_viaduct.toml")
    assert any(getattr(t, "structure", None) is not None for t in sc.tracks)
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    est = estimate(sc)
    assert est.n_steps == system.n_steps
    assert est.dt == pytest.approx(system.newmark.dt, rel=1e-12)


def test_budget_refuses_a_run_beyond_memory_naming_its_keys(monkeypatch):
    """A limit of 1 MiB: 592 steps of the base fit, 0.2 s of extra free vibration (100 more
    steps, about 23 KiB) still fit, 1000 s do not; the message names the key and the figure."""
    monkeypatch.setenv("VBI3D_MEMORY_LIMIT_GIB", str(2.0**-10))
    Scenario.from_dict(scenario(analysis__free_vibration_s=0.3))
    with pytest.raises(InputError, match=r"free_vibration_s") as exc:
        Scenario.from_dict(scenario(analysis__free_vibration_s=1000.0))
    # approach 25 m and the 20 m deck at 150 km/h, then 1000 s: ceil(t / 2 ms) + 1 steps
    steps = math.ceil((45.0 / (150.0 / 3.6) + 1000.0) / 0.002) + 1
    assert "GiB" in str(exc.value) and f"{steps:,} steps" in str(exc.value)
    with pytest.raises(InputError, match=r"speed_kmh"):
        Scenario.from_dict(scenario()).with_speed(0.5)
    monkeypatch.setenv("VBI3D_MEMORY_WARN_GIB", str(2.0**-20))
    monkeypatch.setenv("VBI3D_MEMORY_LIMIT_GIB", "100")
    with pytest.warns(InputWarning, match="will hold about"):
        Scenario.from_dict(scenario())


def test_budget_refuses_too_many_steps(monkeypatch):
    monkeypatch.setenv("VBI3D_MAX_STEPS", "1000")
    Scenario.from_dict(scenario())  # 592 steps
    with pytest.raises(InputError, match="more than 1e[+]03 steps.*dt_s"):
        Scenario.from_dict(scenario(analysis__dt_s=0.001))  # 1182


# -- absurd but valid -------------------------------------------------------------------------
@pytest.mark.parametrize("changes,words", [
    ({"bridge__damping_ratio": 1.5}, "critical damping"),
    ({"analysis__tolerance": 0.01}, "0.1 %"),
    ({"train__0__speed_kmh": 700.0}, "600 km/h"),
])
def test_absurd_values_warn(changes, words):
    d = scenario()
    for path, value in changes.items():
        node = d
        *parents, key = path.split("__")
        for p in parents:
            node = node[int(p)] if p.isdigit() else node[p]
        node[key] = value
    with pytest.warns(InputWarning, match=words):
        Scenario.from_dict(d)


def test_far_eccentricity_warns():
    d = scenario()
    d["track"] = [{"name": "T1", "eccentricity_m": 12.0}]
    with pytest.warns(InputWarning, match="no deck width"):
        Scenario.from_dict(d)


def test_warning_is_one_line_on_the_cli(tmp_path, capsys):
    from test_fuzz import dumps

    path = tmp_path / "s.toml"
    path.write_text(dumps(scenario(bridge__damping_ratio=1.5)))
    assert main(["run", str(path), "-o", str(tmp_path / "s.h5"), "--quiet"]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "warning" in line]
    assert len(lines) == 1 and lines[0].startswith("vbi3d: warning: ")
    assert 'key "damping_ratio"' in lines[0] and str(path) in lines[0]


# -- the command line's last resort -----------------------------------------------------------
def test_a_bug_is_one_line_and_the_traceback_only_with_debug(monkeypatch, capsys, tmp_path):
    import vbi3d.cli.run as run_cli

    def broken(args):
        return {}["no such key"]

    monkeypatch.setattr(run_cli, "_run", broken)
    assert main(["run", "x.toml"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: KeyError" in err
    assert "bug in vbi3d" in err and "--debug" in err and "Traceback" not in err
    assert main(["run", "x.toml", "--debug"]) == 3
    assert "Traceback" in capsys.readouterr().err


def test_misspelt_required_key_is_named():
    """``speed_kph``: the unknown key is named with the key it should be, not "speed_kmh is
    required"."""
    d = scenario()
    d["train"][0]["speed_kph"] = d["train"][0].pop("speed_kmh")
    with pytest.raises(InputError, match=r'key "speed_kph": unknown key \(did you mean '
                                         r'"speed_kmh"\?\)'):
        Scenario.from_dict(d)


def test_a_failed_run_file_is_still_evaluated(tmp_path, capsys):
    """The file of a diverged run holds finite steps: check reads it (exit 1: the run did not
    finish) rather than refusing it."""
    from test_fuzz import dumps

    path = tmp_path / "unstable.toml"
    path.write_text(dumps(UNSTABLE))
    out = tmp_path / "u.h5"
    main(["run", str(path), "-o", str(out), "--quiet"])
    capsys.readouterr()
    rc = main(["check", str(out)])
    err = capsys.readouterr().err
    assert "Traceback" not in err and "error" not in err
    assert rc in (0, 1)


@pytest.mark.parametrize("command", [["run"], ["sweep", "--speeds", "100"], ["modes"]])
def test_an_empty_output_name_is_refused(command, tmp_path, capsys):
    """`-o ""` is not "the default place": refused before any work, nothing written."""
    from pathlib import Path

    example = Path(__file__).parents[1] / "examples" / "double_track_viaduct.toml"
    scenario = tmp_path / "s.toml"
    scenario.write_text(example.read_text())
    assert main([command[0], str(scenario), "-o", "", *command[1:]]) == 2
    assert "-o/--output is empty" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@pytest.mark.filterwarnings("ignore::vbi3d.config.InputWarning")
@pytest.mark.parametrize("compiled", [True, False])
def test_unstable_run_on_a_track_structure_stops_failed(compiled):
    """The same unstable Newmark scheme on the ballasted track (its rails' modes reach kHz):
    both track loops stop "failed" at the first exploded step, the steps before it finite."""
    d = copy.deepcopy(UNSTABLE)
    d["track"] = [{"name": "T1", "structure": "zhai-2004-ballasted"}]
    sc = Scenario.from_dict(d)
    system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
    h = integrate(system, compiled=compiled)
    assert h.status == "failed" and "diverged at step" in h.message
    n = h.steps_done
    assert 1 < n < system.n_steps
    for arr in (h.q, h.u, h.P, h.rail):
        assert np.isfinite(arr[:n]).all()
