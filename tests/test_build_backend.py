"""The build backend (_build/backend.py): a wheel's build asks for what compiling the loops
imports, an editable install for setuptools' requirements alone (it compiles on its first run),
and a wheel without the compile (VBI3D_PRECOMPILE=0) for no more."""

import importlib.util
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def backend(monkeypatch):
    path = ROOT / "_build" / "backend.py"
    if not path.is_file():
        pytest.skip("not a source checkout")
    monkeypatch.chdir(ROOT)  # (setuptools' hooks read the project in the current folder)
    monkeypatch.syspath_prepend(str(path.parent))  # (pyproject's backend-path)
    spec = importlib.util.spec_from_file_location("_vbi3d_backend", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _names(requirements):
    return {r.split(";")[0].split(">")[0].split("=")[0].strip() for r in requirements}


def test_a_wheel_asks_for_the_compile_an_editable_install_does_not(backend, monkeypatch):
    # (setuptools' own answer reads pyproject.toml with the build environment's setuptools,
    # not necessarily this one's: it is not what is tested here)
    monkeypatch.setattr(backend._setuptools, "get_requires_for_build_wheel",
                        lambda config_settings=None: ["wheel"])
    monkeypatch.delenv("VBI3D_PRECOMPILE", raising=False)
    assert {"numpy", "scipy", "numba"} <= _names(backend.get_requires_for_build_wheel())
    # an editable install and an sdist: setuptools' hooks as they are
    assert backend.get_requires_for_build_editable is \
        backend._setuptools.get_requires_for_build_editable
    assert backend.get_requires_for_build_sdist is backend._setuptools.get_requires_for_build_sdist
    monkeypatch.setenv("VBI3D_PRECOMPILE", "0")
    assert _names(backend.get_requires_for_build_wheel()) == {"wheel"}


def test_the_hook_is_setuptools_build_py_and_the_sdist_carries_it(backend):
    """pyproject.toml names the hook as setuptools' build_py command; MANIFEST.in puts the
    backend into the sdist (a wheel built from an sdist without it fails)."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib

    cmd = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["cmdclass"]
    assert cmd["build_py"] == "backend.BuildWithCompiledLoops"
    from setuptools.command.build_py import build_py

    assert issubclass(backend.BuildWithCompiledLoops, build_py)
    assert os.path.isfile(ROOT / "MANIFEST.in")
    assert "graft _build" in (ROOT / "MANIFEST.in").read_text()
