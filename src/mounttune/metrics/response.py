"""Sine-road frequency responses of quarter cars, their peaks and the natural modes."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, check_positive
from ..models.linalg import batched_eigvals
from ..models.network import Transfer
from ..models.quarter import QuarterCar
from .comfort import WK_OUTPUT, WK_SOURCE, wk_polynomials
from .exact import steady_or_unbounded
from .selection import batch_shape, checked_batch, select_outputs, with_frequency_axis

__all__ = ["frequency_response", "FrequencyResponse", "modes", "Peak"]


# ----- frequency response -----------------------------------------------------------------------
@dataclass(frozen=True)
class Peak:
    """Largest steady-state amplitude in the swept band and the frequency where it occurs."""

    value: NDArray[np.float64]
    frequency_hz: NDArray[np.float64]
    at_band_edge: NDArray[np.bool_]


@dataclass(frozen=True)
class FrequencyResponse:
    """Steady-state amplitudes for a sine road of amplitude ``road_amplitude`` (m).

    ``amplitude[name]`` has shape ``batch + (F,)``, SI units given by ``units[name]``. An unstable
    design has no steady state (its response to a sine grows without bound): its amplitudes are
    ``inf`` at every frequency. A design that cannot be computed (a NaN or inf parameter, a zero
    mass, k3 = 0) has NaN amplitudes. The other designs of the batch are unaffected.

    Built by :func:`frequency_response`. The amplitudes are **exact** (the transfer polynomials
    evaluated at s = j2πf, to rounding).

    Attributes
    ----------
    freqs_hz : array (F,)
        The frequencies of the sweep (Hz).
    road_amplitude : float
        Amplitude of the sine road (m).
    amplitude : dict of str to array (..., F)
        Steady-state amplitude of each output, batch shape of the car then frequency, in
        ``units[name]`` (N, m, m/s²).
    units : dict of str to str
        Display unit of each output (SI).
    car : QuarterCar
        The car as given (parameters over the batch shape ...).
    transfer : Transfer
        The transfer polynomials from road displacement, of the car with a trailing frequency axis on
        every parameter (coefficients of shape ``batch + (1,)``).

    Examples
    --------
    >>> from mounttune import frequency_response, preset
    >>> fr = frequency_response(preset("seed-low", "suspended"), [1.0, 10.0], outputs=["contact_force"])
    >>> fr.amplitude["contact_force"].round(3), fr.units["contact_force"]
    (array([ 145.873, 1143.586]), 'N')
    >>> fr.gain("contact_force", [5.0, 10.0]).round(3)  # any frequencies (Hz), same exact response
    array([ 456.951, 1143.586])
    >>> peak = frequency_response(fr.car, outputs=["contact_force"]).peaks()["contact_force"]
    >>> round(float(peak.value), 3), round(float(peak.frequency_hz), 3), bool(peak.at_band_edge)
    (1259.884, 13.961, False)
    """

    freqs_hz: NDArray[np.float64]
    road_amplitude: float
    amplitude: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    car: QuarterCar
    transfer: Transfer = field(repr=False)

    def gain(self, name: str, freqs_hz: ArrayLike) -> NDArray[np.float64]:
        """Amplitude of ``name`` at arbitrary frequencies; freqs broadcast against ``batch + (F,)``."""
        s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        src = WK_SOURCE if name == WK_OUTPUT else name
        with np.errstate(all="ignore"):
            g = np.abs(self.transfer.num[src](s) / self.transfer.den(s)) * self.road_amplitude
            if name == WK_OUTPUT:
                wn, wd = wk_polynomials()
                g = g * np.abs(wn(s) / wd(s))
        return _steady(g, self.transfer)

    def peaks(self, rounds: int = 4, points: int = 33) -> dict[str, Peak]:
        """Peak amplitude and its frequency for every output, refined around the grid maximum.

        An unstable design's peak is ``inf`` at frequency NaN (there is no steady state, so no
        resonance frequency either); a design that cannot be computed gives NaN for both.
        """
        f = self.freqs_hz
        out: dict[str, Peak] = {}
        for name, amp in self.amplitude.items():
            i = np.argmax(np.where(np.isnan(amp), -np.inf, amp), axis=-1)
            edge = (i == 0) | (i == f.size - 1)
            lo = f[np.maximum(i - 1, 0)]
            hi = f[np.minimum(i + 1, f.size - 1)]
            best_f = f[i]
            best_v = np.take_along_axis(amp, i[..., None], axis=-1)[..., 0]
            u = np.linspace(0.0, 1.0, points)
            for _ in range(rounds):
                grid = lo[..., None] * (hi / lo)[..., None] ** u  # log-spaced bracket
                vals = self.gain(name, grid)
                j = np.argmax(np.where(np.isnan(vals), -np.inf, vals), axis=-1)
                best_f = np.take_along_axis(grid, j[..., None], axis=-1)[..., 0]
                best_v = np.take_along_axis(vals, j[..., None], axis=-1)[..., 0]
                lo = np.take_along_axis(grid, np.maximum(j - 1, 0)[..., None], axis=-1)[..., 0]
                hi = np.take_along_axis(grid, np.minimum(j + 1, points - 1)[..., None], axis=-1)[..., 0]
            shape = batch_shape(self.car)
            finite = np.all(np.isfinite(amp), axis=-1)
            best_v = np.where(finite, best_v, amp[..., 0])  # inf (unstable) or NaN at every frequency
            best_f = np.where(finite, best_f, np.nan)
            edge = edge & finite
            out[name] = Peak(best_v.reshape(shape), best_f.reshape(shape), edge.reshape(shape))
        return out


def frequency_response(
    car: QuarterCar,
    freqs_hz: ArrayLike | None = None,
    amplitude: float = 0.005,
    outputs: Sequence[str] | None = None,
    fmin: float = 0.5,
    fmax: float = 30.0,
    points: int = 2000,
) -> FrequencyResponse:
    """Steady-state output amplitudes for a sine road of ``amplitude`` (m), the seed's 5 mm default.

    Frequencies are ``freqs_hz`` (Hz) or ``points`` log-spaced values in [fmin, fmax]. Returns
    amplitudes of shape ``batch + (F,)``; an unstable design has ``inf`` amplitudes (no steady
    state exists), a design that cannot be computed NaN (see :class:`FrequencyResponse`).

    Parameters
    ----------
    car : QuarterCar
        The quarter car; parameters (kg, N/m, N·s/m) scalars or arrays over a batch of designs (...).
    freqs_hz : array_like (F,), optional
        Frequencies (Hz). When given, ``fmin``, ``fmax`` and ``points`` are ignored.
    amplitude : float
        Amplitude of the sine road displacement (m, > 0); default 0.005 (the seed's 5 mm).
    outputs : sequence of str, optional
        Output names (:meth:`QuarterCar.output_names`, and ``body_accel_wk``); default every output
        of the structure plus ``body_accel_wk``.
    fmin, fmax : float
        Band of the default log-spaced grid (Hz, 0 < fmin < fmax); default 0.5–30 Hz.
    points : int
        Number of frequencies of the default grid (default 2000).

    Returns
    -------
    FrequencyResponse
        ``amplitude[name]`` of shape ``batch + (F,)`` in SI units (``units[name]``): **exact** to
        rounding (the transfer polynomials evaluated at s = j2πf); ``inf`` per unstable design, NaN
        per design that cannot be computed.

    Raises
    ------
    InputError
        If ``amplitude``, ``fmin`` or ``fmax`` is not positive, ``fmin >= fmax``, or an output name is
        unknown for the car's motor position.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import frequency_response, preset
    >>> car = preset("seed-low", "suspended", k3=np.array([32000.0, -1000.0, 0.0]))
    >>> fr = frequency_response(car, [1.0, 10.0], outputs=["body_accel"])
    >>> fr.amplitude["body_accel"].shape, fr.units["body_accel"]
    ((3, 2), 'm/s²')
    >>> fr.amplitude["body_accel"][1:]  # unstable (k3 < 0), cannot be computed (k3 = 0)
    array([[inf, inf],
           [nan, nan]])
    """
    car = checked_batch(car, outputs)
    check_positive("amplitude", amplitude, "m")
    if freqs_hz is None:
        fmin = check_positive("fmin", fmin, "Hz")
        fmax = check_positive("fmax", fmax, "Hz")
        if not fmin < fmax:
            raise InputError("fmin", fmin, f"be < fmax ({fmax} Hz)")
        freqs = np.geomspace(fmin, fmax, int(points))
    else:
        freqs = np.asarray(freqs_hz, dtype=float)
    names = [n for n in outputs] if outputs is not None else None
    outs, tr = select_outputs(with_frequency_axis(car), names)
    s = 2j * np.pi * freqs
    with np.errstate(all="ignore"):
        den = tr.den(s)
        amp = {o.name: _steady(np.abs(tr.num[o.name](s) / den) * amplitude, tr) for o in outs}
        if names is None or WK_OUTPUT in names:
            wn, wd = wk_polynomials()
            amp[WK_OUTPUT] = amp[WK_SOURCE] * np.abs(wn(s) / wd(s))
    if names is not None:
        amp = {n: amp[n] for n in names}
    shape = batch_shape(car) + freqs.shape
    amp = {n: np.broadcast_to(a, shape) for n, a in amp.items()}
    units = {o.name: o.unit for o in outs} | {WK_OUTPUT: "m/s²"}
    return FrequencyResponse(freqs, amplitude, amp, {n: units[n] for n in amp}, car, tr)


def _steady(amp: NDArray[np.float64], tr: Transfer) -> NDArray[np.float64]:
    """Amplitudes with inf for unstable and NaN for non-computable designs (one rule for all paths:
    :func:`mounttune.metrics.exact.steady_or_unbounded` on the transfer denominator)."""
    den = tr.den.dense()  # batch + (1, n+1): the car carries a trailing frequency axis
    return steady_or_unbounded(amp, den[..., 0, :])


def modes(car: QuarterCar) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Natural frequencies (Hz) and damping ratios (–) of a single design, sorted by frequency.

    A mode with damping ratio ζ <= 0 does not decay: the design is unstable (ζ < 0 grows). A design
    whose state space cannot be formed (k3 = 0, a NaN parameter) returns NaN for every mode.

    Parameters
    ----------
    car : QuarterCar
        One design: every parameter a scalar (kg, N/m, N·s/m). A batch is not supported.

    Returns
    -------
    freqs_hz : array (K,)
        Natural frequencies ``|λ|/2π`` (Hz) from the eigenvalues λ of the state matrix A with
        Im λ >= 0 (one per conjugate pair, one per real eigenvalue), ascending. Exact to the
        rounding of the eigenvalue solver. K is the number of coordinates (2 or 3) when every mode
        oscillates; an overdamped mode contributes two real eigenvalues.
    damping_ratios : array (K,)
        ``ζ = −Re λ/|λ|`` (dimensionless), in the same order; 1 for a real (overdamped) eigenvalue.
        Both arrays are NaN (length = number of coordinates) when A is not finite.

    Examples
    --------
    >>> from mounttune import modes, preset
    >>> f, zeta = modes(preset("seed-low", "suspended"))  # body, motor, wheel hop
    >>> f.round(3), zeta.round(3)
    (array([ 1.078,  6.422, 12.562]), array([0.29 , 0.486, 0.61 ]))
    >>> modes(preset("seed-low", "suspended", k3=0.0))[0]
    array([nan, nan, nan])
    """
    net = car.network()
    ss = net.state_space(car.outputs(net)[:1])
    lam = batched_eigvals(ss.A)
    if not np.all(np.isfinite(lam)):
        nan = np.full(len(net.coordinates), np.nan)
        return nan, nan.copy()
    lam = lam[np.imag(lam) >= 0]
    wn = np.abs(lam)
    order = np.argsort(wn)
    with np.errstate(all="ignore"):
        return wn[order] / (2 * np.pi), -np.real(lam[order]) / wn[order]
