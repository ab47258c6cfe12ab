"""Unit factors: the one place in fogbook where engineering units meet SI.

Inside fogbook everything is SI: rad, s, m, m/s, m/s^2, and noise coefficients in
the SI units that follow from them. Datasheets quote gyros and accelerometers in
other units; convert at the edges with :func:`to_si` / :func:`from_si` or with the
named constants below (multiply a datasheet value by the constant to get SI,
divide an SI value by it to get the datasheet unit).

Factors (exact definitions)
---------------------------
====================  ==========================  ================================
unit string           SI unit                      factor (SI per unit)
====================  ==========================  ================================
``"deg"``             rad                          pi/180
``"arcmin"``          rad                          pi/180/60
``"arcsec"``          rad                          pi/180/3600
``"deg/s"``           rad/s                        pi/180
``"deg/h"``           rad/s                        pi/180/3600
``"deg/sqrt(h)"``     rad/sqrt(s)   (ARW N)        pi/180/60        (sqrt(3600 s) = 60)
``"deg/h/sqrt(Hz)"``  rad/s/sqrt(Hz) = rad/sqrt(s)  pi/180/3600
``"deg/h/sqrt(h)"``   rad/s/sqrt(s) (RRW K)        pi/180/3600/60
``"deg/h^2"``         rad/s^2       (rate ramp R)  pi/180/3600^2
``"g"``               m/s^2                        g0 = 9.80665
``"mg"``              m/s^2                        1e-3 g0
``"ug"``              m/s^2                        1e-6 g0
``"ug/sqrt(Hz)"``     m/s^2/sqrt(Hz) = m/s/sqrt(s)  1e-6 g0
``"m/s/sqrt(h)"``     m/s/sqrt(s)   (VRW)          1/60
``"ppm"``             dimensionless                1e-6
``"h"``               s                            3600
``"min"``             s                            60
====================  ==========================  ================================

So an ARW of N = 0.01 deg/sqrt(h) is N_SI = 0.01*pi/180/60 rad/sqrt(s), and
1 deg/sqrt(h) = 60 deg/h/sqrt(Hz). A value in deg/h/sqrt(Hz) read this way is the square
root of the *two-sided* rate PSD, S_Omega(f) = N^2 (Book eq. 1-3, the IEEE Std 952
convention used by fogbook.allan and fogbook.sim); a one-sided density is sqrt(2) larger.

``g0`` is the standard gravity 9.80665 m/s^2 (a unit, not the local gravity: see
:mod:`fogbook.earth` for normal gravity). ``EARTH_RATE`` is the WGS-84 value of
Earth's rotation rate, 7.292115e-5 rad/s (about 15.041 deg/h).
"""
from __future__ import annotations

import math

import numpy as np

from .validate import as_array, check_choice

__all__ = [
    "DEG", "ARCMIN", "ARCSEC", "DEG_PER_S", "DEG_PER_H", "DEG_PER_SQRT_H", "DEG_PER_H_PER_SQRT_HZ",
    "DEG_PER_H_PER_SQRT_H", "DEG_PER_H2", "G0", "MG", "UG", "UG_PER_SQRT_HZ", "M_PER_S_PER_SQRT_H",
    "UG_PER_SQRT_H", "UG_PER_H",
    "PPM", "HOUR", "MINUTE", "EARTH_RATE", "UNITS", "UNIT_ALIASES", "canonical_unit", "to_si", "from_si",
    "deg_to_rad", "rad_to_deg", "arcsec_to_rad", "rad_to_arcsec", "dph_to_rps", "rps_to_dph",
]

