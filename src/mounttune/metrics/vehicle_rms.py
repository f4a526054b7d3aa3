"""RMS of the whole vehicle's outputs on a random road: exact, with the wheelbase delay.

Under white road velocity (ISO 8608, w = 2, no band) every output's variance is an exact finite
expression in the vehicle's state space (:mod:`mounttune.metrics.vehicle_exact`): the H2 norms of
the front and rear inputs, the front–rear cross-covariance at lag ``τ = wheelbase/speed``, and for
the absolute pitch angle the window term of the axle height difference. Left and right tracks are
either the same signal (``tracks="correlated"``) or independent (``"independent"``, the default,
as :class:`mounttune.road.profiles.RandomRoad` without coherence); both are exact. With
``tracks="coherent"`` they have a frequency-dependent coherence γ(n)
(:class:`mounttune.road.coherence.TrackCoherence`, by default ``exp(−n·B)`` with the car's track B)
and the variances come from frequency-domain quadrature with an error bound
(:mod:`mounttune.metrics.vehicle_coherent`).

What is finite (and what ``inf`` means) follows the quarter car (:mod:`mounttune.metrics.rms`):
the tyre damper c1 passes road velocity into ``contact_force_total_*`` and ``wheel_accel_*``, so
their variance under white road velocity is infinite (``inf``, matching
``mounttune.units.quantity(name).white_finite``). The pitch angle is finite (it follows the height
difference of the axles, a stationary process); the roll angle is finite only on correlated
tracks (on independent tracks its static part follows the difference of two independent random
walks: ``inf``). Unstable designs give ``inf``, as the quarter car's H2 integral does.

With a seat (:class:`mounttune.models.vehicle.Seat`) the ISO 2631-1 comfort outputs are added
(:mod:`mounttune.metrics.comfort`): ``seat_accel_wk`` (Wk on the seat's vertical acceleration),
``pitch_accel_we`` and ``roll_accel_we`` (We on the body's angular accelerations, the seat's ry and
rx axes) and their vibration total value ``seat_comfort_av = √(a_wz² + 0.63²a_w,rx² + 0.40²a_w,ry²)``.
Each weighting filter's state space is appended to the car's (``ż = A_w z + B_w y``, driven by the
unweighted output y = C x + D u), so the weighted variance is the same exact delayed-Gramian
value as the others; a_v is then exact too (the axes' weighted variances add by definition).

Examples
--------
>>> from mounttune.models.vehicle import vehicle_preset
>>> from mounttune.road.spectrum import RoadSpectrum
>>> res = vehicle_rms(vehicle_preset("small-ev", "seed-low", "suspended"), "suspended",
...                   RoadSpectrum.iso("C", 20.0), ["cg_accel", "contact_force_total_fl"])
>>> f"{float(res.values['cg_accel']):.4f} m/s²", float(res.values["contact_force_total_fl"])
('0.5563 m/s²', inf)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, check_choice
from ..models.vehicle import CORNERS, VehicleSpec
from ..road.coherence import TrackCoherence
from ..road.spectrum import RoadSpectrum
from .comfort import (
    SEAT_SURFACE_FACTORS,
    WE,
    WK,
    Weighting,
    comfort_reaction,
    weighting_state_space,
)
from .derived import dynamic_load_ratio, lift_off_probability
from .vehicle_coherent import COHERENT_QUADRATURE, coherent_variance
from .vehicle_exact import EXACT_DELAY, TRACKS, delayed_white_variance, track_weights

__all__ = ["COMFORT_OUTPUT", "SEAT_AXES", "VEHICLE_TRACKS", "vehicle_rms", "VehicleRmsResult", "WEIGHTED_OUTPUTS", "weighted_system"]

# exact (vehicle_exact) and by quadrature (vehicle_coherent)
VEHICLE_TRACKS: tuple[str, ...] = (*TRACKS, "coherent")

# weighted output -> (unweighted output, ISO 2631-1 weighting); with a seat only
WEIGHTED_OUTPUTS: dict[str, tuple[str, Weighting]] = {
    "seat_accel_wk": ("seat_accel", WK),
    "pitch_accel_we": ("pitch_accel", WE),
    "roll_accel_we": ("roll_accel", WE),
}
# the seat-surface axis (ISO 2631-1 §8.2.3, comfort) of each weighted output
SEAT_AXES: dict[str, str] = {"seat_accel_wk": "z", "roll_accel_we": "rx", "pitch_accel_we": "ry"}
COMFORT_OUTPUT = "seat_comfort_av"


@dataclass(frozen=True)
class VehicleRmsResult:
    """RMS values (SI units) of whole-vehicle outputs on a white-velocity road, with their parts.

    Attributes
    ----------
    values : dict of name -> array (batch)
        RMS of each output; ``inf`` where the variance is infinite (see the module docstring).
    units : dict of name -> str
    method : dict of name -> str
        ``"exact H2 (Gramian, wheelbase delay)"`` for every output, or the quadrature's name
        (:data:`mounttune.metrics.vehicle_coherent.COHERENT_QUADRATURE`) for coherent tracks.
    rel_error : dict of name -> array (batch)
        Exact: estimated relative rounding error of the *variance* (see
        :mod:`mounttune.metrics.vehicle_exact`). Coherent: the quadrature's error bound of the
        variance over the variance. The RMS's relative error is half of it.
    direct, cross : dict of name -> array (batch)
        The variance's parts (SI units²): front and rear H2 norms (plus the pitch window term)
        and the front–rear cross term ``2σ²∫h_f(s+τ)h_r(s)ds``; NaN for coherent tracks (the
        quadrature does not split them).
    spectrum : RoadSpectrum
    tracks : str
        ``"correlated"``, ``"independent"`` or ``"coherent"``.
    coherence : TrackCoherence or None
        The coherence model of ``"coherent"`` tracks.
    delay : float
        τ = wheelbase / speed (s).
    static_load : dict of corner -> array (batch)
        Static tyre load of each wheel (N), for the road-holding metrics.
    """

    values: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    method: dict[str, str]
    rel_error: dict[str, NDArray[np.float64]]
    direct: dict[str, NDArray[np.float64]]
    cross: dict[str, NDArray[np.float64]]
    spectrum: RoadSpectrum
    tracks: str
    delay: float
    static_load: dict[str, NDArray[np.float64]]
    coherence: TrackCoherence | None = None

    def road_holding(self) -> dict[str, NDArray[np.float64]]:
        """Per wheel ``dynamic_load_ratio_<c>`` and ``lift_off_probability_<c>``, and the worst wheel's.

        As the quarter car's (:meth:`mounttune.metrics.rms.RmsResult.road_holding`): RMS
        ``contact_force_<c>`` (tyre spring force) over that wheel's static load, and the Gaussian
        lift-off probability Φ(−F_static/σ). Needs every ``contact_force_<c>`` in ``values``.
        """
        out: dict[str, NDArray[np.float64]] = {}
        for c in CORNERS:
            sigma, load = self.values[f"contact_force_{c}"], self.static_load[c]
            out[f"dynamic_load_ratio_{c}"] = np.asarray(dynamic_load_ratio(sigma, load))
            out[f"lift_off_probability_{c}"] = lift_off_probability(sigma, load)
        out["dynamic_load_ratio"] = np.max([out[f"dynamic_load_ratio_{c}"] for c in CORNERS], axis=0)
        out["lift_off_probability"] = np.max([out[f"lift_off_probability_{c}"] for c in CORNERS], axis=0)
        return out

    def comfort(self) -> str | list[str]:
        """ISO 2631-1 Annex C comfort reaction of ``seat_comfort_av`` (one label, or one per design)."""
        av = np.asarray(self.values[COMFORT_OUTPUT], dtype=float)
        labels = [comfort_reaction(float(v)) for v in av.ravel()]
        return labels[0] if av.ndim == 0 else labels


def vehicle_rms(
    spec: VehicleSpec,
    motor: str,
    spectrum: RoadSpectrum,
    outputs: Sequence[str] | None = None,
    tracks: str = "independent",
    chunk: int = 2048,
    coherence: TrackCoherence | None = None,
) -> VehicleRmsResult:
    """Exact RMS of the vehicle's outputs on a white-velocity road with the wheelbase delay.

    Parameters
    ----------
    spec : VehicleSpec
        The car; corner parameters may be arrays over a batch of designs (shape ``batch``).
    motor : str
        ``integral``, ``detached`` or ``suspended``.
    spectrum : RoadSpectrum
        Must have white road velocity (w = 2, no band limits); its speed sets τ = wheelbase/speed.
    outputs : sequence of str, optional
        Output names of :meth:`VehicleSpec.outputs` and, with a seat, of :data:`WEIGHTED_OUTPUTS`
        and ``seat_comfort_av`` (default all of them).
    tracks : str
        ``"independent"`` (default), ``"correlated"`` (both exact) or ``"coherent"`` (quadrature)
        left and right tracks.
    chunk : int
        Designs per vectorised step (the coherent quadrature uses chunks of 8).
    coherence : TrackCoherence, optional
        With ``tracks="coherent"``: the coherence model; default ``TrackCoherence.exponential(spec.track)``.

    Returns
    -------
    VehicleRmsResult
        Arrays of shape ``batch`` (floats for a single design).
    """
    check_choice("tracks", tracks, VEHICLE_TRACKS)
    if tracks == "coherent" and coherence is None:
        coherence = TrackCoherence.exponential(spec.track)
    if not spectrum.is_white_velocity:
        raise InputError(
            "spectrum", spectrum.describe(), "have w = 2 and no band limits for the exact whole-vehicle RMS"
        )
    net = spec.network(motor)
    base = spec.outputs(motor, net)
    known = {o.name: o for o in base}
    extra = list(WEIGHTED_OUTPUTS) + [COMFORT_OUTPUT] if spec.seat is not None else []
    wanted = list(outputs) if outputs is not None else list(known) + extra
    for name in wanted:
        if name not in known and name not in extra:
            raise InputError("output", name, f"be one of {', '.join(list(known) + extra)} for the {motor} motor")
    weighted = [w for w in WEIGHTED_OUTPUTS if w in wanted or (COMFORT_OUTPUT in wanted and w in extra)]
    # the unweighted outputs computed: those asked for, then the weighted outputs' sources
    outs = [known[n] for n in wanted if n in known]
    outs += [known[WEIGHTED_OUTPUTS[w][0]] for w in weighted if WEIGHTED_OUTPUTS[w][0] not in [o.name for o in outs]]
    ss = net.state_space([])  # A, B only: the output rows come unmasked from output_matrices
    c, d, e = net.output_matrices(outs, ss.A, ss.B)
    nq = len(net.coordinates)
    gain = -ss.B[..., :nq, :]  # the quasi-static gain G (state_space stores B[:n] = −G)
    static_scale = np.max(np.abs(c[..., :, :nq]) @ np.abs(gain), axis=-1) + np.max(np.abs(e), axis=-1)
    tau = spec.wheelbase / spectrum.speed
    level = 0.5 * spectrum.white_velocity_psd

    def variances(a: NDArray, b: NDArray, c: NDArray, d: NDArray, e: NDArray, scale: NDArray | None) -> dict[str, NDArray]:
        """variance, rel_error, direct, cross (..., p) of one system, exact or by quadrature."""
        if tracks != "coherent":
            r = delayed_white_variance(a, b, c, d, e, track_weights(tracks), tau, level, chunk, scale)
            return {"variance": r.variance, "rel_error": r.rel_error, "direct": r.direct, "cross": r.cross}
        assert coherence is not None
        q = coherent_variance(a, b, c, d, e, tau, 2.0 * level, spectrum.speed, coherence, scale)
        with np.errstate(all="ignore"):
            rel = np.where(q.variance > 0, q.abs_error / q.variance, np.where(q.abs_error > 0, np.inf, 0.0))
        nan = np.full(q.variance.shape, np.nan)
        return {"variance": q.variance, "rel_error": rel, "direct": nan, "cross": nan}

    res = variances(ss.A, ss.B, c, d, e, static_scale)
    batch = res["variance"].shape[:-1]
    names = [o.name for o in outs]
    parts = {k: {n: v[..., i] for i, n in enumerate(names)} for k, v in res.items()}
    for w in weighted:
        src = names.index(WEIGHTED_OUTPUTS[w][0])
        aw, bw, cw, dw = weighted_system(ss.A, ss.B, c[..., src, :], d[..., src, :], WEIGHTED_OUTPUTS[w][1])
        one = variances(aw, bw, cw, dw, np.zeros(dw.shape), None)
        for k in parts:
            parts[k][w] = one[k][..., 0]
    if COMFORT_OUTPUT in wanted:
        factors = {w: SEAT_SURFACE_FACTORS[SEAT_AXES[w]] ** 2 for w in WEIGHTED_OUTPUTS}
        for k in ("variance", "direct", "cross"):  # a_v² = Σ k_i² a_wi²: every part adds with k_i²
            parts[k][COMFORT_OUTPUT] = np.sum([f * parts[k][w] for w, f in factors.items()], axis=0)
        # exact: the largest rounding estimate; quadrature: the bounds add with the same factors
        parts["rel_error"][COMFORT_OUTPUT] = (
            np.max([parts["rel_error"][w] for w in WEIGHTED_OUTPUTS], axis=0) if tracks != "coherent"
            else np.sum([f * parts["rel_error"][w] * parts["variance"][w] for w, f in factors.items()], axis=0)
            / parts["variance"][COMFORT_OUTPUT]
        )

    def pick(arr: NDArray[np.float64]) -> NDArray[np.float64]:
        return arr if batch else np.float64(arr)  # type: ignore[return-value]

    units = {o.name: o.unit for o in base} | {w: known[src].unit for w, (src, _) in WEIGHTED_OUTPUTS.items() if w in extra}
    units |= {COMFORT_OUTPUT: "m/s²"} if extra else {}
    loads = spec.static_wheel_loads(motor)
    return VehicleRmsResult(
        values={n: np.sqrt(pick(parts["variance"][n])) for n in wanted},
        units={n: units[n] for n in wanted},
        method={n: COHERENT_QUADRATURE if tracks == "coherent" else EXACT_DELAY for n in wanted},
        rel_error={n: pick(parts["rel_error"][n]) for n in wanted},
        direct={n: pick(parts["direct"][n]) for n in wanted},
        cross={n: pick(parts["cross"][n]) for n in wanted},
        spectrum=spectrum,
        tracks=tracks,
        delay=tau,
        static_load={k: np.asarray(v, dtype=float) for k, v in loads.items()},
        coherence=coherence if tracks == "coherent" else None,
    )


def weighted_system(
    a: NDArray[np.float64], b: NDArray[np.float64], c_row: NDArray[np.float64], d_row: NDArray[np.float64], weighting: Weighting
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The car with ``weighting`` appended to one output ``y = c_row·x + d_row·u`` (used by the
    exact RMS here and by the time simulation, ``simulate.vehicle_run``, so both weight alike).

    ``[ẋ; ż] = [[A, 0], [B_w c_row, A_w]] [x; z] + [B; B_w d_row] u`` and the weighted output
    ``C_w z + D_w y``, with (A_w, B_w, C_w, D_w) the weighting's state-space form
    (:func:`~mounttune.metrics.comfort.weighting_state_space`, m states).

    Parameters
    ----------
    a, b : ndarray
        The car's state matrix (..., N, N) and input matrix (..., N, r).
    c_row, d_row : ndarray
        The output's state row (..., N) and feedthrough row (..., r).
    weighting : Weighting
        The ISO 2631-1 weighting (Wk, We).

    Returns
    -------
    tuple of ndarray
        A (..., N+m, N+m), B (..., N+m, r), C (..., 1, N+m), D (..., 1, r) of the weighted output.
    """
    af, bf, cf, df = weighting_state_space(weighting)
    shape = np.broadcast_shapes(a.shape[:-2], b.shape[:-2], c_row.shape[:-1], d_row.shape[:-1])
    n, m, r = a.shape[-1], af.shape[0], b.shape[-1]
    big_a = np.zeros(shape + (n + m, n + m))
    big_a[..., :n, :n] = a
    big_a[..., n:, :n] = bf[:, 0][:, None] * c_row[..., None, :]
    big_a[..., n:, n:] = af
    big_b = np.zeros(shape + (n + m, r))
    big_b[..., :n, :] = b
    big_b[..., n:, :] = bf[:, 0][:, None] * d_row[..., None, :]
    big_c = np.zeros(shape + (1, n + m))
    big_c[..., 0, :n] = df[0, 0] * c_row
    big_c[..., 0, n:] = cf[0]
    big_d = np.broadcast_to(df[0, 0] * d_row[..., None, :], shape + (1, r)).copy()
    return big_a, big_b, big_c, big_d

