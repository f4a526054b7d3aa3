"""Objectives and constraints of a study, evaluated over batches of designs and operating points.

A *problem* is what every optimiser sees (pymoo style): design variables with bounds, objective
names (minimised), constraints ``value ≤ limit``, and

* ``evaluate(X)`` — X (n, v) in SI units → ``Evaluation`` (objectives F (n, m), constraint
  values C (n, c)), vectorised over designs; unstable designs give ``inf``, never an exception;
* ``symbolic(x)`` — the same quantities as casadi expressions of a symbol vector x (for IPOPT's
  exact derivatives), built from the same transfer polynomials and Åström recursion.

:class:`QuarterCarProblem` is the problem of a :class:`~mounttune.design.study.Study`. Under white road
velocity (ISO 8608, w = 2, no band, every operating point of a study) every variance is
``(S_u/2)·‖H‖₂²`` with the same ‖H‖₂ for every point, so the variance at point i is the variance
at the first point times ``S_u,i / S_u,0`` — exact, and one H2 evaluation per output whatever the
number of operating points.

A robust study (``[robust]``, ``mounttune.design.robust``) adds the scenarios as one more batch
axis: ``evaluate`` runs every design in every scenario in one flattened batch and reduces (worst
or weighted mean square); ``evaluate_nominal`` gives the values at the nominal car and design;
``symbolic`` gives one smooth piece per scenario (the epigraph IPOPT uses for worst-case metrics).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..metrics.comfort import WK_OUTPUT
from ..metrics.derived import DERIVED
from ..metrics.exact import exact_variance
from ..models.quarter import QuarterCar
from ..optimizers.contract import Evaluation, design_matrix
from .baselines import baseline_cars
from ..simulate.events import event_metrics
from .robust import RobustCheck, Scenarios, apply_scenarios, check_size, dense_check, reduce_scenarios
from .study import Study
from .tables.events import split_event_metric

__all__ = ["evaluate_in_chunks", "QuarterCarProblem"]


def evaluate_in_chunks(
    X: NDArray[np.float64], chunk: int, shape: tuple[int, int],
    one_chunk: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
) -> Evaluation:
    """``Evaluation`` of the designs X (n, v), ``one_chunk(X[rows])`` → (F, C) at most ``chunk`` rows
    at a time (bounded memory); ``shape`` = (objectives, constraints); a NaN objective becomes inf
    (a design no optimiser should pick)."""
    parts = [one_chunk(X[start : start + chunk]) for start in range(0, X.shape[0], chunk)]
    F = np.concatenate([p[0] for p in parts]) if parts else np.empty((0, shape[0]))
    C = np.concatenate([p[1] for p in parts]) if parts else np.empty((0, shape[1]))
    return Evaluation(np.where(np.isnan(F), np.inf, F), C)


class QuarterCarProblem:
    """The problem of a quarter-car study (see the module docstring). SI units.

    Parameters
    ----------
    study : Study
        A validated study (:func:`~mounttune.load_study`).

    Attributes
    ----------
    variables : tuple of Variable
        Design variables with bounds (SI units).
    objectives, constraint_names : tuple of str
        Objective metrics (minimised) and constraint names.
    limits : ndarray, shape (c,)
        Constraint limits (SI units of each constraint's metric).
    evaluations : int
        Designs evaluated so far.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import parse_study
    >>> problem = QuarterCarProblem(parse_study({"variables": {"k3": {"low": 1e4, "high": 1e5}}}))
    >>> ev = problem.evaluate(np.array([[32000.0], [1e12]]))
    >>> ev.F.shape, problem.objectives
    ((2, 2), ('contact_force', 'body_accel'))
    """

    def __init__(self, study: Study) -> None:
        self.study = study
        self.variables = study.variables
        self.objectives = study.objectives
        self.constraint_names = tuple(c.name for c in study.constraints)
        self.limits = np.array([c.limit for c in study.constraints], dtype=float)
        spectra = [p.spectrum() for p in study.road]
        s0 = spectra[0].white_velocity_psd
        self._ratios = np.array([s.white_velocity_psd / s0 for s in spectra])
        w = np.array([p.weight for p in study.road])
        self._weights = w / w.sum()
        self._spectrum = spectra[0]
        needed = set(self.objectives) | {c.metric for c in study.constraints}
        # event metrics <event>.<quantity>: simulated (simulate.events), per event the quantities used
        self._events: dict[str, list[str]] = {}
        for name in sorted(needed):
            split = split_event_metric(name)
            if split is not None:
                self._events.setdefault(split[0], []).append(split[1])
        needed -= {f"{e}.{q}" for e, qs in self._events.items() for q in qs}
        for name in needed & set(DERIVED):
            needed |= set(DERIVED[name].sources)
        self._outputs = sorted(needed - set(DERIVED))
        self.evaluations = 0
        self.robust = study.robust
        self.scenarios: Scenarios | None = self.robust.scenarios(study.seed) if self.robust is not None else None

    def fingerprint(self) -> str:
        """Text that identifies the problem's definition (car, road, objectives, constraints, variables)."""
        s = self.study
        if s.robust is None:  # unchanged for non-robust studies (stored studies compare this text)
            return repr((s.car, s.road, s.objectives, s.constraints, s.variables))
        return repr((s.car, s.road, s.objectives, s.constraints, s.variables, s.robust, s.seed))

    # ----- numeric -------------------------------------------------------------------------------
    def car_for(self, X: NDArray[np.float64]) -> QuarterCar:
        """The study car with the design variables set from the columns of X (n, v)."""
        X = design_matrix(X, self.variables)
        return self.study.car.with_(**{v.name: X[:, j] for j, v in enumerate(self.variables)})

    def evaluate(self, X: NDArray[np.float64], chunk: int = 16384) -> Evaluation:
        """Objectives and constraint values of the designs X (n, v); inf where unstable.

        In a robust study, the values reduced over the scenarios (worst, or the weighted mean
        square for the objectives in ``mean`` mode); :meth:`evaluate_nominal` for the nominal ones.
        """
        X = design_matrix(X, self.variables)
        self.evaluations += X.shape[0]
        sc = self.scenarios
        if sc is None:
            return self.evaluate_nominal(X, chunk)
        check_size(X.shape[0], len(sc), "robust evaluation")

        def one_chunk(Xc: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
            F, C = self.evaluate_scenarios(Xc, sc)
            return reduce_scenarios(F, C, sc)

        return evaluate_in_chunks(X, max(1, chunk // len(sc)), self._shape, one_chunk)

    def evaluate_nominal(self, X: NDArray[np.float64], chunk: int = 16384) -> Evaluation:
        """Objectives and constraint values of the designs X (n, v) at the nominal car (no tolerance,
        no load case): the values ``evaluate`` gives for a study without ``[robust]``."""
        X = design_matrix(X, self.variables)
        return evaluate_in_chunks(X, chunk, self._shape, self._values)

    def evaluate_scenarios(self, X: NDArray[np.float64], sc: Scenarios) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Objectives F (S, n, m) and constraint values C (S, n, c) of designs X (n, v) in every
        scenario of ``sc``, one batch of S·n cars (scenario-major); NaN objectives stay NaN."""
        X = design_matrix(X, self.variables)
        n = X.shape[0]
        params = apply_scenarios(self.study.car, tuple(v.name for v in self.variables), X, sc)
        F, C = self._values_of(self.study.car.with_(**params), n * len(sc))
        return F.reshape(len(sc), n, -1), C.reshape(len(sc), n, -1)

    def robust_check(self, X: NDArray[np.float64], points: int | None = None) -> list[RobustCheck]:
        """The dense check of designs X (n, v) over the study's tolerance box in every case
        (``mounttune.design.robust.dense_check``); requires a ``[robust]`` table."""
        if self.robust is None:
            raise InputError("study", self.study.name, "have a [robust] table for a robust check")
        return dense_check(self.evaluate_scenarios, X, self.robust, self.objectives, self.constraint_names, self.limits, points)

    @property
    def _shape(self) -> tuple[int, int]:
        return len(self.objectives), len(self.constraint_names)

    def _values(self, Xc: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self._values_of(self.car_for(Xc), Xc.shape[0])

    def _values_of(self, car: QuarterCar, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """F (n, m) and C (n, c) of a batched car of n designs (NaN objectives kept).

        Event metrics are simulated only for the designs that hold every other constraint and
        have finite objectives (one batched run per event); the others are infeasible whatever
        the event gives, and their event metrics are +inf.
        """
        with np.errstate(all="ignore"):
            var = exact_variance(car, self._spectrum, self._outputs) if self._outputs else {}
            values = self._combine(car, {k: np.broadcast_to(v, (n,)) for k, v in var.items()}, np)
        F = np.empty((n, len(self.objectives)))
        C = np.empty((n, len(self.constraint_names)))
        for j, o in enumerate(self.objectives):
            F[:, j] = values["objective", o]
        for j, c in enumerate(self.study.constraints):
            C[:, j] = values["constraint", c.name]
        if self._events:
            self._event_values(car, F, C)
        return F, C

    @property
    def event_metrics_used(self) -> tuple[str, ...]:
        """The event metrics (``<event>.<quantity>``) among the objectives and constraints."""
        return tuple(f"{e}.{q}" for e, qs in self._events.items() for q in qs)

    def _event_values(self, car: QuarterCar, F: NDArray[np.float64], C: NDArray[np.float64], screen: bool = True) -> None:
        """Fill the event metrics' columns of F and C in place (see :meth:`_values_of`); without
        ``screen`` every row is simulated (a baseline, shown whether or not it is feasible)."""
        cons = self.study.constraints
        ev_obj = [j for j, o in enumerate(self.objectives) if split_event_metric(o)]
        ev_con = [j for j, c in enumerate(cons) if split_event_metric(c.metric)]
        h2_obj = [j for j in range(F.shape[1]) if j not in ev_obj]
        h2_con = [j for j in range(C.shape[1]) if j not in ev_con]
        with np.errstate(invalid="ignore"):
            run = np.all(np.isfinite(F[:, h2_obj]), axis=1) & np.all(C[:, h2_con] <= self.limits[h2_con][None, :], axis=1)
        if not screen:
            run = np.ones(F.shape[0], dtype=bool)
        idx = np.flatnonzero(run)
        F[:, ev_obj] = np.inf
        C[:, ev_con] = np.inf
        if idx.size == 0:
            return
        sub = car.with_(**{k: np.asarray(v)[idx] if np.ndim(v) else v for k, v in car.params().items()})
        events = {e.name: e for e in self.study.events}
        got: dict[str, NDArray[np.float64]] = {}
        for name, quantities in self._events.items():
            with np.errstate(all="ignore"):
                res = event_metrics(sub, events[name], quantities)
            got |= {f"{name}.{q}": np.asarray(v, dtype=float).ravel() for q, v in res.items()}
        for j in ev_obj:
            F[idx, j] = got[self.objectives[j]]
        for j in ev_con:
            C[idx, j] = cons[j].sigma * got[cons[j].metric]

    def _combine(self, car: QuarterCar, var0: dict[str, Any], ops: Any) -> dict[tuple[str, str], Any]:
        """Objectives (weighted RMS) and constraints (worst operating point) from the first point's
        variances ``var0``; ``ops`` is numpy or casadi (sqrt). A metric the car's structure lacks
        (no ``var0`` entry; the mount sag of a 2-DOF car) is NaN."""
        sqrt = ops.sqrt
        wmean = float(np.sum(self._weights * self._ratios))
        worst = float(np.max(self._ratios))

        def metric(name: str, scale: float) -> Any:
            derived = DERIVED.get(name)
            sources = derived.sources if derived else (name,)
            if any(s not in var0 for s in sources) or (derived and car.motor not in derived.motors):
                return float("nan")
            rms = {s: sqrt(var0[s] * scale) for s in sources}
            return derived.value(car, rms) if derived else rms[name]

        out: dict[tuple[str, str], Any] = {}
        for o in self.objectives:
            out["objective", o] = metric(o, wmean)
        for c in self.study.constraints:
            out["constraint", c.name] = c.sigma * metric(c.metric, worst)
        return out

    # ----- symbolic (casadi) -----------------------------------------------------------------
    def symbolic(self, x: Any) -> tuple[list[Any], list[Any]]:
        """Objectives and constraint values as casadi expressions of x (v,) in SI units."""
        import casadi as ca

        from ..metrics.exact import symbolic_variances

        if self._events:
            raise InputError("optimizer", "ipopt", "not be used with event metrics (" + ", ".join(self.event_metrics_used)
                             + "): a transient event has no derivative; use grid, optuna or scipy")
        sc = self.scenarios
        if sc is None:
            car = self.study.car.with_(**{v.name: x[j] for j, v in enumerate(self.variables)})
            var0 = symbolic_variances(car, self.study.car, self._spectrum, self._outputs)
            values = self._combine(car, var0, ca)
            return [values["objective", o] for o in self.objectives], [values["constraint", c.name] for c in self.study.constraints]
        # one smooth piece per scenario: the car of scenario s has x·factors and its case's values
        names = tuple(v.name for v in self.variables)
        ones = np.ones((1, len(names)))
        per: list[dict[tuple[str, str], Any]] = []
        for s in range(len(sc)):
            one = Scenarios(sc.spec, sc.units[s : s + 1], sc.case[s : s + 1], sc.weights[s : s + 1])
            fixed = {k: float(v[0]) for k, v in apply_scenarios(self.study.car, names, ones, one).items() if k not in names}
            numeric = self.study.car.with_(**fixed)
            car = numeric.with_(**{v.name: x[j] * float(one.factors(v.name)[0]) for j, v in enumerate(self.variables)})
            per.append(self._combine(car, symbolic_variances(car, numeric, self._spectrum, self._outputs), ca))
        if sc.spec.mode == "worst":
            F = [[p["objective", o] for p in per] for o in self.objectives]
        else:
            F = [ca.sqrt(sum(float(w) * p["objective", o] ** 2 for w, p in zip(sc.weights, per))) for o in self.objectives]
        C = [[p["constraint", c.name] for p in per] for c in self.study.constraints]
        return F, C

    # ----- baselines ---------------------------------------------------------------------------
    def evaluate_baselines(self) -> dict[str, Evaluation]:
        """Objectives and constraints of each baseline (NaN where a metric does not apply)."""
        out = {}
        for name, car in baseline_cars(self.study).items():
            out[name] = self.evaluate_car(car)
        return out

    def evaluate_car(self, car: QuarterCar) -> Evaluation:
        """Objectives and constraints of one (scalar) car of any structure; NaN where not applicable.

        In a robust study the car is evaluated in every scenario like a front design (its own
        parameters toleranced and set by the cases, where it has them) and reduced the same way."""
        sc = self.scenarios
        if sc is None:
            return self._evaluate_one(car)
        params = apply_scenarios(car, (), np.zeros((1, 0)), sc)
        cars = [car.with_(**{k: float(v[s]) for k, v in params.items()}) for s in range(len(sc))]
        evs = [self._evaluate_one(c) for c in cars]
        F = np.stack([e.F for e in evs])
        C = np.stack([e.C for e in evs])
        Fr, Cr = reduce_scenarios(F, C, sc)
        return Evaluation(Fr, Cr)

    def _evaluate_one(self, car: QuarterCar) -> Evaluation:
        names = set(car.output_names()) | {WK_OUTPUT}
        outs = [o for o in self._outputs if o in names]
        with np.errstate(all="ignore"):
            raw = exact_variance(car, self._spectrum, outs) if outs else {}
            var = {k: float(np.ravel(v)[0]) for k, v in raw.items()}

        values = self._combine(car, var, np)
        F = np.array([[float(values["objective", o]) for o in self.objectives]])
        C = np.array([[float(values["constraint", c.name]) for c in self.study.constraints]])
        if self._events:
            self._event_values(car, F, C, screen=False)
        return Evaluation(F, C)
