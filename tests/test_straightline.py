"""Straight-line programs (mounttune.models.straightline): recorded arithmetic replayed as code.

The reference is the same arithmetic written out here in NumPy (and on Python floats). Every
simplification the tape makes is an IEEE identity and + − × ÷ are correctly rounded, so the replay
must equal the written-out expression exactly, NaN and inf included, on any machine.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mounttune.models.network import Network, Output, Term
from mounttune.models.straightline import Tape, Workspace


def _expression(x, y, z):  # type: ignore[no-untyped-def]
    """Exercises the simplifications: ×1, ×(−1), (−x)·y, x + (−y), constants, a repeated subexpression."""
    u = x * y
    v = (-x) * y + z * 1.0
    w = (u - v * (-1.0)) / (z + 2.0 * 3.0)
    return [u * y + w, -(-v), w / (-z), 0.0 * x, (x * y) * (y * x)]


def test_replay_equals_the_written_out_arithmetic_exactly() -> None:
    tape = Tape()
    x, y, z = tape.leaf(), tape.leaf(), tape.leaf()
    program = tape.compile(_expression(x, y, z))
    rng = np.random.default_rng(0)
    vals = [rng.normal(size=257) for _ in range(3)]
    vals[0][:4] = [np.nan, np.inf, 0.0, -0.0]
    vals[2][4] = 0.0  # a division by zero for that element only
    with np.errstate(all="ignore"):
        expect = _expression(*vals)
        got = program.function(vals)
    for e, g in zip(expect, got):
        np.testing.assert_array_equal(g, e)  # NaN equals NaN here; inf and the sign of zero are compared
    assert np.isnan(got[3][0]) and np.isnan(got[3][1])  # 0·NaN and 0·inf stay NaN (no folding of 0·x)


def test_buffered_form_equals_the_generic_form_and_its_results_stay_valid() -> None:
    tape = Tape()
    x, y, z = tape.leaf(), tape.leaf(), tape.leaf()
    results = _expression(x, y, z)
    generic = tape.compile(results)
    buffered = tape.compile(results, scalars={1})  # y is a scalar, x and z arrays
    rng = np.random.default_rng(1)
    vals = [rng.normal(size=100), 0.75, rng.normal(size=100)]
    with np.errstate(all="ignore"):
        expect = generic.function(vals)
        work = Workspace()
        got = buffered.function(vals, work.rows(buffered.registers, 100))
    assert 0 < buffered.registers < buffered.operations  # rows are reused
    for e, g in zip(expect, got):
        np.testing.assert_array_equal(g, e)
    # the rows hold the results until the next call; the inputs are untouched
    assert vals[1] == 0.75 and np.shape(vals[0]) == (100,)


def test_python_floats_and_common_subexpressions() -> None:
    tape = Tape()
    a, b = tape.leaf(), tape.leaf()
    p1, p2 = a * b, b * a  # commutative: one node
    program = tape.compile([p1 + p2, p1 - p2])
    assert program.operations == 3  # a·b once, the sum, the difference
    assert program.function([3.0, 0.5]) == (3.0, 0.0)
    assert "del" in tape.compile([(a + b) * (a - b)]).source  # dead temporaries are freed


def test_dead_code_is_dropped_and_foreign_symbols_refused() -> None:
    tape = Tape()
    a, b = tape.leaf(), tape.leaf()
    _ = a * b * a  # recorded, never returned
    assert tape.compile([a + b]).operations == 1
    other = Tape().leaf()
    with pytest.raises(ValueError):
        _ = a + other


def test_constants_fold_as_ieee_arithmetic() -> None:
    tape = Tape()
    a = tape.leaf()
    got = tape.compile([a * 2.0 / 0.5, tape.div(1.0, 0.0), tape.div(0.0, 0.0), a / 1.0]).function([2.0])
    assert got[0] == 8.0 and got[1] == math.inf and math.isnan(got[2]) and got[3] == 2.0


def test_transfer_polynomials_replayed_equal_the_cofactor_expansion() -> None:
    """Network.transfer (the recorded program) against Network._transfer (the expansion itself, run
    on the arrays), for a network with a massless node, an inerter and a force output."""
    rng = np.random.default_rng(2)
    k = rng.uniform(1e3, 1e5, 64)
    net = (
        Network()
        .coordinate("x1", 30.0).coordinate("x2", rng.uniform(200, 400, 64)).coordinate("n", 0.0)
        .spring("k1", "x1", "road", 1.8e5).damper("c1", "x1", "road", 50.0)
        .spring("k2", "x1", "x2", k).damper("c2", "x2", "n", rng.uniform(500, 3000, 64))
        .spring("k3", "n", "x1", 2e4).inerter("b", "x1", "x2", 3.0)
    )
    outs = [net.link_force("k2"), Output("travel", "m", (Term({"x2": 1.0, "x1": -1.0}, 0),)), Output("acc", "m/s²", (Term({"x2": 1.0}, 2),))]
    new, old = net.transfer(outs), net._transfer(outs)
    assert len(new.den.c) == len(old.den.c)
    for p, q in [(new.den, old.den)] + [(new.num[o.name], old.num[o.name]) for o in outs]:
        for x, y in zip(p.c, q.c):
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_array_equal(x, y)
    assert new.stationary == old.stationary == {"k2": True, "travel": True, "acc": True}
