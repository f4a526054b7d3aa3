"""RMS of the whole vehicle's outputs on a random road: exact, with the wheelbase delay.

Under white road velocity (ISO 8608, w = 2, no band) every output's variance is an exact finite
expression in the vehicle's state space (:mod:`mounttune.metrics.vehicle_exact`): the H2 norms of
the front and rear inputs, the front–rear cross-covariance at lag ``τ = wheelbase/speed``, and for
the absolute pitch angle the window term of the axle height difference. Left and right tracks are
either the same signal (``tracks="correlated"``) or independent (``"independent"``, the default,
as :class:`mounttune.road.profiles.RandomRoad` without coherence); both are exact.

What is finite (and what ``inf`` means) follows the quarter car (:mod:`mounttune.metrics.rms`):
the tyre damper c1 passes road velocity into ``contact_force_total_*`` and ``wheel_accel_*``, so
their variance under white road velocity is infinite (``inf``, matching
``mounttune.units.quantity(name).white_finite``). The pitch angle is finite (it follows the height
difference of the axles, a stationary process); the roll angle is finite only on correlated
tracks (on independent tracks its static part follows the difference of two independent random
walks: ``inf``). Unstable designs give ``inf``, as the quarter car's H2 integral does.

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
from ..road.spectrum import RoadSpectrum
from .derived import dynamic_load_ratio, lift_off_probability
from .vehicle_exact import EXACT_DELAY, TRACKS, delayed_white_variance, track_weights

__all__ = ["vehicle_rms", "VehicleRmsResult"]


@dataclass(frozen=True)
class VehicleRmsResult:
    """RMS values (SI units) of whole-vehicle outputs on a white-velocity road, with their parts.

    Attributes
    ----------
    values : dict of name -> array (batch)
        RMS of each output; ``inf`` where the variance is infinite (see the module docstring).
    units : dict of name -> str
    method : dict of name -> str
        ``"exact H2 (Gramian, wheelbase delay)"`` for every output.
    rel_error : dict of name -> array (batch)
        Estimated relative rounding error of the *variance* (see
        :mod:`mounttune.metrics.vehicle_exact`); the RMS's is half of it.
    direct, cross : dict of name -> array (batch)
        The variance's parts (SI units²): front and rear H2 norms (plus the pitch window term)
        and the front–rear cross term ``2σ²∫h_f(s+τ)h_r(s)ds``.
    spectrum : RoadSpectrum
    tracks : str
        ``"correlated"`` or ``"independent"``.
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


def vehicle_rms(
    spec: VehicleSpec,
    motor: str,
    spectrum: RoadSpectrum,
    outputs: Sequence[str] | None = None,
    tracks: str = "independent",
    chunk: int = 2048,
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
        Output names of :meth:`VehicleSpec.outputs` (default all).
    tracks : str
        ``"independent"`` (default) or ``"correlated"`` left and right tracks.
    chunk : int
        Designs per vectorised step.

    Returns
    -------
    VehicleRmsResult
        Arrays of shape ``batch`` (floats for a single design).
    """
    check_choice("tracks", tracks, TRACKS)
    if not spectrum.is_white_velocity:
        raise InputError(
            "spectrum", spectrum.describe(), "have w = 2 and no band limits for the exact whole-vehicle RMS"
        )
    net = spec.network(motor)
    outs = spec.outputs(motor, net)
    if outputs is not None:
        known = {o.name: o for o in outs}
        for name in outputs:
            if name not in known:
                raise InputError("output", name, f"be one of {', '.join(known)} for the {motor} motor")
        outs = [known[name] for name in outputs]
    ss = net.state_space([])  # A, B only: the output rows come unmasked from output_matrices
    c, d, e = net.output_matrices(outs, ss.A, ss.B)
    nq = len(net.coordinates)
    gain = -ss.B[..., :nq, :]  # the quasi-static gain G (state_space stores B[:n] = −G)
    static_scale = np.max(np.abs(c[..., :, :nq]) @ np.abs(gain), axis=-1) + np.max(np.abs(e), axis=-1)
    tau = spec.wheelbase / spectrum.speed
    res = delayed_white_variance(
        ss.A, ss.B, c, d, e, track_weights(tracks), tau, 0.5 * spectrum.white_velocity_psd, chunk, static_scale
    )
    batch = res.variance.shape[:-1]
    names = [o.name for o in outs]

    def pick(arr: NDArray[np.float64], i: int) -> NDArray[np.float64]:
        v = arr[..., i]
        return v if batch else np.float64(v)  # type: ignore[return-value]

    loads = spec.static_wheel_loads(motor)
    return VehicleRmsResult(
        values={n: np.sqrt(pick(res.variance, i)) for i, n in enumerate(names)},
        units={o.name: o.unit for o in outs},
        method={n: EXACT_DELAY for n in names},
        rel_error={n: pick(res.rel_error, i) for i, n in enumerate(names)},
        direct={n: pick(res.direct, i) for i, n in enumerate(names)},
        cross={n: pick(res.cross, i) for i, n in enumerate(names)},
        spectrum=spectrum,
        tracks=tracks,
        delay=tau,
        static_load={k: np.asarray(v, dtype=float) for k, v in loads.items()},
    )
