"""KTX over the seed-004-like PSC girder (T1 = 0.654 s, 5 % Rayleigh, FRA class 6): mid-span
vertical (and, in 3D, lateral) envelopes and car-body accelerations vs speed, 50-300 km/h.

    python examples/ktx_girder/run_study.py                          # 3D, 50 km/h steps (slow
                                                                     # above 150 km/h: lifting wheels)
    python examples/ktx_girder/run_study.py --dimension 2d           # vertical plane, faster

Compares with the ranges read from the seed's plots (mid-span uz 18-30 mm, car vertical
0.04-0.10 g, lateral mid-span 0.10-0.16 mm, car lateral 0.10-0.18 m/s2) and plots
``study/ktx_envelope.png``.
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path

from vbi3d.config import load_toml
from vbi3d.post.sweep import parse_values, sweep
from vbi3d.scenario import Scenario

HERE = Path(__file__).resolve().parent
SCENARIO = HERE / "ktx_girder.toml"
SEED = {"uz_mm": (18.0, 30.0), "body_az_g": (0.04, 0.10), "uy_mm": (0.10, 0.16), "body_ay": (0.10, 0.18)}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speeds", default="50:300:50", help="km/h")
    p.add_argument("--dimension", default=None, choices=("2d", "3d"))
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--no-plot", action="store_true")
    args = p.parse_args(argv)
    data = copy.deepcopy(load_toml(SCENARIO))
    if args.dimension:
        data["analysis"]["dimension"] = args.dimension
    dim = data["analysis"].get("dimension", "3d")
    sc = Scenario.from_dict(data, source=str(SCENARIO))
    T = [1 / f for f in sc.bridge.frequencies[:3]]
    print("periods [s]: " + ", ".join(f"{t:.5f}" for t in T) + "   seed 004: 0.65403, 0.16469, 0.15062")
    env = sweep(sc, parse_values(args.speeds), folder=HERE / "study" / dim, workers=args.workers, force=True)
    g = 9.81
    print(f"\n{'speed':>6s} {'uz mid [mm]':>11s} {'DAF':>6s} {'uy mid [mm]':>11s} {'body az [g]':>11s} "
          f"{'body ay [m/s2]':>14s} {'min Q/Q0':>8s}")
    for r in env.rows():
        print(f"{r['speed_kmh']:6.0f} {r['mid.max_down_uz_m'] * 1e3:11.2f} {r['mid.daf_1']:6.3f} "
              f"{r['mid.max_abs_uy_m'] * 1e3:11.4f} {r['body.max_abs_az_m_s2'] / g:11.3f} "
              f"{r['body.max_abs_ay_m_s2']:14.3f} {r['min_wheel_load_ratio_1']:8.3f}")
    print(f"seed 004 (read off its plots): uz {SEED['uz_mm'][0]}-{SEED['uz_mm'][1]} mm, body az "
          f"{SEED['body_az_g'][0]}-{SEED['body_az_g'][1]} g, uy {SEED['uy_mm'][0]}-{SEED['uy_mm'][1]} mm, "
          f"body ay {SEED['body_ay'][0]}-{SEED['body_ay'][1]} m/s2")
    if not args.no_plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.2), dpi=100)
        axes[0].plot(env["speed_kmh"], env["mid.max_down_uz_m"] * 1e3, "o-", ms=4, label="vbi3d")
        axes[0].axhspan(*SEED["uz_mm"], color="0.85", label="seed 004 range")
        axes[0].set_ylabel("max mid-span uz [mm]")
        axes[1].plot(env["speed_kmh"], env["body.max_abs_az_m_s2"] / g, "o-", ms=4)
        axes[1].axhspan(*SEED["body_az_g"], color="0.85")
        axes[1].set_ylabel("max car-body az [g]")
        for ax in axes:
            ax.set_xlabel("speed [km/h]")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.suptitle(f"KTX over a 40 m girder, T1 = 0.654 s ({dim.upper()} VBI)", fontsize=10)
        fig.tight_layout()
        fig.savefig(HERE / "study" / "ktx_envelope.png")
        print(f"plot: {HERE / 'study' / 'ktx_envelope.png'}")
    return {"rows": env.rows()}


if __name__ == "__main__":
    main()
