"""The network builder: its two views (state space, polynomials) agree, and the structure is right."""

from __future__ import annotations

import numpy as np
import pytest

from mounttune.models.network import Network, Output, Term
from mounttune.models.quarter import preset


@pytest.mark.parametrize("motor", ["integral", "detached", "suspended"])
def test_state_space_and_polynomials_agree(motor: str) -> None:
    """Two independent constructions of every frequency response (batched solves vs cofactors)."""
    car = preset("seed-low", motor)
    net = car.network()
    outs = car.outputs(net)
    ss = net.state_space(outs)
    tr = net.transfer(outs)
    f = np.array([0.3, 1.1, 7.0, 13.0, 40.0])
    h_ss = ss.frequency_response(f)[..., 0]  # from road velocity
    s = 2j * np.pi * f
    for i, o in enumerate(outs):
        h_poly = tr.num[o.name](s) / tr.den(s) / s  # from road displacement, divided by s
        np.testing.assert_allclose(h_ss[:, i], h_poly, rtol=1e-10)


def test_quarter_car_is_stable_and_has_seed_structure() -> None:
    car = preset("seed-low", "suspended")
    mats = car.network().matrices()
    # seed §IV equations: m1 ẍ1 + Fn + Ft + Fd = 0 with Ft = k1(x1−x0) ...
    k1, k2, k3 = car.k1, car.k2, car.k3
    np.testing.assert_allclose(mats["K"], [[k1 + k2 + k3, -k2, -k3], [-k2, k2, 0], [-k3, 0, k3]])
    np.testing.assert_allclose(mats["K_in"], [[k1], [0], [0]])
    ss = car.network().state_space(car.outputs())
    assert np.all(np.linalg.eigvals(ss.A).real < 0)


def test_absolute_displacement_is_not_stationary() -> None:
    """Under white road velocity the body's absolute height is a random walk: flagged, NaN rows."""
    car = preset("seed-low", "integral")
    net = car.network()
    absolute = Output("x2", "m", (Term({"x2": 1.0}, 0),))
    relative = Output("travel", "m", (Term({"x2": 1.0, "x1": -1.0}, 0),))
    assert net.stationary_flags([absolute, relative]) == [False, True]
    ss = net.state_space([absolute, relative])
    assert np.all(np.isnan(ss.C[0])) and np.all(np.isfinite(ss.C[1]))


def test_rigid_body_points() -> None:
    """A beam on two springs: K from point kinematics equals the textbook heave–pitch matrix."""
    a, b, kf, kr = 1.2, 1.5, 2.0e4, 3.0e4
    net = Network(inputs=("front", "rear"))
    net.coordinate("z", 1000.0).coordinate("theta", 1500.0)
    net.spring("front", {"z": 1.0, "theta": -a}, "front", kf)
    net.spring("rear", {"z": 1.0, "theta": b}, "rear", kr)
    k = net.matrices()["K"]
    ref = [[kf + kr, -kf * a + kr * b], [-kf * a + kr * b, kf * a * a + kr * b * b]]
    np.testing.assert_allclose(k, ref)
    g = net.quasi_static_gain()  # heave and pitch that follow the two road inputs statically
    np.testing.assert_allclose(g, [[b / (a + b), a / (a + b)], [-1 / (a + b), 1 / (a + b)]], atol=1e-12)
