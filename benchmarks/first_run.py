"""The quick start's first run: how long until the first step and until the results.

Runs the README's quick start (``examples/double_track_viaduct.toml``) in a new process of an
environment where vbi3d is installed, twice: on an empty numba cache (``NUMBA_CACHE_DIR`` set
to a new folder, not seeded from the install's: the loops are compiled before the first
step, as on a first run without a compiled wheel) and on the cache the install left (a wheel built by ``pip install .``
carries the loops compiled; an editable install has what earlier runs cached). ``--fresh``
first makes a new virtual environment and times ``pip install .`` of this repository into
it (the package registries must be reachable).

    python benchmarks/first_run.py --fresh          # a fresh install, then both runs
    python benchmarks/first_run.py                   # this environment
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "examples" / "double_track_viaduct.toml"

_CHILD = """
import json, os, sys, time
t0 = time.perf_counter()
from vbi3d.solve import jit_cache
if os.environ.get("NUMBA_CACHE_DIR"):  # empty cache: not seeded from the install's
    drop = jit_cache.drop_stale_entries
    jit_cache.drop_stale_entries = lambda path, installed=None: drop(path)
import vbi3d
import vbi3d.solve.run as run
first = []
call = run._Progress.__call__
def timed(self, step):
    if not first:
        first.append(time.perf_counter() - t0)
    return call(self, step)
run._Progress.__call__ = timed
result = vbi3d.run(sys.argv[1], progress=True)
print(json.dumps({"first_step_s": first[0], "results_s": time.perf_counter() - t0,
                  "finished": result.success}))
"""


def measure(python: str, cache_dir: str | None, cwd: str) -> dict:
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    t0 = time.perf_counter()
    done = subprocess.run([python, "-c", _CHILD, str(SCENARIO)], env=env, cwd=cwd,
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode:
        raise SystemExit(f"the run failed:\n{done.stderr[-2000:]}")
    out = json.loads(done.stdout.strip().splitlines()[-1])
    out["process_s"] = wall
    return out


def fresh_install(folder: Path) -> tuple[str, float]:
    subprocess.run([sys.executable, "-m", "venv", str(folder)], check=True)
    python = str(folder / "bin" / "python")
    t0 = time.perf_counter()
    subprocess.run([python, "-m", "pip", "install", "-q", str(ROOT)], check=True)
    return python, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fresh", action="store_true",
                    help="install into a new virtual environment first (timed)")
    ap.add_argument("--python", default=sys.executable,
                    help="the interpreter of the environment to measure (default: this one)")
    args = ap.parse_args()
    rows, install_s = [], None
    with tempfile.TemporaryDirectory() as tmp:
        python = args.python
        if args.fresh:
            python, install_s = fresh_install(Path(tmp) / "venv")
            print(f"pip install . into a new environment: {install_s:.1f} s")
        for name, cache in (("empty numba cache", str(Path(tmp) / "nbc")),
                            ("the install's cache", None)):
            m = measure(python, cache, tmp)
            rows.append({"cache": name, **m})
    print("| numba cache | first step [s] | results [s] | process [s] |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r['cache']} | {r['first_step_s']:.1f} | {r['results_s']:.1f} | "
              f"{r['process_s']:.1f} |")
    print(json.dumps({"install_s": install_s, "runs": rows}))


if __name__ == "__main__":
    main()
