"""The semi-active front of a study: a clipped skyhook/groundhook mount, simulated on random roads.

The mount law and the simulation are in :mod:`mounttune.simulate.semiactive`. This module sweeps
a tensor grid of (k3, c_sky, c_gnd), simulates all designs together on the study's roads (each
operating point's ISO class and speed, seeded), keeps the feasible non-dominated designs and
reports each objective with its statistical error. Numbers are **approximate** (simulation):

* **roads**: for each operating point, ``seeds`` selection seeds and ``seeds`` independent report
  seeds (``study.seed·1000 + i``), each a record of ``duration`` s at step ``dt``, band
  0.011 cycles/m up to the speed's ``1/(10·dt)`` Hz; the first ``t_from`` s are dropped (start-up);
* **estimate**: the control-variate mean square (:func:`estimate`, a passive companion per design) from batches
  of ``batch_s`` s; the error is the batch-means standard error (1σ) of that estimate, turned into
  an RMS error by ``σ_rms = σ_ms/(2·rms)``; over operating points the weighted mean squares and
  their errors combine as the passive study's objectives do (``Σ wᵢ msᵢ``, ``√Σ wᵢ² σᵢ²``);
* **selection bias**: the designs are *selected* on the selection seeds but *reported* on the
  report seeds (those of them still non-dominated there), so the reported values are not biased
  low by picking the luckiest noise; a design with ``c_sky = c_gnd`` inside the bounds is a
  passive mount and its value is exact (its companion is itself: error 0 up to rounding);
* **constraints**: as the passive study states them (``sigma × RMS ≤ max`` at every operating
  point, ``dynamic_load_ratio``, the static ``mount_sag``), on the estimates;
* **discretisation**: the front designs are rerun with Δt halved on the report seeds and the
  largest relative change of an objective is reported.

Defaults: ``c_min``/``c_max`` the study's c3 bounds (the passive grid's damping range), k3 over
the passive front's k3 range (×0.8 … ×1.25, log-spaced) and the gains over the passive front's c3
range (÷3 … ×3, clipped to [c_min, c_max], log-spaced).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..metrics.derived import mount_sag
from ..metrics.exact import exact_variance
from ..models.quarter import QuarterCar
from ..optimizers.front import Front
from ..optimizers.pareto import hypervolume, non_dominated
from ..road.profiles import ISO_BAND, RandomRoad
from ..road.spectrum import RoadSpectrum
from ..simulate.semiactive import SemiActiveLaw, simulate_semi_active
from .limits import LimitFront
from .study import Study

__all__ = ["companion_damping", "damping_range", "Estimate", "SemiActiveFront", "SemiActiveSettings", "semi_active_front", "semi_active_summary", "estimate"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SemiActiveSettings:
    """Simulation settings (SI units); see the module docstring."""

    dt: float = 1e-3
    duration: float = 12.0
    t_from: float = 2.0
    batch_s: float = 3.0
    seeds: int = 4
    k3_points: int = 4
    gain_points: int = 5
    c_min: float | None = None
    c_max: float | None = None

    def describe(self) -> str:
        """The settings in words (record length, start-up, Δt, seeds, batch length)."""
        return (
            f"simulation ({self.duration:g} s per road after {self.t_from:g} s of start-up, "
            f"dt = {self.dt:g} s, {self.seeds} selection + {self.seeds} report seeds per operating point, "
            f"batches of {self.batch_s:g} s)"
        )

    def short(self) -> str:
        """The settings as a tag: ``simulated: 12 s × 4 seeds, Δt = 1 ms, ±1σ``."""
        return f"simulated: {self.duration:g} s × {self.seeds} seeds, Δt = {1e3 * self.dt:g} ms, ±1σ"


@dataclass(frozen=True)
class Estimate:
    """Control-variate batch mean squares of one operating point (SI units squared).

    ``diff`` (D, S, B, p): batch mean squares of the semi-active mount minus those of its passive
    companion on the same road; ``exact`` (D, p): the companion's exact H2 mean square;
    ``plain`` (D, S, B, p): the semi-active batch mean squares alone; ``c_eq`` (D,): the
    semi-active mount's energy-equivalent damping Σ f v/Σ v² (N·s/m)."""

    diff: Array
    exact: Array
    plain: Array
    c_eq: Array

    def mean_square(self, seeds: slice = slice(None)) -> Array:
        """Estimated mean square (D, p) from the seeds ``seeds``."""
        return np.asarray(np.mean(self.diff[:, seeds], axis=(1, 2)) + self.exact)

    def standard_error(self, seeds: slice = slice(None)) -> Array:
        """Batch-means standard error (1σ) of :meth:`mean_square` (D, p)."""
        flat = self.diff[:, seeds].reshape(self.diff.shape[0], -1, self.diff.shape[-1])
        return np.asarray(np.std(flat, axis=1, ddof=1) / np.sqrt(flat.shape[1]))


