"""The one table of names: every output a model defines has an entry, with the model's unit."""

from __future__ import annotations

import pytest

from mounttune.metrics.comfort import WK_OUTPUT
from mounttune.metrics.derived import DERIVED
from mounttune.models.quarter import MOTOR_POSITIONS, preset
from mounttune.models.vehicle import vehicle_preset
from mounttune.units import PARAMETERS, QUANTITIES, describe, quantity, title, unit_of


@pytest.mark.parametrize("motor", MOTOR_POSITIONS)
def test_every_quarter_car_output_is_in_the_table_with_its_unit(motor: str) -> None:
    for out in preset("seed-low", motor).outputs():
        assert quantity(out.name).unit == out.unit, out.name
        assert out.description == QUANTITIES[out.name].description


@pytest.mark.parametrize("motor", MOTOR_POSITIONS)
def test_every_vehicle_output_is_in_the_table_with_its_unit(motor: str) -> None:
    spec = vehicle_preset("small-ev", "seed-low", motor)
    for out in spec.outputs(motor):
        assert quantity(out.name).unit == out.unit, out.name


def test_contact_force_means_the_tyre_spring_force_in_the_quarter_car_and_the_vehicle() -> None:
    # one name, one meaning: the spring part k1·(x1 − x0) alone; the seed's Ft is contact_force_total
    car = preset("seed-low", "suspended")
    net = car.network()
    q = {o.name: o for o in car.outputs(net)}
    assert len(q["contact_force"].terms) == 1 and q["contact_force"].terms[0].order == 0
    assert [t.order for t in q["contact_force_total"].terms] == [0, 1]
    spec = vehicle_preset("small-ev", "seed-low", "suspended")
    v = {o.name: o for o in spec.outputs("suspended")}
    assert len(v["contact_force_fl"].terms) == 1 and v["contact_force_fl"].terms[0].order == 0
    assert [t.order for t in v["contact_force_total_fl"].terms] == [0, 1]


def test_lookups() -> None:
    assert unit_of("c3") == "N·s/m" and PARAMETERS["c3"].zero_allowed and not PARAMETERS["k3"].zero_allowed
    assert unit_of(WK_OUTPUT) == "m/s²" and unit_of("pitch") == "rad" and unit_of("nonsense") == ""
    assert title("contact_force_rr").endswith(", rr") and describe("k1").endswith("(N/m)")
    assert all(name in QUANTITIES for name in DERIVED)
    # direct road-velocity paths through c1 make these infinite under white road velocity
    assert not QUANTITIES["contact_force_total"].white_finite and not QUANTITIES["wheel_accel"].white_finite
    with pytest.raises(KeyError):
        quantity("contact_force_xx")


@pytest.mark.parametrize("motor", MOTOR_POSITIONS)
def test_white_finite_flag_matches_the_exact_h2(motor: str) -> None:
    """The table's ``white_finite`` says what the exact H2 finds: finite iff no direct c1 path."""
    import numpy as np

    from mounttune.metrics.rms import rms
    from mounttune.road.spectrum import RoadSpectrum

    car = preset("seed-low", motor)
    res = rms(car, RoadSpectrum.iso("C", 20.0))
    for name, value in res.values.items():
        expected = QUANTITIES[name].white_finite
        if expected is None:  # motor_accel: the wheel's acceleration for the integral motor
            expected = not (name == "motor_accel" and motor == "integral")
        assert bool(np.isfinite(value)) == expected, name
