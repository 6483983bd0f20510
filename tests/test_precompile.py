"""``vbi3d compile`` (and the wheel's build hook, which calls the same function) leaves both
time-step loops compiled: the next run in a new process loads them instead of compiling."""

import subprocess
import sys

import pytest

from vbi3d.cli import main
from vbi3d.precompile import _case, compile_loops
from vbi3d.solve import kernel

pytestmark = pytest.mark.skipif(not kernel.AVAILABLE, reason="numba not installed")


def test_compile_leaves_both_loops_ready(capsys):
    assert main(["compile"]) == 0
    out = capsys.readouterr().out
    assert "point loop: ready" in out and "track loop: ready" in out
    # a new process finds both in numba's cache: nothing left to compile
    code = ("from vbi3d.solve import kernel, track_kernel; "
            "print(kernel.compiled_ready(False), kernel.compiled_ready(True))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.split() == ["True", "True"], done.stderr


def test_the_compile_cases_run_each_loop():
    """The point case runs on point contacts, the track case on the track structure (a car
    with wheelset DOFs would be put on a structure by default)."""
    from vbi3d.scenario import Scenario

    point, track = (Scenario.from_dict(_case(s)) for s in (False, True))
    assert point.tracks[0].structure is None and track.tracks[0].structure is not None
    assert set(compile_loops(point=False)) == {"track"}


def test_without_numba_compile_says_so(capsys, monkeypatch):
    monkeypatch.setattr(kernel, "AVAILABLE", False)
    assert main(["compile"]) == 1
    assert "numba is not installed" in capsys.readouterr().err
