"""``vbi3d tracks``: list the bundled track structures; ``vbi3d tracks show NAME [--json]``."""

from __future__ import annotations

import json
import sys

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``tracks`` sub-command to the ``vbi3d`` parser."""
    p = subparsers.add_parser("tracks", help="list or describe bundled track structures",
                              description="List the track structures in models/tracks/ (rails, "
                                          "pads, sleepers, ballast), or show one (SI units).")
    p.set_defaults(func=_list)
    sub = p.add_subparsers(dest="tracks_command", metavar="ACTION")
    show = sub.add_parser("show", help="describe one track structure")
    show.add_argument("name", help="structure name (see `vbi3d tracks`) or path of a .toml file")
    show.add_argument("--json", action="store_true", help="print JSON for scripts")
    show.set_defaults(func=_show)


def _list(args) -> int:
    from vbi3d.track.structure import list_structures, load_structure

    print("track structures (models/tracks):")
    for name in list_structures():
        try:
            st = load_structure(name)
            info = (f"sleepers {st.spacing:.3f} m  1/beta {st.summary()['characteristic_length_m']:.2f} m"
                    f"  {st.description}")
        except Exception as exc:  # keep listing; show the problem
            info = f"error: {exc}"
        print(f"  {name:24s} {info}")
    return 0


def _show(args) -> int:
    from vbi3d.track.structure import load_structure

    data = load_structure(args.name).summary()
    if args.json:
        json.dump(data, sys.stdout, indent=1)
        print()
        return 0
    print(f"{data['name']}: {data['description']}")
    print(f"  source: {data['source']}")
    print(f"  rail (both rails): E {data['rail_E_Pa']:.4g} Pa, I {data['rail_I_m4']:.4g} m4, "
          f"{data['rail_mass_kg_per_m']:.2f} kg/m; {data['elements_per_bay']} elements per bay")
    if data["rail_beam"] == "timoshenko":
        print(f"  Timoshenko rails: kappa G A {data['rail_shear_stiffness_N']:.4g} N, "
              f"A {data['rail_area_m2']:.4g} m2")
    if data["rail_damping_ratio"]:
        hz = data["rail_damping_frequencies_hz"]
        at = (f"{hz[0]:g} and {hz[1]:g} Hz" if hz
              else "the bridge's two lowest vertical modes (as TTB-2D)")
        print(f"  rail damping: Rayleigh, {100 * data['rail_damping_ratio']:g} % at {at}")
    print(f"  sleeper spacing: {data['sleeper_spacing_m']:g} m")
    for where in ("embankment", "deck"):
        print(f"  {where} (per sleeper, top down; then {'rigid ground' if where == 'embankment' else 'the deck'}):")
        _print_layers(data[where])
    if data["transition"] is not None:
        print(f"  transition zones ({data['transition']['length_m']:g} m of each embankment "
              "next to the deck, top down):")
        _print_layers(data["transition"]["layers"])
    print("  lateral: " + ("none (lateral wheel inputs see the deck directly)"
                           if data["lateral"] is None else "rail I "
                           f"{data['lateral']['rail_I_m4']:.4g} m4"))
    print(f"  characteristic length 1/beta (embankment, static): "
          f"{data['characteristic_length_m']:.3f} m")
    formula = ("Timoshenko span s" if data["rail_beam"] == "timoshenko"
               else "(pi/s)^2 sqrt(EI/m)/(2 pi)")
    print(f"  pinned-pinned frequency {formula}: {data['pinned_pinned_hz']:.0f} Hz")
    return 0


def _print_layers(layers) -> None:
    for layer in layers:
        mass = f", on {layer['mass_below_kg']:g} kg" if layer["mass_below_kg"] else ""
        print(f"    k {layer['k_N_m']:.4g} N/m, c {layer['c_Ns_m']:.4g} N s/m{mass}")
