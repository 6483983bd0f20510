"""Runs where wheels lift: the law lifting them against condensing them open.

The KTX articulated group (10 bodies, 11 shared bogies, 22 wheelsets: 171 DOFs, 88 contacts)
over the 40 m girder of examples/ktx_girder (after Dinh et al.) at 150 km/h on the full FRA
class 6 semi-periodic profile (sleeper-step harmonics on): its wheels lift in most steps.  Run
two ways on the same problem: the nonlinear law lifting the wheels within the step (the
default: nothing is condensed or redone), and every change of the set of lifted wheels
condensing the group again, repacking the kernel's tables and redoing the step
(``vbi3d.solve.wheels.LAW_LIFTS = False``, the way of wheels with spin creep moments and of
the linear contact).

Prints a table and, last, one JSON line per way: wall_s (the run, set-up included), steps,
lifted_steps, condensations, per_change_ms (wall time per condensation, all included).

    python benchmarks/contact_changes.py [--speed-kmh 150] [--only law|condense]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import vbi3d
from vbi3d.config import load_toml
from vbi3d.scenario import Scenario
from vbi3d.solve import system as system_module
from vbi3d.solve import wheels

SCENARIO = Path(__file__).resolve().parents[1] / "examples" / "ktx_girder" / "ktx_girder.toml"


def run(sc, law_lifts: bool) -> dict:
    wheels.LAW_LIFTS = law_lifts  # (the wheel laws are cached per model and this switch)
    calls = 0
    condense = system_module.condense

    def counting(*a, **k):
        nonlocal calls
        calls += 1
        return condense(*a, **k)

    system_module.condense = counting
    try:
        t0 = time.perf_counter()
        r = vbi3d.run(sc)
        wall = time.perf_counter() - t0
    finally:
        system_module.condense = condense
        wheels.LAW_LIFTS = True
    s = r.summary()
    return {"way": "law" if law_lifts else "condense", "wall_s": round(wall, 2),
            "steps": len(r.time) - 1, "lifted_steps": int(s["wheel_lift_steps"]),
            "condensations": calls, "per_change_ms": round(1e3 * wall / max(calls, 1), 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed-kmh", type=float, default=150.0)
    ap.add_argument("--only", choices=("law", "condense"))
    args = ap.parse_args()
    data = load_toml(SCENARIO)
    data["irregularity"]["n_sleeper"] = 2          # the short harmonics that lift the wheels
    data["train"][0]["model"] = "ktx-articulated"  # the 171-DOF group alone
    data["analysis"]["free_vibration_s"] = 0.1
    sc = Scenario.from_dict(data, source=str(SCENARIO)).with_speed(args.speed_kmh)
    vbi3d.run(sc.with_analysis(free_vibration=0.0, approach=1.0))  # JIT / cache load
    ways = [args.only == "law"] if args.only else [True, False]
    rows = [run(sc, way) for way in ways]
    print("| way | steps | steps with a lifted wheel | condensations | run [s] |")
    print("|---|---|---|---|---|")
    for row in rows:
        print(f"| {row['way']} | {row['steps']} | {row['lifted_steps']} | "
              f"{row['condensations']} | {row['wall_s']:.1f} |")
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