def companion_damping(law: SemiActiveLaw) -> Array:
    """The passive companion's damping (N·s/m): the mean of the two gains, clipped to the bounds
    (with ``c_sky = c_gnd = c`` inside the bounds the companion is the design itself)."""
    c = 0.5 * (np.asarray(law.c_sky, dtype=float) + np.asarray(law.c_gnd, dtype=float))
    return np.asarray(np.clip(c, law.c_min, law.c_max), dtype=float)


def estimate(car: QuarterCar, k3: Array, law: SemiActiveLaw, outputs: list[str], spectrum: RoadSpectrum, t: Array, roads: Array, settings: SemiActiveSettings) -> Estimate:
    """The control-variate estimate of :mod:`mounttune.simulate.semiactive` for one operating point:
    the designs and their passive companions stepped together on the same roads, and the
    companions' exact H2 mean squares under the study's white road velocity."""
    d = k3.size
    c_ref = np.broadcast_to(companion_damping(law), (d,))
    both = SemiActiveLaw(*(np.concatenate([np.broadcast_to(np.asarray(a, dtype=float), (d,)), c_ref]) for a in (law.c_sky, law.c_gnd, law.c_min, law.c_max)))
    run = simulate_semi_active(car, np.concatenate([k3, k3]), both, outputs, t, roads, t_from=settings.t_from, batch_s=settings.batch_s)
    exact = exact_variance(car.with_(k3=k3, c3=c_ref), spectrum, outputs)
    ex = np.stack([np.broadcast_to(exact[o], k3.shape) for o in outputs], axis=-1)
    plain, comp = run.ms_batches[:d], run.ms_batches[d:]
    return Estimate(plain - comp, ex, plain, run.c_eq[:d])


@dataclass(frozen=True)
class SemiActiveFront:
    """The semi-active front (SI units). ``F``, ``F_error`` (k, m): objectives (weighted RMS) and
    their 1σ statistical errors on the report seeds; ``X`` (k, 3) the designs (k3, c_sky, c_gnd);
    ``constraints`` per name (k,) the constraint values; ``dt_change`` (m,) the largest relative
    change of each objective over the front when Δt is halved; ``mount_force_rms`` (k,) the RMS
    mount force (N, spring and damper) at the worst operating point."""

    objectives: tuple[str, ...]
    X: Array
    F: Array
    F_error: Array
    c_eq: Array
    constraints: dict[str, Array]
    constraint_errors: dict[str, Array]
    mount_force_rms: Array
    dt_change: Array
    c_bounds: tuple[float, float]
    designs_simulated: int
    method: str
    settings: SemiActiveSettings = field(repr=False)

    def records(self) -> list[dict[str, Any]]:
        out = []
        for i in range(len(self.F)):
            r: dict[str, Any] = {o: float(self.F[i, j]) for j, o in enumerate(self.objectives)}
            r.update({f"{o}_error": float(self.F_error[i, j]) for j, o in enumerate(self.objectives)})
            r.update({"k3": float(self.X[i, 0]), "c_sky": float(self.X[i, 1]), "c_gnd": float(self.X[i, 2]), "c_equivalent": float(self.c_eq[i])})
            r["mount_force_rms"] = float(self.mount_force_rms[i])
            r["constraints"] = {k: {"value": float(v[i]), "error": float(self.constraint_errors[k][i])} for k, v in self.constraints.items()}
            out.append(r)
        return out


def _grid(lo: float, hi: float, n: int) -> Array:
    return np.asarray(np.geomspace(lo, hi, n) if hi > lo else np.full(1, lo))


def _roads(point: Any, seeds: list[int], t: Array, dt: float) -> Array:
    band = (ISO_BAND[0], 0.1 / dt / point.speed)
    return np.stack([RandomRoad.iso(point.road_class, seed=s, band=band).wheel_inputs(t, point.speed, 1.0)[0] for s in seeds])


