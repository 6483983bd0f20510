"""Set-up of the bridge, and where the time of a small case goes.

Three measurements, each printed as a table and summed up in one JSON line at the end:

* ``bridge``: frame assembly and eigen-solution (``FrameBridge.from_spans`` +
  ``ModalBridge.from_frame``, 30 modes) of one 40 m span of 10 to 640 elements: the time, the
  time of the eigen-solver calls it makes, each timed alone (``eigen``: the set-up's floor),
  the exponent of time against elements (a least-squares fit from 40 elements on) and, with
  ``--against FILE`` (another version of ``vbi3d/bridge/frame.py``, e.g. ``git show
  REV:vbi3d/bridge/frame.py > /tmp/frame_rev.py``), the other version's time measured in the
  same loop, the two alternating, and how far its modes are from this version's;
* ``solver``: the dense and the sparse (ARPACK) eigen-solution of one structure of n DOFs,
  side by side, which is where ``_DENSE_LIMIT`` comes from, and their agreement;
* ``cases``: two small runs, a 2D car over a 50 m span and a moving-load train (ten axles)
  over a 25 m span, each split into scenario (parsing, bridge modes, vehicles), system
  (``build_system``), stepping (``integrate``) and result (``build_result``): the share of the
  time outside the stepping; with ``--against``, also with the scenario's bridge built by the
  other ``frame.py``.

Every figure is the fastest of ``--repeat`` repetitions of CPU time (``time.process_time``,
one BLAS thread): on a shared machine the fastest is the cost without the other jobs.

    python benchmarks/setup_small.py [--against /tmp/frame_rev.py] [--repeat 9]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time

import numpy as np

SPAN = 40.0
N_MODES = 30
SECTION = dict(E=3.5e10, G=1.5e10, A=8.0, Iy=8.0, Iz=30.0, J=10.0, mass=2.0e4, polar_mass=3.0e5)
SECTION_KEYS = {"E_Pa": 3.5e10, "G_Pa": 1.5e10, "A_m2": 8.0, "Iy_m4": 8.0, "Iz_m4": 30.0,
                "J_m4": 10.0, "mass_kg_per_m": 2.0e4, "polar_mass_kgm2_per_m": 3.0e5}


def _load_frame(path):
    spec = importlib.util.spec_from_file_location("vbi3d.bridge._frame_other", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # (dataclasses look their module up)
    spec.loader.exec_module(mod)
    return mod


def _best(fn, repeat):
    """Fastest CPU time of ``repeat`` calls [s] and the last call's value."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def _bridge_of(frame_mod, n_el):
    from vbi3d.bridge.modal import ModalBridge
    from vbi3d.bridge.section import Section

    def build():
        fr = frame_mod.FrameBridge.from_spans([SPAN], Section(**SECTION), elements_per_span=n_el)
        return ModalBridge.from_frame(fr, n_modes=N_MODES, damping=0.02)
    return build


def _agreement(a, b) -> tuple[float, float]:
    """Largest relative frequency difference and largest difference of the mode shapes'
    projectors (sign-free; tied modes compared as a group), relative to the projector's size."""
    fa, fb = np.asarray(a.frequencies), np.asarray(b.frequencies)
    df = float(np.max(np.abs(fb / fa - 1.0)))
    Sa, Sb = a.nodal_shapes, b.nodal_shapes
    worst, i = 0.0, 0
    while i < len(fa):
        j = i + 1
        while j < len(fa) and abs(fa[j] / fa[i] - 1.0) < 1e-9:
            j += 1
        Pa, Pb = Sa[:, i:j] @ Sa[:, i:j].T, Sb[:, i:j] @ Sb[:, i:j].T
        worst = max(worst, float(np.max(np.abs(Pa - Pb)) / np.max(np.abs(Pa))))
        i = j
    return df, worst


def _solver_floor(frame_mod, n_el, repeat) -> float:
    """CPU time [s] of the eigen-solver calls (``_eigs``) one set-up makes, each timed alone."""
    from vbi3d.bridge.section import Section

    calls, solve = [], frame_mod._eigs

    def record(K, M, *rest):
        calls.append((K.copy(), M.copy(), *rest))
        return solve(K, M, *rest)

    frame_mod._eigs = record
    try:
        frame_mod.FrameBridge.from_spans([SPAN], Section(**SECTION),
                                         elements_per_span=n_el).modes(n_modes=N_MODES)
    finally:
        frame_mod._eigs = solve
    return sum(_best(lambda c=c: solve(*c), repeat)[0] for c in calls)


