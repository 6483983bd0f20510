"""The unit contract of vbi3d.

Everything inside vbi3d is SI: metres, kilograms, seconds, newtons, radians (and the units made
of them: Pa, N/m, N s/m, kg m^2, Hz).  Nothing in the solver converts units.  The only
conversions live here and are used at the edges: the CLI, file keys such as ``speed_kmh`` and
plot labels.
"""

G = 9.81
"""Standard gravity used for static loads [m/s^2]."""

KMH = 1.0 / 3.6
"""One km/h in m/s."""


def kmh_to_ms(v_kmh: float) -> float:
    """Speed in km/h to m/s."""
    return v_kmh / 3.6


def ms_to_kmh(v_ms: float) -> float:
    """Speed in m/s to km/h."""
    return v_ms * 3.6
