"""The ``[irregularity]`` table of a scenario -> :class:`~vbi3d.track.Irregularity`.

Kinds are a registry keyed by the TOML ``kind``: ``"none"``, ``"fra-semi-periodic"`` and every
spectrum of :data:`vbi3d.track.psd.SPECTRA` (``"fra-psd"``, ``"german-low"``, ``"german-high"``,
``"chinese-ballastless"``).  Every key, unit and default is listed in ``docs/irregularities.md``.

Example
-------
>>> from vbi3d.config import Table
>>> t = Table({"kind": "fra-semi-periodic", "fra_class": 6, "seed": 1}, "s.toml", "irregularity")
>>> irr = irregularity_from_table(t, x_start=-100.0, x_end=232.0)
"""

from __future__ import annotations

from collections.abc import Callable

from vbi3d.config import InputError, Table
from vbi3d.track.irregularity import Irregularity
from vbi3d.track.psd import COMPONENTS, SPECTRA
from vbi3d.track.semi_periodic import FRA_MAX_DEVIATION

__all__ = ["KINDS", "irregularity_from_table", "register_kind"]

MAX_FREQUENCIES = 2**21
"""Most cosines of a random profile per component (4 components of 2**21 take 200 MB)."""

KINDS: dict[str, Callable[[Table, dict], Irregularity]] = {}
"""Readers keyed by ``kind``: ``reader(table, common) -> Irregularity``; ``common`` holds the
keyword arguments shared by all kinds (x_start, x_end, seed, run_in, run_out, components,
scale)."""


def register_kind(name: str):
    """Decorator: register a reader of ``[irregularity]`` tables of ``kind = name``."""

    def deco(reader):
        KINDS[name] = reader
        return reader

    return deco


def _kinds() -> list[str]:
    return sorted(set(KINDS) | set(SPECTRA))


def irregularity_from_table(
    table: Table, x_start: float | None = None, x_end: float | None = None
) -> Irregularity:
    """Build the irregularity described by a scenario's ``[irregularity]`` table.

    Parameters
    ----------
    table : Table
        The ``[irregularity]`` table; unknown keys are an error (``table.finish()``).
    x_start, x_end : float, optional
        Extent of the irregular track given by the engine (approach and exit included) [m].
        Keys ``x_start_m`` / ``x_end_m`` in the table take precedence.

    Raises
    ------
    InputError
        Naming the file, the key and what was expected.
    """
    table = table.with_schema("scenario:irregularity")  # defaults, bounds: vbi3d/schema.py
    kind = table.str("kind", choices=_kinds())
    x_start = table.float("x_start_m", x_start)
    x_end = table.float("x_end_m", x_end)
    for key, val in (("x_start_m", x_start), ("x_end_m", x_end)):
        if val is None:
            raise table.error(key, "is required: the extent of the irregular track [m] is "
                                   "not given by the scenario (no [bridge.beam] spans_m)")
    if not x_end > x_start:
        raise table.error("x_end_m", f"must be > x_start ({x_start} m), got {x_end} m")
    # defaults and bounds: vbi3d/schema.py, "scenario:irregularity"
    components = table.strs("components")
    for c in components:
        if c not in COMPONENTS:
            raise table.error("components", f"{c!r} is not one of {', '.join(COMPONENTS)}")
    common = {
        "x_start": x_start,
        "x_end": x_end,
        "seed": table.int("seed"),
        "run_in": table.float("run_in_m"),
        "run_out": table.float("run_out_m"),
        "components": tuple(components),
        "scale": table.float("scale"),
    }
    try:
        if kind in KINDS:
            irr = KINDS[kind](table, common)
        else:
            irr = _read_spectral(table, common, kind)
    except InputError:
        raise
    except ValueError as exc:  # a constraint checked by the constructor
        raise table.error(None, str(exc)) from None
    table.finish()
    return irr


@register_kind("none")
def _read_none(table: Table, common: dict) -> Irregularity:
    return Irregularity.none(common["x_start"], common["x_end"])


def _read_spectral(table: Table, common: dict, kind: str) -> Irregularity:
    params = {}
    if kind == "fra-psd":
        params["fra_class"] = table.int("fra_class", minimum=1, maximum=6)
    lam_min = table.float("wavelength_min_m")
    lam_max = table.float("wavelength_max_m")
    band = None
    if lam_min is not None or lam_max is not None:
        default = SPECTRA[kind](**params).band_m
        band = (lam_min or default[0], lam_max or default[1])
        if not band[0] < band[1]:
            raise table.error("wavelength_max_m", f"must be > wavelength_min_m, got {band} m")
    n = table.int("n_frequencies")  # at most MAX_FREQUENCIES (the schema's maximum)
    if n is None:  # the default of Irregularity.from_psd: a repeat length >= the extent
        lo, hi = band or SPECTRA[kind](**params).band_m
        need = (1.0 / lo - 1.0 / hi) * (common["x_end"] - common["x_start"])
        if need > MAX_FREQUENCIES:
            raise table.error("wavelength_min_m" if lam_min is not None else "x_end_m",
                              f"the profile needs {need:.3g} cosines per component "
                              f"(wavelengths {lo:g} to {hi:g} m over "
                              f"{common['x_end'] - common['x_start']:g} m of track); at most "
                              f"{MAX_FREQUENCIES}: raise wavelength_min_m or shorten the track")
    return Irregularity.from_psd(kind, **params, wavelengths=band, n_frequencies=n, **common)


def _ints3(table: Table, key: str, default: int) -> int | tuple[int, int, int]:
    raw = table.any(key, default)
    if isinstance(raw, list):
        if len(raw) != 3 or not all(isinstance(v, int) and not isinstance(v, bool) for v in raw):
            raise table.error(key, f"expected an integer or 3 integers (vertical, lateral, "
                                   f"cross), got {raw!r}")
        return tuple(raw)
    if isinstance(raw, bool) or not isinstance(raw, int):
        raise table.error(key, f"expected an integer or 3 integers, got {raw!r}")
    return raw


@register_kind("fra-semi-periodic")
def _read_semi_periodic(table: Table, common: dict) -> Irregularity:
    cls = table.int("fra_class", minimum=min(FRA_MAX_DEVIATION), maximum=max(FRA_MAX_DEVIATION))
    return Irregularity.fra_semi_periodic(
        cls,
        total_length=table.float("total_length_m"),
        rail_length=table.float("rail_length_m"),
        sleeper_spacing=table.float("sleeper_spacing_m"),
        micro_spot_vertical=table.float("micro_spot_vertical_m"),
        micro_spot_lateral=table.float("micro_spot_lateral_m"),
        n_sleeper=_ints3(table, "n_sleeper", 2),
        n_micro=_ints3(table, "n_micro", 2),
        harmonics=table.str("harmonics"),
        random_phases=table.bool("random_phases"),
        **common,
    )
