"""The seed paper's quarter-car findings (Yu et al., §III–IV, Figs. 6–15) as tests.

Sine road of 5 mm swept 0.5–30 Hz, as in the paper. Where the paper gives only qualitative
statements we test those; its quoted contact-force differences (~120 N and ~40 N) are not
reproducible from its own tables (we obtain ~1300 N and ~450 N, see docs/core.md) and are not
tested.
"""

from __future__ import annotations

import numpy as np
import pytest

from mounttune.metrics.response import frequency_response
from mounttune.models.quarter import preset

OUTPUTS = ["contact_force", "body_accel", "body_force"]


def _peaks(car: str, motor: str) -> dict[str, tuple[float, float]]:
    pk = frequency_response(preset(car, motor), outputs=OUTPUTS).peaks()
    return {n: (float(p.value), float(p.frequency_hz)) for n, p in pk.items()}


@pytest.mark.parametrize("car", ["seed-high", "seed-low"])
def test_integral_motor_raises_contact_force_peak_and_lowers_its_resonance(car: str) -> None:
    """§III C/D, Figs. 6 and 9: more unsprung mass → larger road-holding force fluctuation,
    and a lower resonant frequency."""
    integral, detached = _peaks(car, "integral"), _peaks(car, "detached")
    assert integral["contact_force"][0] > detached["contact_force"][0]
    assert integral["contact_force"][1] < detached["contact_force"][1]
    assert integral["body_force"][1] < detached["body_force"][1]  # Fig. 8: lower resonance too


def test_body_force_peaks_differ_little_between_2dof_structures() -> None:
    """Fig. 8: 'only small differences between the integral motor and split motor' (we find 1 %)."""
    a, b = _peaks("seed-high", "integral")["body_force"][0], _peaks("seed-high", "detached")["body_force"][0]
    assert abs(a / b - 1.0) < 0.05


def test_integral_body_acceleration_above_resonance_is_lower() -> None:
    """Fig. 7: higher body acceleration at the wheel resonance, lower once it is exceeded."""
    f = np.array([20.0, 25.0, 30.0])
    integral = frequency_response(preset("seed-high", "integral"), f, outputs=["body_accel"]).amplitude["body_accel"]
    detached = frequency_response(preset("seed-high", "detached"), f, outputs=["body_accel"]).amplitude["body_accel"]
    assert np.all(integral < detached)
    assert _peaks("seed-high", "integral")["body_accel"][0] > _peaks("seed-high", "detached")["body_accel"][0]


@pytest.mark.parametrize("motor", ["integral", "detached", "suspended"])
def test_lower_stiffness_lowers_all_peaks(motor: str) -> None:
    """§III D (Table III vs II): lower tyre and suspension stiffness lowers every peak."""
    high, low = _peaks("seed-high", motor), _peaks("seed-low", motor)
    for n in OUTPUTS:
        assert low[n][0] < high[n][0], n


@pytest.mark.parametrize("car", ["seed-high", "seed-low", "consistent-high", "consistent-low"])
def test_suspended_motor_lowers_peaks_below_both_2dof_structures(car: str) -> None:
    """§IV, Figs. 13–15: the suspended motor's peaks of contact force, body acceleration and
    body force are below both the detached and the integral structure's. Holds for our reading of
    the seed's masses and for the consistent-mass presets."""
    susp = _peaks(car, "suspended")
    for other in ("integral", "detached"):
        ref = _peaks(car, other)
        for n in OUTPUTS:
            assert susp[n][0] < ref[n][0], (other, n)


def test_low_stiffness_body_acceleration_peaks_are_similar() -> None:
    """§III D, Fig. 10: 'the max acceleration of body is subequal' with the low stiffness set
    (we find 2.66 vs 2.43 m/s², 9 % apart)."""
    a, b = _peaks("seed-low", "integral")["body_accel"][0], _peaks("seed-low", "detached")["body_accel"][0]
    assert abs(a / b - 1.0) < 0.15
