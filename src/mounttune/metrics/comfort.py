"""ISO 2631-1:1997 frequency weighting Wk (vertical whole-body vibration) and comfort reactions.

Wk is the product of four analogue filters (ISO 2631-1 Annex A, Table A.2 parameters):

* band limiting high pass  Hh = s² / (s² + ω1 s/Q1 + ω1²),            f1 = 0.4 Hz, Q1 = 1/√2
* band limiting low pass   Hl = ω2² / (s² + ω2 s/Q1 + ω2²),           f2 = 100 Hz
* acceleration–velocity    Ht = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²), f3 = f4 = 12.5 Hz, Q4 = 0.63
* upward step              Hs = (s² + ω5 s/Q5 + ω5²) / (s² + ω6 s/Q6 + ω6²),
                           f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91 (gain 1 at high f)

As a rational function it is appended to the body-acceleration transfer function, so the weighted
RMS under white road velocity is an exact H2 norm like the others.

We (rotational vibration, ISO 2631-1 Table A.2; the same parameters in ISO 8041:2005 Table 3.1 as
quoted in instrument manuals) is band limiting and an acceleration–velocity transition only, with
no upward step: f1 = 0.4 Hz, f2 = 100 Hz, f3 = f4 = 1 Hz, Q4 = 0.63 (gain K = 1).

Multi-axis comfort at the seat (ISO 2631-1:1997 §8.2.3, seated person, seat surface): the
vibration total value ``a_v = √(Σ k_i² a_wi²)`` over the axes, with the multiplying factors
k = 1 for x, y, z (Wd, Wd, Wk) and k = 0.63 m/rad (rx), 0.40 m/rad (ry), 0.20 m/rad (rz) for the
We-weighted angular accelerations (``SEAT_SURFACE_FACTORS``). The standard's full comfort
evaluation has twelve axes (seat surface x, y, z, rx, ry, rz; seat back x, y, z; feet x, y, z);
a model with fewer axes gives a lower bound of its a_v (``vibration_total_value``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..models.polynomials import Poly

__all__ = [
    "COMFORT_RANGES", "comfort_reaction", "SEAT_SURFACE_FACTORS", "vibration_total_value", "WE", "we_gain",
    "Weighting", "weighting_gain", "weighting_state_space", "WK", "wk_gain", "WK_OUTPUT", "wk_polynomials",
    "WK_SOURCE",
]

_F1, _F2, _F3, _F4, _F5, _F6 = 0.4, 100.0, 12.5, 12.5, 2.37, 3.35
_Q1, _Q4, _Q5, _Q6 = 1.0 / math.sqrt(2.0), 0.63, 0.91, 0.91


def _w(f: float) -> float:
    return 2.0 * math.pi * f


@dataclass(frozen=True)
class Weighting:
    """An ISO 2631-1 Annex A frequency weighting by its parameters (Hz and quality factors).

    ``f3 = None`` means no acceleration–velocity numerator zero (f3 = ∞), ``f5 = None`` no upward
    step. Band limiting uses Q1 = Q2 = 1/√2 (Butterworth).
    """

    name: str
    f1: float
    f2: float
    f3: float | None
    f4: float | None
    q4: float
    f5: float | None = None
    q5: float = 1.0
    f6: float | None = None
    q6: float = 1.0

    def sections(self) -> list[tuple[tuple[float, float, float], tuple[float, float]]]:
        """Second-order sections ``(b0, b1, b2), (a0, a1)`` of ``(b2 s² + b1 s + b0)/(s² + a1 s + a0)``."""
        w1, w2 = _w(self.f1), _w(self.f2)
        out = [((0.0, 0.0, 1.0), (w1**2, w1 / _Q1)), ((w2**2, 0.0, 0.0), (w2**2, w2 / _Q1))]
        if self.f4 is not None:
            w4 = _w(self.f4)
            b1 = w4**2 / _w(self.f3) if self.f3 is not None else 0.0
            out.append(((w4**2, b1, 0.0), (w4**2, w4 / self.q4)))
        if self.f5 is not None and self.f6 is not None:
            w5, w6 = _w(self.f5), _w(self.f6)
            out.append(((w5**2, w5 / self.q5, 1.0), (w6**2, w6 / self.q6)))
        return out


WK = Weighting("Wk", _F1, _F2, _F3, _F4, _Q4, _F5, _Q5, _F6, _Q6)  # the values above (Table A.2)
WE = Weighting("We", 0.4, 100.0, 1.0, 1.0, 0.63)


def weighting_gain(weighting: Weighting, f: ArrayLike) -> NDArray[np.float64]:
    """|W(j2πf)| at frequencies f (Hz), dimensionless, from the weighting's sections."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    h = np.ones(s.shape, dtype=complex)
    for (b0, b1, b2), (a0, a1) in weighting.sections():
        h = h * (b2 * s**2 + b1 * s + b0) / (s**2 + a1 * s + a0)
    return np.abs(h)