DEG = math.pi / 180.0
ARCMIN = DEG / 60.0
ARCSEC = DEG / 3600.0
HOUR = 3600.0
MINUTE = 60.0
DEG_PER_S = DEG
DEG_PER_H = DEG / HOUR
DEG_PER_SQRT_H = DEG / math.sqrt(HOUR)
DEG_PER_H_PER_SQRT_HZ = DEG / HOUR
DEG_PER_H_PER_SQRT_H = DEG / HOUR / math.sqrt(HOUR)
DEG_PER_H2 = DEG / HOUR**2
G0 = 9.80665
MG = 1e-3 * G0
UG = 1e-6 * G0
UG_PER_SQRT_HZ = UG
M_PER_S_PER_SQRT_H = 1.0 / math.sqrt(HOUR)
#: accelerometer noise units beyond the UNITS table: acceleration random walk (m/s^2/sqrt(s) per
#: ug/sqrt(h)) and acceleration ramp (m/s^3 per ug/h)
UG_PER_SQRT_H = UG / math.sqrt(HOUR)
UG_PER_H = UG / HOUR
PPM = 1e-6
EARTH_RATE = 7.292115e-5  # rad/s, WGS-84

#: unit string -> factor (SI value = datasheet value * factor)
UNITS: dict[str, float] = {
    "rad": 1.0,
    "deg": DEG,
    "arcmin": ARCMIN,
    "arcsec": ARCSEC,
    "rad/s": 1.0,
    "deg/s": DEG_PER_S,
    "deg/h": DEG_PER_H,
    "deg/sqrt(h)": DEG_PER_SQRT_H,
    "deg/h/sqrt(Hz)": DEG_PER_H_PER_SQRT_HZ,
    "deg/h/sqrt(h)": DEG_PER_H_PER_SQRT_H,
    "deg/h^2": DEG_PER_H2,
    "m/s^2": 1.0,
    "g": G0,
    "mg": MG,
    "ug": UG,
    "ug/sqrt(Hz)": UG_PER_SQRT_HZ,
    "m/s/sqrt(h)": M_PER_S_PER_SQRT_H,
    "ppm": PPM,
    "s": 1.0,
    "min": MINUTE,
    "h": HOUR,
}


#: other spellings of the rate and specific-force units, as data files and loggers write them
#: (looked up after lower-casing and removing spaces; see :func:`canonical_unit`)
UNIT_ALIASES: dict[str, str] = {
    "dps": "deg/s", "deg/sec": "deg/s", "degs/s": "deg/s", "degree/s": "deg/s", "degrees/s": "deg/s",
    "degps": "deg/s", "°/s": "deg/s", "º/s": "deg/s", "d/s": "deg/s", "deg.s-1": "deg/s", "deg*s^-1": "deg/s",
    "dph": "deg/h", "deg/hr": "deg/h", "deg/hour": "deg/h", "°/h": "deg/h", "º/h": "deg/h", "°/hr": "deg/h",
    "rad/sec": "rad/s", "rads/s": "rad/s", "rad.s-1": "rad/s",
    "m/s2": "m/s^2", "m/s**2": "m/s^2", "m/s²": "m/s^2", "m/sec^2": "m/s^2", "m/sec2": "m/s^2",
    "mps2": "m/s^2", "m.s-2": "m/s^2",
    "milli-g": "mg", "millig": "mg", "µg": "ug", "μg": "ug", "micro-g": "ug", "microg": "ug",
    "sec": "s", "second": "s", "seconds": "s",
}


def canonical_unit(unit: str, name: str = "unit") -> str:
    """fogbook's spelling of ``unit``: itself when :data:`UNITS` has it, else its alias ("dps" -> "deg/s").

    Aliases (:data:`UNIT_ALIASES`) are matched after lower-casing and removing spaces, so "deg/sec",
    "°/s" and "DPS" are all "deg/s"; "mg", "ug" and "g" are kept as written (case matters for g).

    Parameters
    ----------
    unit : str
        The unit as written (a file header, a datasheet).
    name : str, optional
        Argument name used in error messages (default ``"unit"``).

    Returns
    -------
    str
        A key of :data:`UNITS`.

    Raises
    ------
    TypeError
        If ``unit`` is not a string.
    ValueError
        If it is no known unit or alias (the message names ``name`` and the known units).
    """
    if not isinstance(unit, str):
        raise TypeError(f"{name} must be a string such as 'deg/s', got {type(unit).__name__}")
    if unit in UNITS:
        return unit
    key = unit.strip().replace(" ", "").lower()
    if key in UNIT_ALIASES:
        return UNIT_ALIASES[key]
    for known in UNITS:
        if known.lower() == key and known not in ("g", "mg", "ug"):
            return known
    raise ValueError(f"{name} must be a unit such as {', '.join(('deg/s', 'deg/h', 'rad/s', 'g', 'mg', 'ug', 'm/s^2'))}"
                     f" (or a spelling like dps, deg/sec, °/s), got {unit!r}")


