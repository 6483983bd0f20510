"""Plots (matplotlib, Agg backend: no screen needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_modes(bridge, path: str | Path, *, n_modes: int = 6, line: str | None = None) -> Path:
    """Vertical, lateral and twist shapes of the first modes along a line of the deck."""
    plt = _pyplot()
    n = min(n_modes, bridge.n_modes)
    track = bridge.track(line=line)
    x0, x1 = track.line.x_start, track.line.x_end
    x = np.linspace(x0, x1, 801)
    s = track.shapes(x)
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.6 * n + 0.6), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(x, s.z[i], label="vertical z")
        ax.plot(x, s.y[i], label="lateral y")
        ax.plot(x, s.rx[i], label="twist rx [rad]")
        ax.axhline(0.0, color="0.7", lw=0.5)
        ax.set_ylabel(f"mode {i + 1}")
        ax.set_title(f"{bridge.frequencies[i]:.3f} Hz, {bridge.types[i]}", fontsize=9, loc="right")
    axes[0, 0].legend(fontsize=8, ncol=3, loc="upper left")
    axes[-1, 0].set_xlabel("x [m]")
    fig.suptitle("Mass-normalised mode shapes along the deck")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