def bench_bridge(args) -> dict:
    import vbi3d.bridge.frame as this

    other = _load_frame(args.against) if args.against else None
    rows = []
    print(f"bridge set-up: one {SPAN:.0f} m span, {N_MODES} modes "
          f"(fastest of {args.repeat}, CPU time)")
    head = f"{'elements':>8} {'this [ms]':>10} {'eigen [ms]':>11}"
    if other:
        head += f" {'other [ms]':>11} {'ratio':>6} {'df/f':>8} {'shapes':>8}"
    print(head)
    for n_el in args.elements:
        rep = args.repeat if n_el <= 160 else max(3, args.repeat // 3)
        new_fn = _bridge_of(this, n_el)
        t_new, t_old = np.inf, np.inf
        for _ in range(rep):  # the two alternate, so a slow spell hits both
            t, b_new = _best(new_fn, 1)
            t_new = min(t_new, t)
            if other:
                t, b_old = _best(_bridge_of(other, n_el), 1)
                t_old = min(t_old, t)
        t_eig = _solver_floor(this, n_el, rep)
        row = {"elements": n_el, "this_ms": round(1e3 * t_new, 3),
               "eigen_ms": round(1e3 * t_eig, 3)}
        line = f"{n_el:8d} {1e3 * t_new:10.2f} {1e3 * t_eig:11.2f}"
        if other:
            df, ds = _agreement(b_old, b_new)
            row.update(other_ms=round(1e3 * t_old, 3), ratio=round(t_old / t_new, 2),
                       df=df, dshape=ds)
            line += f" {1e3 * t_old:11.2f} {t_old / t_new:6.1f} {df:8.1e} {ds:8.1e}"
        rows.append(row)
        print(line)
    n = np.array([r["elements"] for r in rows], dtype=float)
    fit = n >= 40
    out = {"rows": rows}
    for key in ("this_ms", "other_ms"):
        if key in rows[0] and fit.sum() >= 2:
            t = np.array([r[key] for r in rows])
            out[f"exponent_{key[:-3]}"] = round(float(np.polyfit(np.log(n[fit]),
                                                                 np.log(t[fit]), 1)[0]), 2)
    print("time ~ elements^p from 40 elements on: "
          + ", ".join(f"{k[9:]} p = {v}" for k, v in out.items() if k.startswith("exponent")))
    return out


def bench_solver(args) -> dict:
    """Dense and ARPACK on the largest structure (vertical bending) of spans of n elements."""
    import scipy.sparse as sp

    import vbi3d.bridge.frame as fr
    from vbi3d.bridge.section import Section

    print("\neigen-solver: the vertical-bending structure of one span, 30 modes "
          f"(dense up to {fr._DENSE_LIMIT} DOFs)")
    print(f"{'DOFs':>6} {'dense [ms]':>11} {'ARPACK [ms]':>12} {'df/f':>8}")
    rows = []
    for n_el in (20, 40, 80, 160, 320):
        frame = fr.FrameBridge.from_spans([SPAN], Section(**SECTION), elements_per_span=n_el)
        limit, fr._DENSE_LIMIT = fr._DENSE_LIMIT, 10**9
        try:
            _, K, M = max(frame.structures(), key=lambda s: s[1].shape[0])
        finally:
            fr._DENSE_LIMIT = limit
        Ks, Ms = sp.csc_matrix(K), sp.csc_matrix(M)
        rep = max(3, args.repeat // 2)
        t_d, (lam_d, _) = _best(lambda K=K, M=M: fr._eigs(K.copy(), M.copy(), N_MODES, None),
                                rep)
        t_s, (lam_s, _) = _best(lambda K=Ks, M=Ms: fr._eigs(K, M, N_MODES, None), rep)
        df = float(np.max(np.abs(np.sqrt(lam_d / lam_s) - 1.0)))
        rows.append({"dofs": K.shape[0], "dense_ms": round(1e3 * t_d, 3),
                     "arpack_ms": round(1e3 * t_s, 3), "df": df})
        print(f"{K.shape[0]:6d} {1e3 * t_d:11.2f} {1e3 * t_s:12.2f} {df:8.1e}")
    return {"rows": rows}


def _car_2d() -> dict:
    return {
        "bridge": {"n_modes": N_MODES, "damping_ratio": 0.02,
                   "beam": {"spans_m": [50.0], "elements_per_span": 40,
                            "section": SECTION_KEYS}},
        "train": [{"model": "shinkansen-300-2d", "speed_kmh": 250.0}],
        "analysis": {"dimension": "2d"},
        "output": {"sections_m": [25.0]},
    }


def _moving_loads() -> dict:
    return {
        "bridge": {"n_modes": N_MODES, "damping_ratio": 0.01,
                   "beam": {"spans_m": [25.0], "elements_per_span": 40,
                            "section": SECTION_KEYS}},
        "train": [{"speed_kmh": 300.0, "axle_positions_m": [18.0 * k for k in range(10)],
                   "axle_loads_N": [1.7e5] * 10}],
        "analysis": {"interaction": "moving-load", "dimension": "2d"},
        "output": {"sections_m": [12.5]},
    }


def _case_parts(data, name, repeat) -> tuple[dict, int]:
    """Fastest CPU time of each part of one run [s], and its steps."""
    from vbi3d.scenario import Scenario
    from vbi3d.solve.engine import integrate
    from vbi3d.solve.result import build_result
    from vbi3d.solve.system import build_system

    parts = {"scenario": np.inf, "system": np.inf, "stepping": np.inf, "result": np.inf}
    for _ in range(repeat):
        t0 = time.process_time()
        sc = Scenario.from_dict(data, source=name)
        t1 = time.process_time()
        system = build_system(sc.bridge, list(sc.tracks), list(sc.runs), sc.analysis)
        t2 = time.process_time()
        raw = integrate(system)
        t3 = time.process_time()
        build_result(system, raw, sc)
        t4 = time.process_time()
        for k, v in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
            parts[k] = min(parts[k], v)
    return parts, int(system.n_steps)


def bench_cases(args) -> dict:
    import vbi3d.bridge.config as bridge_config

    cases = {"2D car, one 50 m span": _car_2d(),
             "moving loads (10 axles), one 25 m span": _moving_loads()}
    versions = {"this": bridge_config.FrameBridge}
    if args.against:  # the scenario's bridge built by the other frame.py
        versions["other"] = _load_frame(args.against).FrameBridge
    print("\nsmall cases: fastest of each part [ms] (kernel compiled beforehand)")
    print(f"{'case':40s} {'frame':>5} {'scenario':>9} {'system':>8} {'stepping':>9} "
          f"{'result':>8} {'total':>8} {'outside':>8} {'steps':>6}")
    out = {}
    this = bridge_config.FrameBridge
    try:
        for name, data in cases.items():
            _case_parts(data, name, 1)  # compile or load the kernel
            best = {v: None for v in versions}
            for _ in range(args.repeat):  # the versions alternate
                for v, cls in versions.items():
                    bridge_config.FrameBridge = cls
                    parts, steps = _case_parts(data, name, 1)
                    best[v] = parts if best[v] is None else {
                        k: min(best[v][k], parts[k]) for k in parts}
            for v, parts in best.items():
                total = sum(parts.values())
                outside = 1.0 - parts["stepping"] / total
                out[f"{name} [{v}]"] = {**{k: round(1e3 * x, 3) for k, x in parts.items()},
                                        "total": round(1e3 * total, 3),
                                        "outside_share": round(outside, 3), "steps": steps}
                print(f"{name:40s} {v:>5} " + " ".join(
                    f"{1e3 * x:{w}.2f}" for x, w in zip(parts.values(), (9, 8, 9, 8),
                                                        strict=True))
                      + f" {1e3 * total:8.2f} {outside:8.0%} {steps:6d}")
    finally:
        bridge_config.FrameBridge = this
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", help="another version of vbi3d/bridge/frame.py to compare")
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--elements", type=int, nargs="+", default=[10, 20, 40, 80, 160, 320, 640])
    ap.add_argument("--only", choices=("bridge", "solver", "cases"), nargs="+",
                    default=["bridge", "solver", "cases"])
    args = ap.parse_args()
    from threadpoolctl import threadpool_limits

    report = {}
    with threadpool_limits(limits=1, user_api="blas"):
        for part in args.only:
            report[part] = {"bridge": bench_bridge, "solver": bench_solver,
                            "cases": bench_cases}[part](args)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