def _evaluate(study: Study, X: Array, seeds: list[int], s: SemiActiveSettings, dt: float, outs: list[str]) -> list[Estimate]:
    """The estimate at each operating point for designs X (D, 3) on the given seeds."""
    t = np.arange(int(round((s.duration + s.t_from) / dt)) + 1, dtype=float) * dt
    law = SemiActiveLaw(X[:, 1], X[:, 2], *damping_range(study, s))
    return [estimate(study.car, X[:, 0], law, outs, p.spectrum(), t, _roads(p, seeds, t, dt), s) for p in study.road]


def _combine(study: Study, ests: list[Estimate], seeds: slice) -> tuple[Array, Array, Array, Array]:
    """Over operating points: weighted mean squares and errors (the objectives) and the worst
    point's mean squares and errors (the constraints), each (D, p)."""
    w = np.array([p.weight for p in study.road], dtype=float)
    w = w / w.sum()
    ms = [e.mean_square(seeds) for e in ests]
    se = [e.standard_error(seeds) for e in ests]
    ms_w = sum(wi * m for wi, m in zip(w, ms))
    se_w = np.sqrt(sum((wi * e) ** 2 for wi, e in zip(w, se)))
    stack, err = np.stack(ms), np.stack(se)
    worst = np.argmax(stack, axis=0)
    return np.asarray(ms_w), np.asarray(se_w), np.take_along_axis(stack, worst[None], 0)[0], np.take_along_axis(err, worst[None], 0)[0]


def damping_range(study: Study, s: SemiActiveSettings, fields: tuple[str, str] = ("c_min", "c_max")) -> tuple[float, float]:
    """The damper's range [c_min, c_max] (N·s/m): the settings', else the study's c3 bounds (else
    ÷10 … ×10 its c3). ``fields`` names the two settings in the message (``--c-min``, ``--c-max``)."""
    c3 = {v.name: v for v in study.variables}.get("c3")
    lo = s.c_min if s.c_min is not None else (c3.low if c3 is not None else 0.1 * float(study.car.c3))
    hi = s.c_max if s.c_max is not None else (c3.high if c3 is not None else 10.0 * float(study.car.c3))
    if not 0 <= lo <= hi:
        lo_name = fields[0] if s.c_min is not None else "the study's c3 low bound"
        hi_name = fields[1] if s.c_max is not None else "the study's c3 high bound"
        field, value = (fields[1], hi) if s.c_max is not None else (fields[0], lo)
        raise InputError(field, value, f"keep {lo_name} ({lo:g}) <= {hi_name} ({hi:g}) N·s/m, c_min >= 0")
    return float(lo), float(hi)





def _constraints(study: Study, X: Array, worst: Array, worst_se: Array, outs: list[str]) -> tuple[dict[str, Array], dict[str, Array], Array]:
    """Constraint values and errors as the passive study states them; feasibility mask."""
    vals: dict[str, Array] = {}
    errs: dict[str, Array] = {}
    ok = np.ones(len(X), dtype=bool)
    rms = np.sqrt(worst)
    se_rms = worst_se / (2.0 * rms)
    for c in study.constraints:
        if c.metric == "mount_sag":
            v = np.asarray(mount_sag(study.car.with_(k3=X[:, 0])), dtype=float) * np.ones(len(X))
            e = np.zeros(len(X))
        elif c.metric == "dynamic_load_ratio":
            j = outs.index("contact_force")
            v = c.sigma * rms[:, j] / float(study.car.static_load)
            e = c.sigma * se_rms[:, j] / float(study.car.static_load)
        else:
            j = outs.index(c.metric)
            v, e = c.sigma * rms[:, j], c.sigma * se_rms[:, j]
        vals[c.name], errs[c.name] = v, e
        ok &= v <= c.limit
    return vals, errs, ok


