"""Build hook: a wheel carries the compiled time-step loops.

The project is configured in pyproject.toml; this file only extends setuptools' ``build_py``.
After the package is copied into the build folder, the loops are compiled there
(:func:`vbi3d.precompile.compile_loops`, in a separate interpreter), so that numba's
cache lies in the wheel next to the modules, and the first run after ``pip install .`` does
not wait for the compiler. Numba's cache holds code for the CPU and the numba version that
built it: elsewhere the loops are compiled on their first use, as without it. An editable
install keeps the cache in the source tree (compiled on the first run); ``VBI3D_PRECOMPILE=0``
builds a wheel without it. A failure to compile never fails the build.
"""

import os
import subprocess
import sys
import time

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildWithCompiledLoops(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False) or os.environ.get("VBI3D_PRECOMPILE") == "0":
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


setup(cmdclass={"build_py": BuildWithCompiledLoops})
