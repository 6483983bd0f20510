"""Draw docs/vehicles_car15.png: side and end views of a 15-DOF car, from the model itself.

Bodies are drawn at their centres of gravity, every spring-damper element as a line between
its two attachment points (so the figure shows what the assembler built).  Run from the
repository root: ``python docs/vehicle_schematic.py``.
"""

from pathlib import Path

import numpy as np

from vbi3d.vehicle import load_vehicle


def _ends(model, el):
    """Ends of an element for drawing: at the attachment point's x (or y), between the heights
    of the two bodies' centres of gravity (attachment points of both bodies coincide)."""
    out = []
    for p in (el.first, el.second):
        if p.body is None:
            x = model.front_x - model.axle_offsets[p.axle]
            out.append(np.array([x, 0.75 if p.side == "left" else -0.75, -0.15]))
        else:
            b = next(b for b in model.bodies if b.name == p.body)
            at = np.array(b.position) + np.array(p.lever)
            out.append(np.array([at[0], at[1], _level(b)]))
    return out


def _level(body):
    """Drawing height (not to scale): wheelsets 0, bogies 1, car bodies 2.2."""
    return 0.0 if body.axle is not None else (1.0 if body.name.startswith("bogie") else 2.2)


def _spring(ax, a, b, colour, dashed):
    """A zig-zag spring from a to b (2D points)."""
    t = np.linspace(0.0, 1.0, 41)
    d = b - a
    n = np.array([-d[1], d[0]]) / (np.hypot(*d) or 1.0)
    wiggle = 0.06 * np.sign(np.sin(t * 8 * np.pi)) * ((t > 0.2) & (t < 0.8))
    pts = a[None, :] + t[:, None] * d[None, :] + wiggle[:, None] * n[None, :]
    ax.plot(pts[:, 0], pts[:, 1], "--" if dashed else "-", color=colour, lw=1.0)


def visualize(name="ice3-trailer-car", path=None):
    path = Path(__file__).with_name("vehicles_car15.png") if path is None else path
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = load_vehicle(name)
    fig, (side, end) = plt.subplots(1, 2, figsize=(12, 3.4),
                                    gridspec_kw={"width_ratios": [2.6, 1]})
    colours = {"primary": "tab:blue", "secondary": "tab:orange", "contact": "tab:green"}
    for el in m.elements:
        a, b = _ends(m, el)
        kind = el.name.split(".")[0]
        if el.direction == "z":
            _spring(side, a[[0, 2]], b[[0, 2]], colours.get(kind, "k"), False)
            _spring(end, a[[1, 2]], b[[1, 2]], colours.get(kind, "k"), False)
        else:  # lateral springs: drawn in the end view, horizontal, at the lower body height
            zmid = 0.5 * (a[2] + b[2])
            _spring(end, np.array([a[1], zmid]), np.array([a[1] + 0.35 * np.sign(a[1] or 1),
                                                           zmid]), colours.get(kind, "k"), True)
    for b in m.bodies:
        x, y, _ = b.position
        z = _level(b)
        if b.name == "body":
            side.plot([-m.length / 2, m.length / 2], [z, z], color="k", lw=3)
            end.plot([-1.4, 1.4], [z, z], color="k", lw=3)
        elif b.name.startswith("bogie"):
            side.plot([x - 1.6, x + 1.6], [z, z], color="0.3", lw=2.5)
            end.plot([-1.1, 1.1], [z, z], color="0.3", lw=2.5)
        else:
            side.plot([x], [0.0], "o", ms=12, mfc="none", color="0.3")
            end.plot([-0.75, 0.75], [0.0, 0.0], color="0.3", lw=2.0)
        kind = "rail-following" if b.follows_rail else ", ".join(b.dofs)
        if b.name in ("body", "bogie1", "ws1"):
            side.annotate(f"{b.name} ({kind})", (x, z), textcoords="offset points",
                          xytext=(4, 6), fontsize=7)
    side.axhline(0.0, color="0.6", lw=0.8)
    side.set_xlabel("x forward [m]")
    side.set_ylabel("z (levels not to scale)")
    side.set_title(f"{m.name} (car15): side view; blue primary, orange secondary", fontsize=9)
    end.set_xlabel("y left [m]")
    end.set_title("end view (dashed: lateral springs)", fontsize=9)
    for ax in (side, end):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


if __name__ == "__main__":
    print(visualize())
