"""Numbers as a design can be specified and as a reader sees them.

Two rules, stated once:

* **Specifiable values** (:func:`specifiable`): a mount stiffness (``k3``, ``k3_front`` …) or damping
  (``c3`` …) is rounded to 2 significant figures, 3 when its leading digit is 1 (so rounding moves
  it by at most 2.5 %, well inside a rubber mount's ±15–20 % production tolerance): 33 966 N/m →
  34 000 N/m, 1 234 N·s/m → 1 230 N·s/m. Every other variable is rounded to 3 significant figures.
* **Display** (:func:`show`): 3 significant figures in engineering units — lengths in mm, stiffnesses
  in kN/m, ratios without a unit, everything else in its SI unit —, relative differences in percent with one decimal
  (:func:`percent`).
"""

from __future__ import annotations

import math

__all__ = [
    "DISPLAY_UNITS", "PROBABILITY_FLOOR", "display_unit", "digits_apart", "is_mount_parameter", "number", "percent",
    "probability", "show", "show_apart", "significant", "specifiable",
]

PROBABILITY_FLOOR = 1e-6  # probabilities below it are shown as "< 1e-6": the Gaussian tail model says no more

# SI unit → (display unit, factor): value_display = factor · value_SI
DISPLAY_UNITS: dict[str, tuple[str, float]] = {"m": ("mm", 1e3), "N/m": ("kN/m", 1e-3), "–": ("", 1.0)}


def significant(x: float, digits: int) -> float:
    """``x`` rounded to ``digits`` significant figures (0 and non-finite values unchanged)."""
    if x == 0.0 or not math.isfinite(x):
        return float(x)
    exponent = math.floor(math.log10(abs(x)))
    return float(round(x, digits - 1 - exponent))


def is_mount_parameter(name: str) -> bool:
    """True for the mount's stiffness and damping: ``k3``, ``c3`` and their per-axle forms (``k3_front``)."""
    return name.split("_", 1)[0] in ("k3", "c3")


def specifiable(name: str, x: float) -> float:
    """The value of variable ``name`` (SI units) as it can be specified (see the module docstring)."""
    if not is_mount_parameter(name):
        return significant(x, 3)
    if x == 0.0 or not math.isfinite(x):
        return float(x)
    leading = abs(x) / 10.0 ** math.floor(math.log10(abs(x)))
    return significant(x, 3 if leading < 2.0 else 2)


def display_unit(unit: str) -> tuple[str, float]:
    """(display unit, factor from SI) of an SI unit: m → mm, N/m → kN/m, others unchanged."""
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def _digits(v: float, digits: int = 3) -> str:
    """``v`` to ``digits`` significant figures, fixed-point between 1e-3 and 1e6, else exponent."""
    if not math.isfinite(v):
        return "n/a" if math.isnan(v) else ("∞" if v > 0 else "−∞")
    if v == 0.0:
        return "0"
    r = significant(v, digits)
    exponent = math.floor(math.log10(abs(r)))
    if -3 <= exponent < 6:
        return f"{r:.{max(0, digits - 1 - exponent)}f}"
    return f"{r:.{digits - 1}e}"


def number(value: float | None, unit: str = "", digits: int = 3) -> str:
    """``value`` (SI ``unit``) in its display unit, ``digits`` significant figures, without the unit
    (a table cell under a header that names the display unit)."""
    if value is None:
        return "n/a"
    return _digits(float(value) * display_unit(unit)[1], digits)


def probability(p: float | None) -> str:
    """A probability: 3 significant figures, ``< 1e-6`` below :data:`PROBABILITY_FLOOR`."""
    if p is None or not math.isfinite(p):
        return "n/a"
    return f"< {PROBABILITY_FLOOR:g}" if p < PROBABILITY_FLOOR else _digits(p, 3)


def digits_apart(values: list[float], unit: str = "", low: int = 3, high: int = 6) -> int:
    """The fewest significant figures (``low`` to ``high``) at which the distinct ``values`` read apart."""
    finite = [v for v in values if math.isfinite(v)]
    distinct = len(set(finite))
    for digits in range(low, high + 1):
        if len({number(v, unit, digits) for v in finite}) == distinct:
            return digits
    return high


def show(value: float | None, unit: str = "", digits: int = 3) -> str:
    """``value`` (SI ``unit``) for a reader: ``digits`` significant figures in its display unit, with the unit."""
    if value is None:
        return "n/a"
    shown, factor = display_unit(unit)
    text = _digits(float(value) * factor, digits)
    return f"{text} {shown}" if shown and text != "n/a" else text


def percent(value: float | None) -> str:
    """A relative difference in percent, one decimal, signed (``+2.4 %``); ``n/a`` when it does not apply."""
    if value is None or not math.isfinite(value):
        return "n/a"
    return f"{value:+.1f} %"


def show_apart(a: float, b: float, unit: str = "") -> tuple[str, str]:
    """:func:`show` of two values that differ, with as many digits (3 to 6) as tell them apart."""
    for digits in range(3, 7):
        sa, sb = show(a, unit, digits), show(b, unit, digits)
        if sa != sb:
            break
    return sa, sb
