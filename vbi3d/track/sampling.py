"""A scenario's irregularity sampled along the track: the columns of ``vbi3d track``.

:func:`scenario_irregularity` reads only ``[irregularity]`` and ``[bridge.beam] spans_m`` of a
scenario file (other tables are left to their own readers); :func:`sample` evaluates the profile
at evenly spaced positions over its extent; :func:`write_csv` writes the columns
:data:`CSV_COLUMNS`.  All values SI (m).  The figure of the same columns is
:func:`vbi3d.post.plots.plot_irregularity_profile`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from vbi3d.config import Table, load_toml
from vbi3d.track.from_table import irregularity_from_table
from vbi3d.track.irregularity import Irregularity

__all__ = ["CSV_COLUMNS", "DEFAULT_APPROACH", "sample", "scenario_irregularity", "write_csv"]

DEFAULT_APPROACH = 100.0
"""Approach and exit track length added to each side of the bridge [m]."""

CSV_COLUMNS = ("x_m", "elevation_m", "alignment_m", "cross_level_m", "gauge_m",
               "z_left_m", "z_right_m", "y_left_m", "y_right_m")


def scenario_irregularity(path: Path, approach: float = DEFAULT_APPROACH):
    """Irregularity of a scenario file and the bridge extent (0, L) [m] or None.

    The extent is ``x_start_m`` / ``x_end_m`` of ``[irregularity]`` if given, else the bridge
    (sum of ``[bridge.beam] spans_m``) plus ``approach`` metres on each side.
    """
    root = Table(load_toml(path), source=str(path), schema="scenario")
    if "irregularity" not in root:
        raise root.error("irregularity", "is required: the scenario has no [irregularity] table")
    table = root.table("irregularity")
    bridge = None
    x_start = x_end = None
    if "bridge" in root:
        beam = root.table("bridge").table("beam", {})
        if "spans_m" in beam:
            length = sum(beam.floats("spans_m", positive=True))
            bridge = (0.0, length)
            x_start, x_end = -approach, length + approach
    return irregularity_from_table(table, x_start, x_end), bridge


def sample(irr: Irregularity, dx: float | None = None, max_points: int = 2_000_000):
    """Positions [m] and the nine CSV columns (one array each) over the extent.

    ``dx`` [m] defaults to the shortest wavelength / 10 (at most 1/1000 of the extent, at least
    1 mm); at most ``max_points`` positions.
    """
    lo, hi = irr.taper.x_start, irr.taper.x_end
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError("the irregularity has no finite extent to sample")
    if dx is None:
        dx = max(min(irr.min_wavelength / 10.0, (hi - lo) / 1000.0), 1e-3)
    n = min(max_points, math.ceil((hi - lo) / dx) + 1)
    x = np.linspace(lo, hi, n)
    values, _ = irr.sampled().at(x)
    cols = [x, values.elevation, values.alignment, values.cross_level, values.gauge,
            values.z_left, values.z_right, values.y_left, values.y_right]
    return cols


def write_csv(path: Path, cols) -> None:
    """The columns of :func:`sample` as CSV, one header row of :data:`CSV_COLUMNS`."""
    data = np.column_stack(cols)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, data, delimiter=",", header=",".join(CSV_COLUMNS), comments="",
               fmt=["%.6f"] + ["%.9e"] * (len(CSV_COLUMNS) - 1))
