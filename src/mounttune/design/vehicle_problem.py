"""The problem of a whole-vehicle study: objectives and constraints from the exact vehicle RMS.

:class:`VehicleProblem` implements the optimiser contract (:mod:`mounttune.optimizers.contract`)
as :class:`~mounttune.design.problem.QuarterCarProblem` does, on the study's
:class:`~mounttune.models.vehicle.VehicleSpec`: design variables set the shared corner values
(``k3``: both axles) or one axle's (``k3_front``, ``k3_rear``), every metric comes from
:func:`~mounttune.metrics.vehicle_rms.vehicle_rms` (exact H2 with the wheelbase delay) through
:mod:`mounttune.metrics.vehicle_metrics`.

Operating points: the delay τ = wheelbase/speed depends on the speed, so the variances are computed
once per distinct speed; points at the same speed differ only by the white-velocity level S_u, and
a variance at level S_u,i is the one at the speed's first level times S_u,i/S_u,0 (exact). A metric
m_i at point i gives the objective sqrt(Σ w_i m_i² / Σ w_i) (for a single RMS output the RMS of the
weighted mean square, as the quarter car's) and the constraint max_i σ·m_i (every point).

:meth:`VehicleProblem.symbolic` gives the same quantities as casadi MX expressions
(:mod:`mounttune.metrics.vehicle_symbolic`), with exact derivatives; worst-wheel and worst-point
metrics come as their smooth pieces, which IPOPT treats as an epigraph (no kink).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..metrics.vehicle_metrics import (
    metric_pieces,
    metric_sources,
    metric_value,
    piece_count,
    rms_outputs,
)
from ..metrics.vehicle_rms import COMFORT_OUTPUT, WEIGHTED_OUTPUTS, vehicle_rms
from ..metrics.vehicle_symbolic import (
    affine_vehicle,
    symbolic_static_loads,
    symbolic_vehicle_variances,
)
from ..models.vehicle import VehicleSpec
from ..optimizers.contract import Evaluation, design_matrix
from .problem import QuarterCarProblem, evaluate_in_chunks
from .robust import RobustCheck, Scenarios, check_size, dense_check, reduce_scenarios
from .study import Baseline, Study

__all__ = ["baseline_vehicles", "problem_for", "VehicleProblem"]


class VehicleProblem:
    """The problem of a vehicle study (see the module docstring). SI units.

    Parameters
    ----------
    study : Study
        A validated vehicle study (``study.vehicle`` set).

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import parse_study
    >>> study = parse_study({"car": {"model": "vehicle"}, "variables": {"k3_front": {"low": 1e4, "high": 1e5},
    ...                      "k3_rear": {"low": 1e4, "high": 1e5}}})
    >>> problem = VehicleProblem(study)
    >>> problem.objectives, problem.evaluate(np.array([[3.2e4, 3.2e4], [2e4, 8e4]])).F.shape
    (('contact_force_worst', 'cg_accel'), (2, 2))
    """

    def __init__(self, study: Study) -> None:
        if study.vehicle is None:
            raise ValueError("VehicleProblem needs a vehicle study ([car] model = \"vehicle\")")
        self.study = study
        self.vehicle: VehicleSpec = study.vehicle
        self.motor = study.car.motor
        self.variables = study.variables
        self.objectives = study.objectives
        self.constraint_names = tuple(c.name for c in study.constraints)
        self.limits = np.array([c.limit for c in study.constraints], dtype=float)
        w = np.array([p.weight for p in study.road], dtype=float)
        self._weights = w / w.sum()
        # one spectrum per distinct speed (its first point's); each point's level ratio to it
        self._spectra: dict[float, Any] = {}
        for p in study.road:
            self._spectra.setdefault(p.speed, p.spectrum())
        self._points = [(p.speed, p.spectrum().white_velocity_psd / self._spectra[p.speed].white_velocity_psd) for p in study.road]
        metrics = set(self.objectives) | {c.metric for c in study.constraints}
        self._outputs = sorted({s for m in metrics for s in metric_sources(m)})
        self.evaluations = 0
        self.robust = study.robust
        self.scenarios: Scenarios | None = study.robust.scenarios(study.seed) if study.robust is not None else None

    def fingerprint(self) -> str:
        """Text that identifies the problem's definition (vehicle, tracks, road, objectives, constraints, variables)."""
        s = self.study
        if s.robust is None:  # unchanged for non-robust studies (stored studies compare this text)
            return repr((s.vehicle, s.car.motor, s.tracks, s.road, s.objectives, s.constraints, s.variables))
        return repr((s.vehicle, s.car.motor, s.tracks, s.road, s.objectives, s.constraints, s.variables, s.robust, s.seed))

    # ----- numeric -------------------------------------------------------------------------------
    def vehicle_for(self, X: NDArray[np.float64]) -> VehicleSpec:
        """The study vehicle with the design variables set from the columns of X (n, v)."""
        X = design_matrix(X, self.variables)
        return self.vehicle.with_(**{v.name: X[:, j] for j, v in enumerate(self.variables)})

    car_for = vehicle_for  # the name the report uses for the model of a batch of designs

    def evaluate(self, X: NDArray[np.float64], chunk: int = 4096) -> Evaluation:
        """Objectives and constraint values of the designs X (n, v); inf where unstable or NaN.

        In a robust study, reduced over the scenarios as :meth:`QuarterCarProblem.evaluate`."""
        X = design_matrix(X, self.variables)
        self.evaluations += X.shape[0]
        sc = self.scenarios
        if sc is None:
            return self.evaluate_nominal(X, chunk)
        shape = (len(self.objectives), len(self.constraint_names))
        check_size(X.shape[0], len(sc), "robust evaluation")
        return evaluate_in_chunks(X, max(1, chunk // len(sc)), shape, lambda Xc: reduce_scenarios(*self.evaluate_scenarios(Xc, sc), sc))

    def evaluate_nominal(self, X: NDArray[np.float64], chunk: int = 4096) -> Evaluation:
        """Objectives and constraints of the designs X (n, v) on the nominal vehicle (no tolerance, no case)."""
        X = design_matrix(X, self.variables)
        shape = (len(self.objectives), len(self.constraint_names))
        return evaluate_in_chunks(X, chunk, shape, lambda Xc: self._evaluate_spec(self.vehicle_for(Xc), self.motor, Xc.shape[0]))

    def evaluate_scenarios(self, X: NDArray[np.float64], sc: Scenarios) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """F (S, n, m) and C (S, n, c) of designs X (n, v) in every scenario of ``sc``.

        The body is not batched (:class:`~mounttune.models.vehicle.VehicleSpec`), so each load case
        is one vehicle; within a case every design in every tolerance sample is one batch."""
        X = design_matrix(X, self.variables)
        n, S = X.shape[0], len(sc)
        F = np.empty((S, n, len(self.objectives)))
        C = np.empty((S, n, len(self.constraint_names)))
        for case in np.unique(sc.case):
            rows = np.flatnonzero(sc.case == case)
            base = self.vehicle.with_(**sc.spec.cases[int(case)].values)
            values = {v.name: (sc.factors(v.name)[rows, None] * X[None, :, j]).ravel() for j, v in enumerate(self.variables)}
            Fb, Cb = self._evaluate_spec(base.with_(**values), self.motor, rows.size * n)
            F[rows], C[rows] = Fb.reshape(rows.size, n, -1), Cb.reshape(rows.size, n, -1)
        return F, C

    def robust_check(self, X: NDArray[np.float64], points: int | None = None) -> list[RobustCheck]:
        """The dense check of designs X (n, v) over the tolerance box in every case (``[robust]`` needed)."""
        if self.robust is None:
            raise InputError("study", self.study.name, "have a [robust] table for a robust check")
        return dense_check(self.evaluate_scenarios, X, self.robust, self.objectives, self.constraint_names, self.limits, points)

    def _evaluate_spec(self, spec: VehicleSpec, motor: str, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """F (n, m), C (n, c) of a batch of n designs (or one scalar design, n = 1); NaN where a metric
        does not apply to ``motor`` (e.g. motor rattle of the integral motor)."""
        names = rms_outputs(spec, motor)
        outputs = [o for o in self._outputs if o in names]
        by_speed: dict[float, tuple[dict[str, Any], dict[str, Any]]] = {}
        with np.errstate(all="ignore"):
            for speed, spectrum in self._spectra.items():
                res = vehicle_rms(spec, motor, spectrum, outputs, self.study.tracks) if outputs else None
                var = {k: np.broadcast_to(np.asarray(v, dtype=float) ** 2, (n,)) for k, v in (res.values if res else {}).items()}
                loads = {k: np.broadcast_to(v, (n,)) for k, v in spec.static_wheel_loads(motor).items()}
                by_speed[speed] = (var, loads)

            def point_value(metric: str, speed: float, ratio: float) -> NDArray[np.float64]:
                var, loads = by_speed[speed]
                if any(s not in var for s in metric_sources(metric)):
                    return np.full(n, np.nan)
                rms = {s: np.sqrt(var[s] * ratio) for s in metric_sources(metric)}
                return np.broadcast_to(np.asarray(metric_value(metric, rms, loads, spec, motor, np), dtype=float), (n,))

            F = np.empty((n, len(self.objectives)))
            for j, o in enumerate(self.objectives):
                vals = np.array([point_value(o, s, r) for s, r in self._points])  # (points, n)
                F[:, j] = np.sqrt(np.sum(self._weights[:, None] * vals**2, axis=0))
            C = np.empty((n, len(self.constraint_names)))
            for j, c in enumerate(self.study.constraints):
                vals = np.array([point_value(c.metric, s, r) for s, r in self._points])
                C[:, j] = c.sigma * np.max(vals, axis=0)
        return F, C

    symbolic_type = "MX"  # symbolic() needs casadi's matrix graph (linear solves), not SX

    def symbolic(self, x: Any) -> tuple[list[Any], list[Any]]:
        """Objectives and constraint values as casadi MX expressions of x (v,) in SI units, each a
        list of smooth pieces whose maximum is the value (the contract's epigraph form).

        The same definitions as :meth:`evaluate`, on the symbolic variances of
        :mod:`mounttune.metrics.vehicle_symbolic` (equal to the numeric ones to rounding). A worst-wheel
        metric gives its wheels' values (:func:`~mounttune.metrics.vehicle_metrics.metric_pieces`); a
        constraint is the worst over operating points, so its pieces are every point's pieces times σ;
        an objective ``sqrt(Σ_p w_p m_p²)`` with ``m_p = max_i m_pi`` is the maximum over every choice
        of one piece per point of ``sqrt(Σ_p w_p m_{p,i_p}²)`` (exact: the weights are positive), one
        piece per wheel with a single operating point.
        """
        import casadi as ca

        if self.robust is not None:
            raise InputError("optimizer", "ipopt", "not be used with a robust vehicle study (its scenarios are not yet symbolic pieces); use optuna, grid or scipy")
        names = tuple(v.name for v in self.variables)
        # the ISO 2631-1-weighted outputs come from their unweighted sources through the filters
        weighted = [o for o in self._outputs if o in WEIGHTED_OUTPUTS or o == COMFORT_OUTPUT]
        sources = [WEIGHTED_OUTPUTS[w][0] for w in WEIGHTED_OUTPUTS if w in weighted or COMFORT_OUTPUT in weighted]
        plain = [o for o in self._outputs if o not in weighted]
        aff = affine_vehicle(self.vehicle, self.motor, names, plain + [s for s in sources if s not in plain])
        delays = [self.vehicle.wheelbase / speed for speed, _ in self._points]
        levels = [0.5 * p.spectrum().white_velocity_psd for p in self.study.road]
        per_point = symbolic_vehicle_variances(aff, x, self.study.tracks, delays, levels, [v.high for v in self.variables], weighted)
        loads = symbolic_static_loads(aff, x)
        corners = _SymbolicCorners(self.vehicle, {n: x[j] for j, n in enumerate(names)})

        def pieces(metric: str) -> list[list[Any]]:
            """The metric's pieces at each operating point."""
            out = []
            for var in per_point:
                rms = {s: ca.sqrt(var[s]) for s in metric_sources(metric)}
                out.append(metric_pieces(metric, rms, loads, corners, self.motor, ca))
            return out

        F: list[Any] = []
        for o in self.objectives:
            vals = pieces(o)
            if len(vals) == 1:
                F.append(vals[0])
            else:
                F.append([ca.sqrt(sum(float(w) * v**2 for w, v in zip(self._weights, choice))) for choice in itertools.product(*vals)])
        C: list[Any] = [[c.sigma * v for vals in pieces(c.metric) for v in vals] for c in self.study.constraints]
        return F, C

    def objective_pieces(self) -> dict[str, int]:
        """How many smooth pieces :meth:`symbolic` gives for each objective, without building them.

        Returns
        -------
        dict of str to int
            Objective name → ``k**P``: ``k`` pieces per operating point
            (:func:`~mounttune.metrics.vehicle_metrics.piece_count`, 4 for a worst-wheel metric) and
            one choice per point of ``P`` operating points (the product in :meth:`symbolic`).
        """
        return {o: piece_count(o, self.motor) ** len(self.study.road) for o in self.objectives}

    def check_pieces(self, cap: int, optimizer: str) -> None:
        """Refuse a study with an objective of more than ``cap`` pieces (one epigraph constraint each
        for ``optimizer``), before anything is built.

        Parameters
        ----------
        cap : int
            The largest number of pieces one objective may have.
        optimizer : str
            The optimiser's name, for the message.

        Raises
        ------
        InputError
            Naming ``road.points`` (the operating points multiply the pieces) with their number.
        """
        counts = self.objective_pieces()
        worst = max(counts, key=lambda o: counts[o])
        if counts[worst] <= cap:
            return
        points, k = len(self.study.road), piece_count(worst, self.motor)
        raise InputError(
            "road.points", points,
            f"be few enough for optimizer {optimizer}: objective {worst} has {k} pieces per operating point, "
            f"{k}^{points} = {counts[worst]} in all (one IPOPT constraint each; at most {cap}); "
            f"use fewer points, a _mean metric, or optimizer grid or optuna",
        )

    # ----- baselines ---------------------------------------------------------------------------
    def evaluate_baselines(self) -> dict[str, Evaluation]:
        """Objectives and constraints of each baseline on the study's vehicle (NaN where a metric
        does not apply, e.g. the integral motor's rattle)."""
        return {name: self.evaluate_vehicle(spec, motor) for name, (spec, motor) in baseline_vehicles(self.study).items()}

    def evaluate_vehicle(self, spec: VehicleSpec, motor: str) -> Evaluation:
        """Objectives and constraints of one (scalar) vehicle with the motor at ``motor``.

        In a robust study over the same scenarios as a design: each case's values, and the
        tolerance factors on the vehicle's own values of the design variables (a suspended motor's
        k3, c3; the others have no mount), reduced the same way."""
        sc = self.scenarios
        if sc is None:
            F, C = self._evaluate_spec(spec, motor, 1)
            return Evaluation(F, C)
        Fs = np.empty((len(sc), 1, len(self.objectives)))
        Cs = np.empty((len(sc), 1, len(self.constraint_names)))
        for s in range(len(sc)):
            one = spec.with_(**sc.spec.cases[int(sc.case[s])].values)
            if motor == "suspended":
                one = one.with_(**{v.name: _variable_value(spec, v.name) * float(sc.factors(v.name)[s]) for v in self.variables})
            Fs[s], Cs[s] = self._evaluate_spec(one, motor, 1)
        F, C = reduce_scenarios(Fs, Cs, sc)
        return Evaluation(F, C)


class _SymbolicCorners:
    """The corner values :func:`~mounttune.metrics.vehicle_metrics.metric_value` reads (``m_motor``,
    ``corner_value``) with the design variables as casadi expressions."""

    def __init__(self, spec: VehicleSpec, values: dict[str, Any]) -> None:
        self.spec, self.values, self.m_motor = spec, values, spec.m_motor

    def corner_value(self, name: str, corner: str) -> Any:
        axle = f"{name}_{'front' if corner[0] == 'f' else 'rear'}"
        if axle in self.values:
            return self.values[axle]
        if name in self.values:
            return self.values[name]
        return self.spec.corner_value(name, corner)


def _variable_value(spec: VehicleSpec, name: str) -> float:
    """A design variable's value in a vehicle: ``k3`` the front corners' (shared), ``k3_rear`` the rear's."""
    base, _, axle = name.rpartition("_")
    if axle in ("front", "rear") and base:
        return float(np.ravel(spec.corner_value(base, axle[0] + "l"))[0])
    return float(np.ravel(spec.corner_value(name, "fl"))[0])


def baseline_vehicles(study: Study) -> dict[str, tuple[VehicleSpec, str]]:
    """The baselines of a vehicle study as (vehicle, motor position), by baseline name.

    ``integral`` and ``detached`` keep the study vehicle's body, wheel and motor masses and its
    tyres and suspensions (the motor joins the wheel or the body); ``nominal`` and listed designs
    are the study vehicle with the listed design-variable values.
    """
    assert study.vehicle is not None
    out: dict[str, tuple[VehicleSpec, str]] = {}
    for b in study.baselines:
        out[b.name] = _baseline_vehicle(study.vehicle, study.car.motor, b)
    return out


def _baseline_vehicle(spec: VehicleSpec, motor: str, b: Baseline) -> tuple[VehicleSpec, str]:
    if b.kind in ("integral", "detached"):
        return spec, b.kind
    return spec.with_(**b.values), motor


def problem_for(study: Study) -> QuarterCarProblem | VehicleProblem:
    """The problem of a study: :class:`VehicleProblem` for a vehicle study, else :class:`QuarterCarProblem`."""
    return VehicleProblem(study) if study.vehicle is not None else QuarterCarProblem(study)
