"""Road inputs: ISO 8608 roughness spectra, sine and stepped-sine roads.

Convention (ISO 8608:2016, used everywhere in mounttune): the displacement PSD is **single-sided**,
defined for spatial frequencies n >= 0 (cycles/m), so that the profile variance is ∫₀^∞ Gd(n) dn:

    Gd(n) = Gd(n0) · (n / n0)^(−w),   n0 = 0.1 cycles/m,   w = 2 by default.

The class values Gd(n0) are geometric means of each class (A = 16e-6 m³, ×4 per class, H = 262144e-6
m³); the class bounds are half and twice the mean (A has no lower and H no upper bound). At speed v
the temporal single-sided PSD is Gq(f) = Gd(f/v)/v (m²/Hz), and the road *velocity* PSD is
(2πf)²·Gq(f). For w = 2 without band limits that is the constant

    S_u = (2π n0)² · Gd(n0) · v   (m²/s² per Hz, single-sided),

i.e. the road velocity is white, and the variance of any output y is ``(S_u / 2) · ‖H_u‖₂²`` where
‖H_u‖₂² = (1/2π)∫_{−∞}^{∞}|H_u(jω)|² dω is the H2 norm from road velocity (the 1/2 converts the
single-sided level to the two-sided density of the H2 norm's unit white noise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, check_choice, check_positive
from ..units import check_parameter

__all__ = ["class_bounds", "ISO_BAND", "ISO_CLASSES", "N0", "RoadSpectrum", "SineRoad", "stepped_sine"]

N0 = 0.1  # reference spatial frequency, cycles/m (ISO 8608)
ISO_CLASSES: dict[str, float] = {c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")}
ISO_BAND: tuple[float, float] = (0.011, 2.83)  # ISO 8608's recommended spatial band, cycles/m


def class_bounds(road_class: str) -> tuple[float, float]:
    """Lower and upper Gd(n0) of an ISO 8608 class (m³); A's lower bound is 0, H's upper is inf."""
    gm = ISO_CLASSES[check_choice("road class", road_class, tuple(ISO_CLASSES))]
    lo = 0.0 if road_class == "A" else gm / 2.0
    hi = math.inf if road_class == "H" else gm * 2.0
    return lo, hi


@dataclass(frozen=True)
class RoadSpectrum:
    """An ISO 8608-type road spectrum driven at a constant speed.

    Attributes
    ----------
    gd_n0 : float
        Gd(n0), single-sided displacement PSD at n0 = 0.1 cycles/m (m³).
    speed : float
        Vehicle speed (m/s).
    waviness : float
        Exponent w of Gd(n) ∝ n^(−w) (dimensionless; ISO default 2).
    band : (float, float) or None
        Spatial band (cycles/m) outside which the PSD is zero; None for no limits.
    label : str
        Display name, e.g. "ISO C".

    Scalars are checked on construction (gd_n0 and speed in their plausible ranges of
    :data:`mounttune.units.ROAD_PARAMETERS`, [1e-12, 10] m³ and [1e-3, 1e3] m/s; 0 < w <= 4;
    0 < lower < upper band limit; InputError otherwise).

    Examples
    --------
    >>> from mounttune import ISO_BAND, RoadSpectrum
    >>> road = RoadSpectrum.iso("C", 20.0)
    >>> road.gd_n0, road.is_white_velocity, f"{road.white_velocity_psd:.6g}"  # m³, -, m²/s²/Hz
    (0.000256, True, '0.00202129')
    >>> banded = RoadSpectrum.iso("C", 20.0, band=ISO_BAND)
    >>> banded.is_white_velocity, tuple(round(f, 6) for f in banded.frequency_band)  # Hz
    (False, (0.22, 56.6))
    >>> RoadSpectrum.iso("C", 20.0, level="upper").label
    'ISO C (upper bound)'
    """

    gd_n0: float
    speed: float
    waviness: float = 2.0
    band: tuple[float, float] | None = None
    label: str = ""

    def __post_init__(self) -> None:
        check_parameter("gd_n0", self.gd_n0)  # finite, in the plausible range of mounttune.units
        check_parameter("speed", self.speed)
        w = check_positive("waviness", self.waviness)
        if w > 4.0:
            raise InputError("waviness", self.waviness, "be in (0, 4]")
        if self.band is not None:
            lo, hi = self.band
            check_positive("band lower limit", lo, "cycles/m")
            check_positive("band upper limit", hi, "cycles/m")
            if not lo < hi:
                raise InputError("band", self.band, "have lower < upper limit (cycles/m)")

    @classmethod
    def iso(
        cls,
        road_class: str,
        speed: float,
        waviness: float = 2.0,
        band: tuple[float, float] | None = None,
        level: str = "mean",
    ) -> "RoadSpectrum":
        """ISO 8608 class ``A``…``H`` at its geometric mean (``level="mean"``) or at its ``"lower"``
        or ``"upper"`` bound (A has no lower and H no upper bound)."""
        cls_ = check_choice("road class", road_class, tuple(ISO_CLASSES))
        check_choice("road level", level, ("mean", "lower", "upper"))
        lo, hi = class_bounds(cls_)
        value = {"mean": ISO_CLASSES[cls_], "lower": lo, "upper": hi}[level]
        if not 0.0 < value < math.inf:
            raise InputError("road level", level, f"be a finite bound of class {cls_} (A has no lower, H no upper)")
        label = f"ISO {cls_}" if level == "mean" else f"ISO {cls_} ({level} bound)"
        return cls(value, speed, waviness, band, label)

    @property
    def is_white_velocity(self) -> bool:
        """True if the road velocity is white (w = 2, no band): RMS values are then exact H2 norms."""
        return self.waviness == 2.0 and self.band is None

    @property
    def white_velocity_psd(self) -> float:
        """S_u = (2π n0)² Gd(n0) v, single-sided road-velocity PSD (m²/s²/Hz); only for w = 2."""
        return (2.0 * math.pi * N0) ** 2 * self.gd_n0 * self.speed

    @property
    def frequency_band(self) -> tuple[float, float]:
        """Temporal band (Hz) of the spectrum: the spatial band times speed, or (0, inf)."""
        if self.band is None:
            return 0.0, math.inf
        return self.band[0] * self.speed, self.band[1] * self.speed

    def spatial_psd(self, n: ArrayLike) -> NDArray[np.float64]:
        """Gd(n), single-sided (m³) at spatial frequencies n (cycles/m)."""
        n = np.asarray(n, dtype=float)
        with np.errstate(divide="ignore"):
            g = self.gd_n0 * (n / N0) ** (-self.waviness)
        if self.band is not None:
            g = np.where((n >= self.band[0]) & (n <= self.band[1]), g, 0.0)
        return g

    def displacement_psd(self, f: ArrayLike) -> NDArray[np.float64]:
        """Gq(f) = Gd(f/v)/v, single-sided temporal displacement PSD (m²/Hz) at f (Hz)."""
        return self.spatial_psd(np.asarray(f, dtype=float) / self.speed) / self.speed

    def velocity_psd(self, f: ArrayLike) -> NDArray[np.float64]:
        """(2πf)²·Gq(f), single-sided road-velocity PSD (m²/s²/Hz) at f (Hz)."""
        f = np.asarray(f, dtype=float)
        return (2.0 * np.pi * f) ** 2 * self.displacement_psd(f)

    def describe(self) -> str:
        """One line stating the spectrum: Gd(n0) (m³), waviness, speed (m/s), band (cycles/m)."""
        band = "no band limits" if self.band is None else f"band {self.band[0]}–{self.band[1]} cycles/m"
        return (
            f"{self.label or 'road'}: Gd(n0) = {self.gd_n0 * 1e6:g}e-6 m³ at n0 = {N0} cycles/m, "
            f"w = {self.waviness:g}, v = {self.speed:g} m/s, {band} (single-sided)"
        )


@dataclass(frozen=True)
class SineRoad:
    """A sine road x0(t) = amplitude·sin(2π f t): amplitude (m), frequency (Hz)."""

    amplitude: float
    frequency: float

    def __post_init__(self) -> None:
        check_positive("amplitude", self.amplitude, "m")
        check_positive("frequency", self.frequency, "Hz")

    def profile(self, t: ArrayLike) -> NDArray[np.float64]:
        return self.amplitude * np.sin(2.0 * np.pi * self.frequency * np.asarray(t, dtype=float))


def stepped_sine(
    frequencies: ArrayLike, amplitude: float, dwell_cycles: int = 40, sample_rate: float = 2000.0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The seed's stepped-sine road: each frequency (Hz) held for ``dwell_cycles`` periods.

    Returns ``(t, x0, f_of_t)``: time (s), road displacement (m) and the frequency in force (Hz).
    Each step starts at a zero crossing, so the profile is continuous.
    """
    freqs = np.asarray(frequencies, dtype=float)
    check_positive("amplitude", amplitude, "m")
    ts, xs, fs = [], [], []
    t0 = 0.0
    for f in freqs:
        check_positive("frequency", f, "Hz")
        dur = dwell_cycles / f
        t = np.arange(0.0, dur, 1.0 / sample_rate)
        ts.append(t0 + t)
        xs.append(amplitude * np.sin(2.0 * np.pi * f * t))
        fs.append(np.full(t.shape, f))
        t0 += dur
    return np.concatenate(ts), np.concatenate(xs), np.concatenate(fs)