def semi_active_front(study: Study, passive: Front, settings: SemiActiveSettings | None = None) -> SemiActiveFront:
    """The semi-active front of ``study`` (see the module docstring); ``passive`` sets the grid ranges."""
    s = settings or SemiActiveSettings()
    if study.car.motor != "suspended":
        raise InputError("car.motor", study.car.motor, "be 'suspended' for a semi-active mount")
    names = list(study.variable_names)
    if passive.empty:
        raise InputError("passive front", "empty", "have designs (it sets the semi-active grid)")
    k3p = passive.X[:, names.index("k3")] if "k3" in names else np.full(1, float(study.car.k3))
    c3p = passive.X[:, names.index("c3")] if "c3" in names else np.full(1, float(study.car.c3))
    c_min, c_max = damping_range(study, s)
    k3 = _grid(0.8 * k3p.min(), 1.25 * k3p.max(), s.k3_points)
    gains = _grid(max(c3p.min() / 3.0, c_min, 1e-9), min(c3p.max() * 3.0, c_max), s.gain_points)
    K, CS, CG = np.meshgrid(k3, gains, gains, indexing="ij")
    X = np.stack([K.ravel(), CS.ravel(), CG.ravel()], axis=1)
    objs = list(study.objectives)
    outs = sorted(set(objs) | {c.metric for c in study.constraints if c.metric not in ("mount_sag", "dynamic_load_ratio")} | {"contact_force", "mount_force"})
    base = study.seed * 1000
    select, report = list(range(base, base + s.seeds)), list(range(base + s.seeds, base + 2 * s.seeds))
    jo = [outs.index(o) for o in objs]
    # every design on both seed sets in one run: selected on the first, reported on the second
    ests = _evaluate(study, X, select + report, s, s.dt, outs)
    sel, rep = slice(0, s.seeds), slice(s.seeds, 2 * s.seeds)
    ms, _, worst, worst_se = _combine(study, ests, sel)
    _, _, feasible = _constraints(study, X, worst, worst_se, outs)
    F = np.sqrt(ms[:, jo])
    F = np.where(feasible[:, None] & np.all(np.isfinite(F), axis=1, keepdims=True), F, np.inf)
    finite = np.all(np.isfinite(F), axis=1)
    keep = np.zeros(len(X), dtype=bool)
    if finite.any():
        keep[np.flatnonzero(finite)[non_dominated(F[finite])]] = True
    if not keep.any():
        raise InputError("study", study.name, "have feasible semi-active designs on the swept grid")
    ms, se, worst, worst_se = _combine(study, ests, rep)
    # reported on the report seeds; of the selected designs those still non-dominated there
    Fr = np.sqrt(ms[keep][:, jo])
    kept = np.flatnonzero(keep)[non_dominated(Fr)]
    ms, se, worst, worst_se = ms[kept], se[kept], worst[kept], worst_se[kept]
    Xf = X[kept]
    c_eq = np.sum([p.weight * e.c_eq[kept] for p, e in zip(study.road, ests)], axis=0) / sum(p.weight for p in study.road)
    # the Δt check: the front designs on the report seeds with the step halved
    half, _, _, _ = _combine(study, _evaluate(study, Xf, report, s, s.dt / 2.0, outs), slice(None))
    vals, errs, _ = _constraints(study, Xf, worst, worst_se, outs)
    Fr = np.sqrt(ms[:, jo])
    Fe = se[:, jo] / (2.0 * Fr)
    jf = outs.index("mount_force")
    force = np.sqrt(worst[:, jf])
    dt_change = np.max(np.abs(np.sqrt(half[:, jo]) / Fr - 1.0), axis=0)
    # the law holds every passive mount (c_sky = c_gnd = c3 in the clip range): the front is the
    # non-dominated set of the simulated designs and the exact passive front together, so no
    # reported point is beaten by a passive design (passive points: error 0, marked exact)
    P = _passive_points(study, passive, names, c_min, c_max)
    if P is not None:
        Fp, Xp, Cp, fp = P
        Fu = np.vstack([Fr, Fp])
        nd = np.flatnonzero(non_dominated(Fu))
        semi_idx, pas_idx = nd[nd < len(Fr)], nd[nd >= len(Fr)] - len(Fr)
        Xf = np.vstack([Xf[semi_idx], Xp[pas_idx]])
        Fr = np.vstack([Fr[semi_idx], Fp[pas_idx]])
        Fe = np.vstack([Fe[semi_idx], np.zeros((pas_idx.size, Fr.shape[1]))])
        c_eq = np.concatenate([c_eq[semi_idx], Xp[pas_idx, 1]])
        vals = {k: np.concatenate([v[semi_idx], Cp[k][pas_idx]]) for k, v in vals.items()}
        errs = {k: np.concatenate([v[semi_idx], np.zeros(pas_idx.size)]) for k, v in errs.items()}
        force = np.concatenate([force[semi_idx], fp[pas_idx]])
    order = np.argsort(Fr[:, 0])
    method = (
        f"{s.describe()}; approximate: control-variate batch-means estimate (1σ errors), "
        f"damper force held over each step (Δt halved changes an objective by ≤ {100 * dt_change.max():.2f} %); "
        f"clipped hybrid skyhook/groundhook law, c in [{c_min:g}, {c_max:g}] N·s/m; the front is the non-dominated set of "
        "the simulated designs and the exact passive front (passive points exact, error 0)"
    )
    return SemiActiveFront(
        tuple(objs), Xf[order], Fr[order], Fe[order], c_eq[order],
        {k: v[order] for k, v in vals.items()}, {k: v[order] for k, v in errs.items()},
        force[order], dt_change, (c_min, c_max), len(X), method, s,
    )