def we_gain(f: ArrayLike) -> NDArray[np.float64]:
    """|We(j2πf)| at frequencies f (Hz), dimensionless (rotational vibration)."""
    return weighting_gain(WE, f)


def weighting_state_space(weighting: Weighting) -> tuple[NDArray[np.float64], ...]:
    """A real state space ``ż = A z + B u, y = C z + D u`` of the weighting (s in rad/s).

    The sections in cascade, each with states scaled by its natural frequency ω0
    (``ż1 = ω0 z2``, ``ż2 = −ω0 z1 − (ω0/Q) z2 + ω0 u``, so ``z1 = ω0²/den · u``), which keeps the
    entries of A at the size of the section's frequencies. Returns A (m, m), B (m, 1), C (1, m),
    D (1, 1); the state-space transfer function equals :func:`weighting_gain`'s.
    """
    secs = weighting.sections()
    m = 2 * len(secs)
    a, b = np.zeros((m, m)), np.zeros((m, 1))
    c_prev, d_prev = np.zeros(0), 1.0  # the previous section's output row (on the states so far) and direct gain
    for i, ((b0, b1, b2), (a0, a1)) in enumerate(secs):
        w0 = math.sqrt(a0)
        j = 2 * i
        a[j, j + 1] = w0
        a[j + 1, j] = -w0
        a[j + 1, j + 1] = -a1
        # the section's input is the previous output c_prev·z + d_prev·u
        a[j + 1, :j] += w0 * c_prev
        b[j + 1, 0] = w0 * d_prev
        row = np.zeros(j + 2)
        row[:j] = b2 * c_prev
        row[j] = (b0 - b2 * a0) / w0**2
        row[j + 1] = (b1 - b2 * a1) / w0
        c_prev, d_prev = row, b2 * d_prev
    return a, b, c_prev[None, :], np.array([[d_prev]])


# ISO 2631-1:1997 §8.2.3: comfort multiplying factors at the seat surface of a seated person
# (translations dimensionless, rotations in m/rad). The standard also gives seat-back (x 0.8, y 0.5,
# z 0.4) and feet (x 0.25, y 0.25, z 0.4) factors, for axes this model does not have.
SEAT_SURFACE_FACTORS: dict[str, float] = {"x": 1.0, "y": 1.0, "z": 1.0, "rx": 0.63, "ry": 0.40, "rz": 0.20}


def vibration_total_value(weighted: Mapping[str, ArrayLike]) -> NDArray[np.float64]:
    """ISO 2631-1 vibration total value ``a_v = √(Σ_i k_i² a_wi²)`` at the seat surface (m/s²).

    Parameters
    ----------
    weighted : mapping of axis -> array (...)
        Frequency-weighted RMS per seat-surface axis of ``SEAT_SURFACE_FACTORS``: m/s² for
        x, y, z (Wd, Wd, Wk), rad/s² for rx, ry, rz (We). Missing axes count as zero, so with
        fewer than the standard's axes the value is a lower bound.

    Examples
    --------
    >>> round(float(vibration_total_value({"z": 0.3, "rx": 0.5, "ry": 0.2})), 4)  # √(0.09 + 0.099225 + 0.0064)
    0.4423
    """
    unknown = set(weighted) - set(SEAT_SURFACE_FACTORS)
    if unknown:
        raise ValueError(f"unknown seat-surface axis {sorted(unknown)[0]!r}")
    total = sum(SEAT_SURFACE_FACTORS[k] ** 2 * np.asarray(v, dtype=float) ** 2 for k, v in weighted.items())
    return np.sqrt(np.asarray(total, dtype=float))


@functools.lru_cache(maxsize=1)
def wk_polynomials() -> tuple[Poly, Poly]:
    """Numerator and denominator of Wk(s) (ascending powers of s, s in rad/s); formed once."""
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
