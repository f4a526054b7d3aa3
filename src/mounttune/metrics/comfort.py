"""ISO 2631-1:1997 frequency weighting Wk (vertical whole-body vibration) and comfort reactions.

Wk is the product of four analogue filters (ISO 2631-1 Annex A, Table A.2 parameters):

* band limiting high pass  Hh = s² / (s² + ω1 s/Q1 + ω1²),            f1 = 0.4 Hz, Q1 = 1/√2
* band limiting low pass   Hl = ω2² / (s² + ω2 s/Q1 + ω2²),           f2 = 100 Hz
* acceleration–velocity    Ht = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²), f3 = f4 = 12.5 Hz, Q4 = 0.63
* upward step              Hs = (s² + ω5 s/Q5 + ω5²) / (s² + ω6 s/Q6 + ω6²),
                           f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91 (gain 1 at high f)

As a rational function it is appended to the body-acceleration transfer function, so the weighted
RMS under white road velocity is an exact H2 norm like the others.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..models.polynomials import Poly

__all__ = ["COMFORT_RANGES", "comfort_reaction", "wk_gain", "WK_OUTPUT", "wk_polynomials", "WK_SOURCE"]

_F1, _F2, _F3, _F4, _F5, _F6 = 0.4, 100.0, 12.5, 12.5, 2.37, 3.35
_Q1, _Q4, _Q5, _Q6 = 1.0 / math.sqrt(2.0), 0.63, 0.91, 0.91


def _w(f: float) -> float:
    return 2.0 * math.pi * f


def wk_polynomials() -> tuple[Poly, Poly]:
    """Numerator and denominator of Wk(s) (ascending powers of s, s in rad/s)."""
    w1, w2, w3, w4, w5, w6 = map(_w, (_F1, _F2, _F3, _F4, _F5, _F6))
    num = (
        Poly((None, None, 1.0))
        * Poly((w2**2,))
        * Poly((1.0, 1.0 / w3))
        * Poly((w5**2, w5 / _Q5, 1.0))
    )
    den = (
        Poly((w1**2, w1 / _Q1, 1.0))
        * Poly((w2**2, w2 / _Q1, 1.0))
        * Poly((1.0, 1.0 / (_Q4 * w4), 1.0 / w4**2))
        * Poly((w6**2, w6 / _Q6, 1.0))
    )
    return num, den


def wk_gain(f: ArrayLike) -> NDArray[np.float64]:
    """|Wk(j2πf)| at frequencies f (Hz), dimensionless."""
    num, den = wk_polynomials()
    s = 2j * np.pi * np.asarray(f, dtype=float)
    return np.abs(num(s) / den(s))


# ISO 2631-1:1997 Annex C: likely reactions to overall weighted RMS acceleration (m/s²). The
# standard's ranges overlap on purpose; every range containing the value is reported.
COMFORT_RANGES: tuple[tuple[float, float, str], ...] = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)


def comfort_reaction(aw: float) -> str:
    """ISO 2631-1 Annex C comfort reaction(s) for a weighted RMS acceleration ``aw`` (m/s²).

    Parameters
    ----------
    aw : float
        Frequency-weighted RMS acceleration (m/s²), e.g. ``body_accel_wk``.

    Returns
    -------
    str
        The label, or two labels joined by " / " where the standard's ranges overlap;
        ``"undefined"`` for a non-finite value. Ranges are taken as [low, high).

    Examples
    --------
    >>> comfort_reaction(0.2), comfort_reaction(0.55)
    ('not uncomfortable', 'a little uncomfortable / fairly uncomfortable')
    """
    if not math.isfinite(aw):
        return "undefined"
    labels = [name for lo, hi, name in COMFORT_RANGES if lo <= aw < hi]
    return " / ".join(labels)

WK_OUTPUT = "body_accel_wk"
WK_SOURCE = "body_accel"
