"""The compiled (numba) step loop, one job a module; :mod:`vbi3d.solve.kernel` is its public
face and the one to import (it also keeps numba's cache of these modules in step with their
sources, :mod:`vbi3d.solve.jit_cache`).  docs/kernel.md maps the packed arrays and the named
structures to the symbols of docs/theory.md and to the NumPy loop of ``engine.py``."""