def _passive_points(study: Study, passive: Front, names: list[str], c_min: float, c_max: float) -> tuple[Array, Array, dict[str, Array], Array] | None:
    """The passive front designs the semi-active law contains (c3 within the clip range), as
    semi-active points: objectives F (p, m), X (p, 3) = (k3, c3, c3), constraint values per name,
    RMS mount force at the worst operating point (N); None when there are none."""
    if not {"k3", "c3"} <= set(names) or passive.empty:
        return None
    k3, c3 = passive.X[:, names.index("k3")], passive.X[:, names.index("c3")]
    inside = (c3 >= c_min) & (c3 <= c_max)
    if not inside.any():
        return None
    spectra = [p.spectrum() for p in study.road]
    worst = max(sp.white_velocity_psd for sp in spectra) / spectra[0].white_velocity_psd
    var = exact_variance(study.car.with_(k3=k3[inside], c3=c3[inside]), spectra[0], ["mount_force"])["mount_force"]
    C = {c.name: passive.C[inside, j] for j, c in enumerate(study.constraints)}
    X = np.column_stack([k3[inside], c3[inside], c3[inside]])
    return passive.F[inside], X, C, np.sqrt(worst * np.asarray(var, dtype=float))


def semi_active_summary(semi: SemiActiveFront, active: LimitFront, ref: Array, active_hv: float) -> dict[str, Any]:
    """The semi-active front against the active limit: the ``"semi_active"`` block of
    ``mounttune limits --json`` and the report's semi-active row.

    Parameters
    ----------
    semi : SemiActiveFront
        The front of :func:`semi_active_front`.
    active : LimitFront
        The active-mount limit front of the same study (its force budget and chords).
    ref : ndarray, shape (m,)
        The hypervolume reference point (objective units).
    active_hv : float
        The active limit's reachable (chord) hypervolume, the fraction's denominator.

    Returns
    -------
    dict
        ``front`` (:meth:`SemiActiveFront.records`), ``law``, ``damping_bounds_Ns_per_m``,
        ``method``, ``simulation`` (settings), ``statistical_error``,
        ``dt_halved_max_relative_change``, ``hypervolume`` (of the point estimates),
        ``hypervolume_fraction_of_active`` (None when ``active_hv`` is 0),
        ``points_below_active_limit_at_3sigma`` and ``active_budget_exceeded`` (counts); plain
        JSON values.
    """
    s = semi.settings
    lo = semi.F - 3.0 * semi.F_error
    hv = hypervolume(semi.F, ref)
    return {
        "front": semi.records(),
        "law": "clipped hybrid skyhook/groundhook damper in parallel with k3: f_des = c_gnd·ẋ1 − c_sky·ẋ3 on the motor, "
        "c = clip(f_des/v, c_min, c_max) where f_des·v > 0 else c_min (v = ẋ1 − ẋ3)",
        "damping_bounds_Ns_per_m": list(semi.c_bounds),
        "method": semi.method,
        "simulation": {"duration_s": s.duration, "start_up_s": s.t_from, "dt_s": s.dt, "batch_s": s.batch_s,
                       "selection_seeds": s.seeds, "report_seeds": s.seeds, "designs_simulated": semi.designs_simulated},
        "statistical_error": "each objective_error is the 1σ batch-means standard error of the control-variate estimate on the "
        "report seeds (designs selected on other seeds); constraints use the point estimates",
        "dt_halved_max_relative_change": {o: float(v) for o, v in zip(semi.objectives, semi.dt_change)},
        "hypervolume": hv,
        "hypervolume_note": "of the point estimates (approximate); the fraction is of the active limit's reachable (chord) hypervolume",
        "hypervolume_fraction_of_active": hv / active_hv if active_hv > 0 else None,
        "points_below_active_limit_at_3sigma": int(np.sum(active.lower_bound_violation(lo) > 0)),
        "active_budget_exceeded": int(np.sum(semi.mount_force_rms > active.budgets["mount"])),
    }
