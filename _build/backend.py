"""The build backend: setuptools', with a wheel that carries the compiled time-step loops.

The project is configured in pyproject.toml; this module extends setuptools' backend in two
ways. Its ``build_py`` (``[tool.setuptools.cmdclass]``), after the package is copied into the
build folder, compiles the loops there (:func:`vbi3d.precompile.compile_loops`, in a separate
interpreter), so that numba's cache lies in the wheel next to the modules and the first run
after ``pip install .`` does not wait for the compiler. And a wheel's build asks for what that
compile imports (numpy, scipy, numba, threadpoolctl) on top of setuptools' requirements, while
an editable install or an sdist asks for setuptools' alone: an editable install keeps numba's
cache in the source tree, compiled on the first run.

Numba's cache holds code for the CPU and the numba version that built it: elsewhere the loops
are compiled on their first use, as without it. ``VBI3D_PRECOMPILE=0`` builds a wheel without
it. A failure to compile never fails the build.
"""

import os
import subprocess
import sys
import time

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F403  (the backend's other hooks, unchanged)
from setuptools.command.build_py import build_py

# what vbi3d.precompile imports to run its cases: run-time dependencies of a run, by name
# (their bounds are pyproject.toml's; the newest of each, which pip also installs beside it)
_COMPILE_REQUIRES = ["numpy", "scipy", "numba", "threadpoolctl", "tomli; python_version < '3.11'"]


def _precompile() -> bool:
    return os.environ.get("VBI3D_PRECOMPILE") != "0"


def get_requires_for_build_wheel(config_settings=None):
    extra = _COMPILE_REQUIRES if _precompile() else []
    return _setuptools.get_requires_for_build_wheel(config_settings) + extra


class BuildWithCompiledLoops(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False) or not _precompile():
            return
        # (pip's isolated build environment is on PYTHONPATH: keep it after the build folder)
        path = os.pathsep.join(p for p in (os.path.abspath(self.build_lib),
                                           os.environ.get("PYTHONPATH")) if p)
        env = dict(os.environ, PYTHONPATH=path, PYTHONDONTWRITEBYTECODE="1",
                   PYTHONWARNINGS="ignore")
        env.pop("NUMBA_CACHE_DIR", None)  # numba's cache next to the modules, in the wheel
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c",
             "from vbi3d.precompile import compile_loops; compile_loops()"],
            env=env, cwd=self.build_lib, capture_output=True, text=True)
        if done.returncode == 0:
            print(f"vbi3d: time-step loops compiled into the wheel "
                  f"({time.perf_counter() - t0:.0f} s)")
        else:
            tail = (done.stderr or done.stdout).strip().splitlines()[-1:]
            print(f"vbi3d: loops not compiled into the wheel (compiled on the first run): "
                  f"{tail[0] if tail else done.returncode}")
