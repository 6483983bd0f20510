"""``vbi3d modes SCENARIO.toml``: the bridge's modes as a table, VTU shapes and a PNG plot."""

from __future__ import annotations

import json
from pathlib import Path

from vbi3d.config import Table, load_toml, positive_int


def register(sub) -> None:
    p = sub.add_parser(
        "modes",
        help="natural frequencies and mode shapes of a scenario's bridge",
        description="Compute (or import) the bridge modes of SCENARIO.toml; print the table, "
        "write the shapes as VTU and a PNG plot of the first modes.",
    )
    p.add_argument("scenario", help="scenario file (TOML) with a [bridge] table")
    p.add_argument("-o", "--output", help="output folder (default: <scenario>_modes/ beside it)")
    p.add_argument("--json", action="store_true", help="print the table as JSON only")
    p.add_argument("--plot-modes", type=positive_int, default=6, help="modes in the PNG plot (default 6)")
    p.add_argument("--no-files", action="store_true", help="do not write VTU and PNG files")
    p.set_defaults(func=_modes)


def load_bridge(path: str):
    from vbi3d.bridge.config import bridge_from_table

    data = load_toml(path)
    if "bridge" not in data:
        raise Table(data, path, schema="scenario").error("bridge", "is required but missing")
    return bridge_from_table(Table(data["bridge"], path, "bridge", schema="scenario"))


def _modes(args) -> int:
    bridge = load_bridge(args.scenario)
    rows = bridge.table()
    files = []
    if not args.no_files:
        out = Path(args.output) if args.output else _default_folder(args.scenario)
        out.mkdir(parents=True, exist_ok=True)
        files = write_mode_files(bridge, out, n_plot=args.plot_modes)
    if args.json:
        from vbi3d.solve.result import provenance

        print(json.dumps({"modes": rows, "provenance": provenance()}, indent=1))
        return 0
    print(f"{'mode':>4}  {'f [Hz]':>9}  {'type':<10}  {'zeta':>6}  {'m_eff z':>8}  {'m_eff y':>8}  {'m_eff rx':>8}")
    for r in rows:
        eff = [r.get(f"effective_mass_{k}") for k in ("z", "y", "rx")]
        eff_txt = "  ".join(f"{v:8.3f}" if v is not None else f"{'-':>8}" for v in eff)
        print(
            f"{r['mode']:>4}  {r['frequency_hz']:9.4f}  {r['type']:<10}  "
            f"{r['damping_ratio']:6.3f}  {eff_txt}"
        )
    for f in files:
        print(f"wrote {f}")
    return 0


def _default_folder(scenario: str) -> Path:
    p = Path(scenario)
    return p.with_name(p.stem + "_modes")


def write_mode_files(bridge, folder: Path, *, n_plot: int = 6) -> list[Path]:
    """Write ``modes.vtu`` (the frame's nodal shapes; for imported modes the shapes along the
    bridge's lines) and ``modes.png``; return the paths written."""
    from vbi3d.io.write import write_line_vtu, write_vtu
    from vbi3d.post.plots import plot_modes

    path = folder / "modes.vtu"
    if bridge.frame is not None:
        write_vtu(path, bridge.frame, bridge)
    else:
        write_line_vtu(path, bridge)
    files = [path]
    path = folder / "modes.png"
    plot_modes(bridge, path, n_modes=n_plot)
    files.append(path)
    return files
