"""Same answer on every machine: the limit and IPOPT solves do not depend on the last bits.

A machine with another processor (AMD against Intel) or another BLAS kernel rounds differently in
the last bits. Both solvers are run here under random relative perturbations of 1e-12 of every car
parameter — far above the rounding differences between BLAS kernels (1e-16 relative per
operation), far below anything an engineer could measure — and with one and two BLAS threads
(threadpoolctl; the machine's OpenBLAS environment variables are left as they are). Each run must
converge (by value: the limit's points certified or at their KKT tolerance, IPOPT at its
tolerance or its acceptable level) and give the same answer as the unperturbed run:

* limit front: the optimal weighted cost ``J*(t)`` at every weight vector to 1e-5 relative. Two
  certified points differ by at most their duality gaps (≤ 1e-6 of the cost each,
  ``metrics.limits.GAP_TOL``), the floors of the regularising multipliers add at most 3e-6 (the
  largest gap seen at a floored point on studies/three-objectives.toml), the 1e-12 perturbation
  itself moves the cost by ~1e-12;
* IPOPT front: every point within 1e-6 relative in each objective of the unperturbed front's
  points (IPOPT's tol 1e-10 on log objectives; the ε-constraint levels follow the anchors, which move
  by ~1e-12).

The weight vectors are the coarse simplex (``weights = 3``): the vertices and edge midpoints,
where a weight is smallest and the LQ problem nearest to cheap control — where the old dual Newton
diverged on an AMD EPYC (studies/three-objectives.toml, weight on motor rattle only).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from mounttune.design.limits import limit_front
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import Study, load_study
from mounttune.optimizers import optimize
from mounttune.optimizers.ipopt import CONVERGED

STUDIES = Path(__file__).resolve().parents[1] / "studies"
# the shipped quarter-car studies over k3/c3 that `mounttune limits` answers (the others it refuses,
# tests/test_limits.py::test_limits_on_every_shipped_study_answers_or_refuses_in_one_line)
LIMIT_STUDIES = ["default", "road-mix", "three-objectives", "heavy-motor", "rubber-mount", "inerter-mount"]
PERTURBATIONS = 20
CAR_PARAMETERS = ("m1", "m2", "m3", "k1", "c1", "k2", "c2")


def perturbed(study: Study, rng: np.random.Generator, rel: float = 1e-12) -> Study:
    """The study with every car parameter multiplied by ``1 + rel·N(0, 1)``."""
    car = study.car.with_(**{k: float(getattr(study.car, k)) * (1.0 + rel * rng.standard_normal()) for k in CAR_PARAMETERS})
    return dataclasses.replace(study, car=car)


def _limit_costs(study: Study, budget: float) -> dict[str, np.ndarray]:
    out = {}
    for acts in (("mount",), ("mount", "suspension")):
        lim = limit_front(study, acts, budget=budget, weights=3)
        assert all(pt.converged for pt in lim.points)
        out["+".join(acts)] = lim.optimal_costs
    return out


@pytest.fixture(scope="module")
def budgets() -> dict[str, float]:
    """Each study's default force budget (the largest RMS mount force on its passive front), fixed
    so that the perturbed runs solve the same problem."""
    out = {}
    for name in LIMIT_STUDIES:
        study = load_study(STUDIES / f"{name}.toml")
        problem = QuarterCarProblem(study)
        passive = optimize(problem, "grid", {"points": 60}, study.seed, None)
        out[name] = limit_front(study, ("mount",), passive=passive, weights=3).budgets["mount"]
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", LIMIT_STUDIES)
def test_limit_front_is_the_same_under_last_bit_perturbations_and_blas_threads(name: str, budgets: dict[str, float]) -> None:
    study = load_study(STUDIES / f"{name}.toml")
    reference = _limit_costs(study, budgets[name])
    rng = np.random.default_rng(20261218)
    runs = [_limit_costs(perturbed(study, rng), budgets[name]) for _ in range(PERTURBATIONS)]
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            runs.append(_limit_costs(study, budgets[name]))
    for run in runs:
        for acts, costs in run.items():
            np.testing.assert_allclose(costs, reference[acts], rtol=1e-5, err_msg=f"{name} {acts}")


def test_the_perturbation_is_seen_by_the_solver() -> None:
    """The 1e-12 perturbation reaches the solves (else the test above could not fail): the limit's
    costs change, by far less than the tolerance."""
    study = load_study(STUDIES / "default.toml")
    a = limit_front(study, ("mount",), budget=300.0, weights=3).optimal_costs
    b = limit_front(perturbed(study, np.random.default_rng(1), rel=1e-9), ("mount",), budget=300.0, weights=3).optimal_costs
    assert np.any(a != b)
    np.testing.assert_allclose(a, b, rtol=1e-6)


IPOPT_STUDIES = ["inerter-b3", "co-design"]


@pytest.mark.slow
@pytest.mark.parametrize("name", IPOPT_STUDIES)
def test_ipopt_front_is_the_same_under_last_bit_perturbations_and_blas_threads(name: str) -> None:
    study = load_study(STUDIES / f"{name}.toml")
    settings = {"points": 4, "coarse": 6}

    def front(s: Study) -> np.ndarray:
        f = optimize(QuarterCarProblem(s), "ipopt", settings, s.seed, None)
        assert len(f.status) >= 2 and set(f.status) <= CONVERGED, f.status
        return f.F

    reference = front(study)
    rng = np.random.default_rng(7)
    runs = [front(perturbed(study, rng)) for _ in range(5)]
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            runs.append(front(study))
    for F in runs:
        assert F.shape == reference.shape
        # point by point, sorted by the first objective
        np.testing.assert_allclose(F[np.argsort(F[:, 0])], reference[np.argsort(reference[:, 0])], rtol=1e-6)