def _factor(unit: str) -> float:
    if not isinstance(unit, str):
        raise TypeError(f"unit must be a string such as 'deg/h', got {type(unit).__name__}")
    factor = UNITS.get(unit)
    if factor is None:
        check_choice(unit, "unit", tuple(UNITS))  # raises, listing the known units
    return factor


def to_si(value, unit: str):
    """Convert ``value`` given in ``unit`` to SI: ``value_SI = value * factor(unit)``.

    Parameters
    ----------
    value : float or array_like
        The value(s) in ``unit``.
    unit : str
        A key of :data:`UNITS` ("deg/h", "ug", ...).

    Returns
    -------
    float or numpy.ndarray
        A float for scalar input, else an array of the same shape.

    Raises
    ------
    TypeError
        If ``unit`` is not a string or ``value`` not numeric.
    ValueError
        If ``unit`` is not a key of :data:`UNITS` or ``value`` holds NaN/inf.
    """
    arr = as_array(value, "value") * _factor(unit)
    return float(arr) if arr.ndim == 0 else arr


def from_si(value, unit: str):
    """Convert an SI ``value`` to ``unit``: ``value_unit = value_SI / factor(unit)``.

    Parameters
    ----------
    value : float or array_like
        The value(s) in SI.
    unit : str
        A key of :data:`UNITS` ("deg/h", "ug", ...).

    Returns
    -------
    float or numpy.ndarray
        A float for scalar input, else an array of the same shape.

    Raises
    ------
    TypeError
        If ``unit`` is not a string or ``value`` not numeric.
    ValueError
        If ``unit`` is not a key of :data:`UNITS` or ``value`` holds NaN/inf.
    """
    arr = as_array(value, "value") / _factor(unit)
    return float(arr) if arr.ndim == 0 else arr


def deg_to_rad(x):
    """Degrees to radians: ``rad = deg * pi/180``.

    Parameters
    ----------
    x : float or array_like
        The value(s) in degrees.

    Returns
    -------
    float or numpy.ndarray
        In radians: a float for scalar input, else an array.
    """
    return to_si(x, "deg")


def rad_to_deg(x):
    """Radians to degrees: ``deg = rad * 180/pi``.

    Parameters
    ----------
    x : float or array_like
        The value(s) in radians.

    Returns
    -------
    float or numpy.ndarray
        In degrees: a float for scalar input, else an array.
    """
    return from_si(x, "deg")


def arcsec_to_rad(x):
    """Arc-seconds to radians: ``rad = arcsec * pi/(180*3600)``.

    Parameters
    ----------
    x : float or array_like
        The value(s) in arc-seconds.

    Returns
    -------
    float or numpy.ndarray
        In radians: a float for scalar input, else an array.
    """
    return to_si(x, "arcsec")


def rad_to_arcsec(x):
    """Radians to arc-seconds: ``arcsec = rad * 180*3600/pi``.

    Parameters
    ----------
    x : float or array_like
        The value(s) in radians.

    Returns
    -------
    float or numpy.ndarray
        In arc-seconds: a float for scalar input, else an array.
    """
    return from_si(x, "arcsec")


def dph_to_rps(x):
    """Degrees per hour to rad/s: ``rad/s = deg/h * pi/(180*3600)``.

    Parameters
    ----------
    x : float or array_like
        The value(s) in deg/h.

    Returns
    -------
    float or numpy.ndarray
        In rad/s: a float for scalar input, else an array.
    """
    return to_si(x, "deg/h")


def rps_to_dph(x):
    """rad/s to degrees per hour: ``deg/h = rad/s * 180*3600/pi``.

    Parameters
    ----------
    x : float or array_like
        The value(s) in rad/s.

    Returns
    -------
    float or numpy.ndarray
        In deg/h: a float for scalar input, else an array.
    """
    return from_si(x, "deg/h")
