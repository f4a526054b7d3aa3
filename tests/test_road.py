"""ISO 8608 spectra: class values, the single-sided convention, temporal conversion, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from mounttune.errors import InputError
from mounttune.road.profiles import RandomRoad
from mounttune.road.spectrum import (
    ISO_BAND,
    ISO_CLASSES,
    RoadSpectrum,
    SineRoad,
    class_bounds,
    stepped_sine,
)


def test_class_values_from_iso_8608() -> None:
    """ISO 8608:2016 Table 1 geometric means Gd(n0), 10⁻⁶ m³: A 16, B 64, C 256 ... H 262144."""
    ref = {"A": 16, "B": 64, "C": 256, "D": 1024, "E": 4096, "F": 16384, "G": 65536, "H": 262144}
    for c, v in ref.items():
        assert ISO_CLASSES[c] == pytest.approx(v * 1e-6, rel=1e-15)
    assert class_bounds("C") == pytest.approx((128e-6, 512e-6))
    assert class_bounds("A")[0] == 0.0 and math.isinf(class_bounds("H")[1])
    assert RoadSpectrum.iso("C", 20.0, level="upper").gd_n0 == pytest.approx(512e-6)
    assert RoadSpectrum.iso("D", 20.0, level="lower").gd_n0 == pytest.approx(512e-6)
    with pytest.raises(InputError, match="road level must be a finite bound of class A"):
        RoadSpectrum.iso("A", 20.0, level="lower")


# ISO 8608:2016 Table 1, Gd(n0) at n0 = 0.1 cycles/m in 10⁻⁶ m³: (lower limit, upper limit) of
# each class; the geometric mean is 16·4^i and the limits are half and twice it (A has no lower,
# H no upper limit). Written out, not generated.
ISO_8608_CLASS_LIMITS = {
    "A": (0, 32),
    "B": (32, 128),
    "C": (128, 512),
    "D": (512, 2048),
    "E": (2048, 8192),
    "F": (8192, 32768),
    "G": (32768, 131072),
    "H": (131072, math.inf),
}


@pytest.mark.parametrize("road_class", list(ISO_8608_CLASS_LIMITS))
def test_class_limits_from_iso_8608(road_class: str) -> None:
    lo, hi = ISO_8608_CLASS_LIMITS[road_class]
    assert class_bounds(road_class) == (pytest.approx(lo * 1e-6, rel=1e-15), pytest.approx(hi * 1e-6, rel=1e-15))
    mean = ISO_CLASSES[road_class]
    if lo and hi < math.inf:  # the limits' geometric mean is the class value
        assert math.sqrt(lo * hi) * 1e-6 == pytest.approx(mean, rel=1e-15)
    if lo:
        assert RoadSpectrum.iso(road_class, 20.0, level="lower").gd_n0 == pytest.approx(lo * 1e-6, rel=1e-15)
    if hi < math.inf:
        assert RoadSpectrum.iso(road_class, 20.0, level="upper").gd_n0 == pytest.approx(hi * 1e-6, rel=1e-15)
    assert RoadSpectrum.iso(road_class, 20.0).gd_n0 == mean


def test_iso_band_is_the_iso_8608_recommendation() -> None:
    """ISO 8608's recommended spatial band: 0.011 to 2.83 cycles/m (wavelengths 0.35 m to 91 m)."""
    assert ISO_BAND == (0.011, 2.83)
    assert RandomRoad(256e-6).band == (0.011, 2.83)  # the random road's default band


def test_single_sided_variance_of_a_band() -> None:
    """∫ Gd dn over [n1, n2] = Gd(n0)·n0²·(1/n1 − 1/n2) for w = 2 (closed form)."""
    sp = RoadSpectrum.iso("C", 20.0, band=(0.011, 2.83))
    var, _ = quad(lambda n: float(sp.spatial_psd(n)), 0.011, 2.83, limit=200)
    assert var == pytest.approx(256e-6 * 0.01 * (1 / 0.011 - 1 / 2.83), rel=1e-8)


def test_temporal_psd_and_white_velocity_level() -> None:
    """Gq(f) = Gd(f/v)/v; for w = 2 the velocity PSD is (2π n0)² Gd(n0) v at every frequency."""
    sp = RoadSpectrum.iso("D", 25.0)
    f = np.array([0.5, 3.0, 40.0])
    np.testing.assert_allclose(sp.displacement_psd(f), 1024e-6 * (0.1 / (f / 25.0)) ** 2 / 25.0, rtol=1e-14)
    np.testing.assert_allclose(sp.velocity_psd(f), (2 * math.pi * 0.1) ** 2 * 1024e-6 * 25.0, rtol=1e-14)
    assert sp.is_white_velocity and not RoadSpectrum.iso("D", 25.0, waviness=2.5).is_white_velocity
    assert sp.white_velocity_psd == pytest.approx((2 * math.pi * 0.1) ** 2 * 1024e-6 * 25.0)


def test_time_and_distance_variance_agree() -> None:
    """The band-limited variance is the same integrated over time frequency or distance frequency."""
    sp = RoadSpectrum.iso("B", 15.0, band=(0.05, 1.0))
    var_t, _ = quad(lambda f: float(sp.displacement_psd(f)), 0.05 * 15, 1.0 * 15, limit=200)
    var_n, _ = quad(lambda n: float(sp.spatial_psd(n)), 0.05, 1.0, limit=200)
    assert var_t == pytest.approx(var_n, rel=1e-10)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(road_class="Z", speed=20.0), "road class must be one of A, B"),
        (dict(road_class="C", speed=0.0), r"speed must be a finite number in \[0.001, 1000\] m/s, got 0.0"),
        (dict(road_class="C", speed=float("nan")), r"speed must be a finite number in \[0.001, 1000\] m/s"),
        (dict(road_class="C", speed=20.0, band=(2.0, 1.0)), "band must have lower < upper"),
        (dict(road_class="C", speed=20.0, waviness=-1.0), "waviness must be a finite number > 0"),
    ],
)
def test_bad_spectra(kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        RoadSpectrum.iso(**kwargs)


def test_sine_and_stepped_sine() -> None:
    road = SineRoad(0.005, 10.0)
    assert road.profile(0.025) == pytest.approx(0.005)  # a quarter period
    t, x, f = stepped_sine([2.0, 5.0], 0.005, dwell_cycles=4, sample_rate=1000.0)
    assert np.all(np.diff(t) > 0) and np.max(np.abs(x)) <= 0.005
    assert set(np.unique(f)) == {2.0, 5.0} and t[-1] == pytest.approx(4 / 2 + 4 / 5 - 1e-3, abs=2e-3)
