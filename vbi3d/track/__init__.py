"""Track irregularities: FRA semi-periodic profiles and random profiles from standard PSDs.

>>> from vbi3d.track import Irregularity
>>> irr = Irregularity.fra_semi_periodic(6, x_start=-100.0, x_end=300.0, seed=1)
>>> values, slopes = irr.at([0.0, 1.0])          # components, rails z_L, z_R, y_L, y_R [m]

See ``docs/irregularities.md``.
"""

from vbi3d.track.from_table import KINDS, irregularity_from_table, register_kind
from vbi3d.track.irregularity import (
    RAILS,
    CosineSum,
    HermiteTable,
    Irregularity,
    RailGeometry,
    Taper,
    Zero,
)
from vbi3d.track.psd import COMPONENTS, SPECTRA, get_spectrum, register_spectrum
from vbi3d.track.semi_periodic import FRA_MAX_DEVIATION

__all__ = [
    "COMPONENTS",
    "FRA_MAX_DEVIATION",
    "KINDS",
    "RAILS",
    "SPECTRA",
    "CosineSum",
    "HermiteTable",
    "Irregularity",
    "RailGeometry",
    "Taper",
    "Zero",
    "get_spectrum",
    "irregularity_from_table",
    "register_kind",
    "register_spectrum",
]
