"""Time-domain road inputs for the whole vehicle: the seed's jump, a pothole, sine roads, ISO 8608, measured.

Every profile gives the road height (m) under the four wheels at sample times t (s), in the corner
order fl, fr, rl, rr of ``mounttune.models.vehicle.CORNERS``, for a car driving at constant ``speed``
(m/s) with wheelbase ``L`` (m): the rear wheels see what the front wheels saw ``L/speed`` seconds
earlier. Between samples the simulation interpolates linearly (first-order hold); the simulated
response is exact for that interpolant.

Choices the seed leaves open (stated again in ``docs/vehicle.md``):

* jump (seed §V.C, Fig. 18: "changes to 0.1 m steeply at 6 s … decreases to 0 m from 6.5 s
  quickly"): linear ramps of ``JUMP_RAMP`` = 0.05 s up (6.00–6.05 s) and down (6.50–6.55 s)
  at the front wheels, on both tracks;
* pothole (not in the seed): a (1 − cos) dip of given depth and length along the road, see
  ``Pothole`` for the shape and why;
* sine roads (§V.D–E, Figs. 21, 24): 10 Hz or 15 Hz at the front wheels, amplitude
  ``SINE_AMPLITUDE`` = 5 mm (the seed's §III quarter-car amplitude; §V states none), both
  tracks in phase, starting from a flat road at t = 0.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, check_choice, check_nonnegative, check_positive
from .spectrum import ISO_BAND, ISO_CLASSES, RoadSpectrum

__all__ = [
    "JUMP_HEIGHT",
    "JUMP_RAMP",
    "POTHOLE_RUN_OUT",
    "POTHOLE_START",
    "ROAD_CHOICES",
    "SAMPLES_PER_PERIOD",
    "SINE_AMPLITUDE",
    "Jump",
    "MeasuredRoad",
    "Pothole",
    "RandomRoad",
    "RoadProfile",
    "Sine",
    "check_step",
    "parse_road",
]

JUMP_HEIGHT = 0.1  # m, seed §V.C
JUMP_UP, JUMP_DOWN = 6.0, 6.5  # s, seed §V.C
JUMP_RAMP = 0.05  # s, our choice for "steeply" / "quickly"
SINE_AMPLITUDE = 0.005  # m, seed §III
POTHOLE_START = 1.0  # m, our choice: a short flat run-in before the pothole's leading edge
POTHOLE_RUN_OUT = 3.0  # s simulated after the rear wheels leave a pothole (the jump's 10 s leave 3.45 s)


SAMPLES_PER_PERIOD = 10
"""Fewest time samples per period of a road's highest frequency. The simulation holds the sampled
road linearly between samples (exact for that interpolant), so the step must resolve the road:
with N samples per period the linear interpolant of a sine stays within π²/(2N²) of its amplitude
(4.9 % at N = 10) and nothing aliases, where N < 2 (above the Nyquist frequency) would turn a
2000 Hz sine sampled every 1 ms into a near-constant road and a meaningless tiny response."""


class RoadProfile(Protocol):
    """What the simulation needs from a road."""

    def max_step(self, speed: float) -> tuple[float, str]:
        """The largest time step (s) that resolves this road at ``speed`` (m/s), and why (words)."""
        ...

    @property
    def description(self) -> str:
        """One line naming the road and its parameters."""
        ...

    def wheel_inputs(self, t: NDArray[np.float64], speed: float, wheelbase: float) -> NDArray[np.float64]:
        """Road height (m) under fl, fr, rl, rr at times t (s): shape (4, T)."""
        ...

    def default_duration(self, speed: float, wheelbase: float) -> float:
        """A sensible simulated duration (s)."""
        ...


def _axles(front_left: NDArray[np.float64], front_right: NDArray[np.float64], rear_left: NDArray[np.float64], rear_right: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.stack([front_left, front_right, rear_left, rear_right])


@dataclass(frozen=True)
class Jump:
    """A plateau of ``height`` (m) reached by linear ramps: up over [t_up, t_up + rise], down over
    [t_down, t_down + fall] (s, at the front wheels). ``tracks``: "both" or "left".

    The defaults are the seed's jump (§V.C): 0.1 m, up at 6 s, down at 6.5 s, ramps of
    ``JUMP_RAMP`` = 0.05 s (our choice). The rear wheels see it one wheelbase later.

    Attributes
    ----------
    height : float
        Plateau height (m, > 0).
    t_up, t_down : float
        Start of the rise and of the fall at the front wheels (s; t_down >= t_up + rise).
    rise, fall : float
        Durations of the linear ramps (s, > 0).
    tracks : str
        ``"both"`` (both tracks) or ``"left"`` (the left wheels only; the right track stays flat).

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import Jump
    >>> Jump().track(np.array([5.0, 6.025, 6.2, 6.525, 7.0]))  # front-wheel height (m) at t (s)
    array([0.  , 0.05, 0.1 , 0.05, 0.  ])
    >>> Jump(tracks="left").wheel_inputs(np.array([6.2]), 20.0, 2.7)[:, 0]  # fl, fr, rl, rr (m)
    array([0.1, 0. , 0.1, 0. ])
    """

    height: float = JUMP_HEIGHT
    t_up: float = JUMP_UP
    t_down: float = JUMP_DOWN
    rise: float = JUMP_RAMP
    fall: float = JUMP_RAMP
    tracks: str = "both"

    def __post_init__(self) -> None:
        check_positive("jump height", self.height, "m")
        check_nonnegative("jump start", self.t_up, "s")
        check_positive("jump rise time", self.rise, "s")
        check_positive("jump fall time", self.fall, "s")
        if not self.t_down >= self.t_up + self.rise:
            raise InputError("jump end", self.t_down, f"be >= start + rise time = {self.t_up + self.rise} s")
        if self.tracks not in ("both", "left"):
            raise InputError("jump tracks", self.tracks, "be both or left")

    @property
    def description(self) -> str:
        """One line saying what the road is (heights in m, times in s)."""
        return (
            f"jump {self.height:g} m: up {self.t_up:g}–{self.t_up + self.rise:g} s, down "
            f"{self.t_down:g}–{self.t_down + self.fall:g} s (front wheels, linear ramps), {self.tracks} tracks"
        )

    def track(self, tau: ArrayLike) -> NDArray[np.float64]:
        """Height (m) at time tau (s) of the front wheels."""
        knots = [self.t_up, self.t_up + self.rise, self.t_down, self.t_down + self.fall]
        return np.interp(np.asarray(tau, dtype=float), knots, [0.0, self.height, self.height, 0.0], left=0.0, right=0.0)

    def wheel_inputs(self, t: NDArray[np.float64], speed: float, wheelbase: float) -> NDArray[np.float64]:
        """Road height (m) under fl, fr, rl, rr at times ``t`` (s): shape (4, T); the rear wheels delayed by wheelbase/speed."""
        delay = wheelbase / check_positive("speed", speed, "m/s")
        front, rear = self.track(t), self.track(t - delay)
        if self.tracks == "left":
            return _axles(front, 0 * front, rear, 0 * rear)
        return _axles(front, front, rear, rear)

    def default_duration(self, speed: float, wheelbase: float) -> float:
        """A sensible simulated duration (s): 10 s, the seed's jump and its settling."""
        return 10.0

    def max_step(self, speed: float) -> tuple[float, str]:
        """The largest time step (s) that resolves the shortest ramp, and why (words)."""
        ramp = min(self.rise, self.fall)
        return ramp / SAMPLES_PER_PERIOD, f"{SAMPLES_PER_PERIOD} samples over its shortest ramp of {ramp:g} s"


@dataclass(frozen=True)
class Pothole:
    """A pothole: a dip of ``depth`` (m) over ``length`` (m) of road, its leading edge ``start`` (m)
    ahead of the front wheels at t = 0.

    **Shape.** The (1 − cos) dip (a haversine, the inverted form of the standard discrete bump of
    ride and road-holding studies)::

        z(s) = −(depth/2)·(1 − cos(2π (s − start)/length))   for start <= s <= start + length,
        z(s) = 0                                              elsewhere,

    with s the distance along the road (m); at speed v a wheel at s = v·t sees z(v·t). The depth is
    reached at mid-length, and height and slope are continuous at both edges.

    **Why not a sharp edge.** The car models have a *point-contact* tyre with a damper c1 on the
    road velocity. A sharp-edged (rectangular) pothole is a step in height under that point, i.e.
    an impulse of road velocity and an unbounded c1·ẋ0 force, which no real tyre transmits: the
    tyre's footprint envelopes the edge and feels a smooth dip of about the footprint's length
    (≈ 0.1–0.2 m for a car tyre). The (1 − cos) dip is that enveloped profile in its usual
    idealised form, with bounded road velocity ``π·depth·v/length`` (m/s). To model a sharp pothole,
    take ``length`` = its length plus one footprint.

    **Sampling.** As for every profile, the simulation holds the sampled heights linearly between
    samples; :meth:`max_step` asks for :data:`SAMPLES_PER_PERIOD` samples over the dip.

    Attributes
    ----------
    depth : float
        Depth at mid-length (m, > 0).
    length : float
        Length along the road (m, > 0).
    start : float
        Distance from the front wheels' position at t = 0 to the leading edge (m, >= 0); default
        ``POTHOLE_START`` = 1 m (our choice). The rear wheels reach it one wheelbase later.
    tracks : str
        ``"left"`` (default: a pothole is a local defect met by the wheels of one side; the right
        track stays flat) or ``"both"``. A quarter car sees the left track.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune.road.profiles import Pothole
    >>> hole = Pothole(depth=0.05, length=0.5)
    >>> hole.description
    'pothole 50 mm deep, 0.5 m long (1 − cos dip) from 1 m, left track'
    >>> hole.profile(np.array([0.9, 1.125, 1.25, 1.5])).round(6)  # height (m) at distance (m)
    array([ 0.   , -0.025, -0.05 ,  0.   ])
    >>> hole.track(np.array([0.0, 0.0625]), 20.0).round(6)  # front wheels at t (s), 20 m/s
    array([ 0.  , -0.05])
    >>> hole.max_step(20.0)
    (0.0025, '10 samples over its 0.5 m at 20 m/s (0.025 s)')
    >>> Pothole(depth=-1.0, length=0.5)
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: pothole depth must be a finite number > 0 m, got -1.0
    """

    depth: float
    length: float
    start: float = POTHOLE_START
    tracks: str = "left"

    def __post_init__(self) -> None:
        check_positive("pothole depth", self.depth, "m")
        check_positive("pothole length", self.length, "m")
        check_nonnegative("pothole start", self.start, "m")
        if self.tracks not in ("both", "left"):
            raise InputError("pothole tracks", self.tracks, "be both or left")

    @property
    def description(self) -> str:
        track = "left track" if self.tracks == "left" else "both tracks"
        return (
            f"pothole {self.depth * 1e3:g} mm deep, {self.length:g} m long (1 − cos dip) from {self.start:g} m, {track}"
        )

    def profile(self, s: ArrayLike) -> NDArray[np.float64]:
        """Height (m) at distance ``s`` (m) along the road: the (1 − cos) dip, 0 outside it."""
        x = (np.asarray(s, dtype=float) - self.start) / self.length
        inside = (x >= 0.0) & (x <= 1.0)
        dip = 0.5 * self.depth * (1.0 - np.cos(2.0 * math.pi * np.clip(x, 0.0, 1.0)))
        return np.where(inside, 0.0 - dip, 0.0)  # 0.0 − dip: no −0.0 at the edges

    def track(self, tau: ArrayLike, speed: float) -> NDArray[np.float64]:
        """Height (m) under the front wheels at time ``tau`` (s) driving at ``speed`` (m/s)."""
        return self.profile(check_positive("speed", speed, "m/s") * np.asarray(tau, dtype=float))

    def wheel_inputs(self, t: NDArray[np.float64], speed: float, wheelbase: float) -> NDArray[np.float64]:
        delay = wheelbase / check_positive("speed", speed, "m/s")
        front, rear = self.track(t, speed), self.track(np.asarray(t, dtype=float) - delay, speed)
        if self.tracks == "left":
            return _axles(front, 0 * front, rear, 0 * rear)
        return _axles(front, front, rear, rear)

    def default_duration(self, speed: float, wheelbase: float) -> float:
        """Until :data:`POTHOLE_RUN_OUT` = 3 s after the rear wheels have left the pothole (s)."""
        return (self.start + self.length + wheelbase) / check_positive("speed", speed, "m/s") + POTHOLE_RUN_OUT

    def max_step(self, speed: float) -> tuple[float, str]:
        span = self.length / check_positive("speed", speed, "m/s")
        return span / SAMPLES_PER_PERIOD, (
            f"{SAMPLES_PER_PERIOD} samples over its {self.length:g} m at {speed:g} m/s ({span:g} s)"
        )


@dataclass(frozen=True)
class Sine:
    """A sine road of ``frequency`` (Hz at the front wheels) and ``amplitude`` (m) from time ``start``
    (s), flat before; both tracks in phase.

    Attributes
    ----------
    frequency : float
        Frequency at the front wheels (Hz, > 0); the rear wheels see the same road one wheelbase later.
    amplitude : float
        Amplitude (m, > 0); default ``SINE_AMPLITUDE`` = 0.005 m (the seed's 5 mm).
    start : float
        Time the sine starts at the front wheels (s, >= 0); the road is flat before.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import Sine
    >>> road = Sine(10.0)
    >>> road.description
    'sine 10 Hz, amplitude 5 mm from t = 0 s, both tracks'
    >>> road.wheel_inputs(np.array([0.0, 0.025]), 20.0, 2.7).round(6)  # (4, T): fl, fr, rl, rr (m)
    array([[0.   , 0.005],
           [0.   , 0.005],
           [0.   , 0.   ],
           [0.   , 0.   ]])
    >>> road.max_step(20.0)  # the largest time step (s) that resolves it
    (0.01, '10 samples per period of its 10 Hz')
    """

    frequency: float
    amplitude: float = SINE_AMPLITUDE
    start: float = 0.0

    def __post_init__(self) -> None:
        check_positive("sine frequency", self.frequency, "Hz")
        check_positive("sine amplitude", self.amplitude, "m")
        check_nonnegative("sine start", self.start, "s")

    @property
    def description(self) -> str:
        """One line saying what the road is (frequency, amplitude, start)."""
        return f"sine {self.frequency:g} Hz, amplitude {self.amplitude * 1e3:g} mm from t = {self.start:g} s, both tracks"

    def track(self, tau: ArrayLike) -> NDArray[np.float64]:
        """Height (m) at time ``tau`` (s) of the front wheels (zero before ``start``)."""
        tau = np.asarray(tau, dtype=float) - self.start
        return np.where(tau >= 0.0, self.amplitude * np.sin(2.0 * math.pi * self.frequency * tau), 0.0)

    def wheel_inputs(self, t: NDArray[np.float64], speed: float, wheelbase: float) -> NDArray[np.float64]:
        """Road height (m) under fl, fr, rl, rr at times ``t`` (s): shape (4, T); the rear wheels delayed by wheelbase/speed."""
        delay = wheelbase / check_positive("speed", speed, "m/s")
        front, rear = self.track(t), self.track(t - delay)
        return _axles(front, front, rear, rear)

    def default_duration(self, speed: float, wheelbase: float) -> float:
        """A sensible simulated duration (s): 5 s."""
        return 5.0

    def max_step(self, speed: float) -> tuple[float, str]:
        """The largest time step (s) that resolves the sine, and why (words)."""
        return 1.0 / (SAMPLES_PER_PERIOD * self.frequency), f"{SAMPLES_PER_PERIOD} samples per period of its {self.frequency:g} Hz"


@dataclass(frozen=True)
class RandomRoad:
    """A Gaussian ISO 8608 road realised as a periodic sum of sinusoids (seeded).

    Spatial frequencies ``n_k = k/Lp`` (cycles/m) inside ``band`` with ``Lp`` the period (m), and
    complex coefficients ``a_k = (g1 + i·g2)·√(Gd(n_k)·Δn)`` with g1, g2 independent standard normal,
    so each component has variance Gd(n_k)·Δn: the profile variance is the spectrum's integral
    over the band (midpoint rule) and the profile is Gaussian. Left and right tracks are
    uncorrelated when ``coherence_cutoff`` is None, else they have coherence
    ``γ(n) = exp(−n/coherence_cutoff)`` (a simple model of our choice: long waves are common to
    both tracks). The rear wheels follow the front ones at a distance of one wheelbase.

    ``period_samples`` (default: the number of samples) sets ``Lp = period_samples·speed·Δt``;
    the realisation depends on the seed, the time grid and the speed.

    Attributes
    ----------
    gd_n0 : float
        Gd(n0), single-sided displacement PSD at n0 = 0.1 cycles/m (m³).
    waviness : float
        Exponent w of Gd(n) ∝ n^(−w) (dimensionless, default 2).
    band : (float, float)
        Spatial band of the components (cycles/m); default :data:`ISO_BAND` = (0.011, 2.83).
    seed : int
        Seed of the random number generator (a realisation is reproducible).
    coherence_cutoff : float or None
        Spatial frequency (cycles/m) of the left/right coherence ``exp(−n/coherence_cutoff)``; None
        for uncorrelated tracks.
    period_samples : int or None
        Samples per period of the profile; None for the number of time samples.
    label : str
        Display name, e.g. "ISO C".

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import RandomRoad
    >>> road = RandomRoad.iso("C", seed=1)
    >>> road.description
    'ISO C: Gd(n0) = 256e-6 m³, w = 2, band 0.011–2.83 cycles/m, seed 1, uncorrelated tracks'
    >>> h = road.wheel_inputs(np.arange(2000) * 1e-3, 20.0, 2.7)  # (4, T), m
    >>> h.shape, bool(np.allclose(h[2, 135:], h[0, :-135]))  # rear = front 2.7 m (135 samples) later
    ((4, 2000), True)
    """

    gd_n0: float
    waviness: float = 2.0
    band: tuple[float, float] = ISO_BAND
    seed: int = 0
    coherence_cutoff: float | None = None
    period_samples: int | None = None
    label: str = ""

    def __post_init__(self) -> None:
        RoadSpectrum(self.gd_n0, 1.0, self.waviness, self.band)  # validates gd_n0, waviness, band
        if self.coherence_cutoff is not None:
            check_positive("coherence cutoff", self.coherence_cutoff, "cycles/m")

    @classmethod
    def iso(cls, road_class: str, **kwargs: object) -> RandomRoad:
        """Class A…H at its geometric-mean Gd(n0)."""
        check_choice("road class", road_class, tuple(ISO_CLASSES))
        return cls(ISO_CLASSES[road_class], label=f"ISO {road_class}", **kwargs)  # type: ignore[arg-type]

    def spectrum(self, speed: float) -> RoadSpectrum:
        """The road's ISO 8608 spectrum at ``speed`` (m/s), as the spectral metrics take it."""
        return RoadSpectrum(self.gd_n0, speed, self.waviness, self.band, self.label)

    @property
    def description(self) -> str:
        """One line saying what the road is (spectrum, band, seed, track coherence)."""
        coh = "uncorrelated tracks" if self.coherence_cutoff is None else f"coherence exp(−n/{self.coherence_cutoff:g})"
        return (
            f"{self.label or 'random road'}: Gd(n0) = {self.gd_n0 * 1e6:g}e-6 m³, w = {self.waviness:g}, "
            f"band {self.band[0]:g}–{self.band[1]:g} cycles/m, seed {self.seed}, {coh}"
        )

    def components(self, samples: int, dt: float, speed: float) -> dict[str, NDArray[np.float64]]:
        """Spatial frequencies n (cycles/m), spacing dn, and complex coefficients of both tracks (m)."""
        period = self.period_samples or samples
        ds = speed * dt
        lp = period * ds
        k = np.arange(1, (period + 1) // 2)
        n = k / lp
        inside = (n >= self.band[0]) & (n <= self.band[1])
        if not np.any(inside):
            raise InputError("random road period", lp, f"be long enough for the band {self.band} cycles/m")
        if self.band[1] > 0.5 / ds:
            raise InputError("random road band", self.band, f"be below the sampling limit {0.5 / ds:g} cycles/m")
        dn = 1.0 / lp
        scale = np.where(inside, np.sqrt(self.spectrum(speed).spatial_psd(n) * dn), 0.0)
        rng = np.random.default_rng(self.seed)
        g = rng.standard_normal((4, n.size))
        left = scale * (g[0] + 1j * g[1])
        other = scale * (g[2] + 1j * g[3])
        if self.coherence_cutoff is None:
            right = other
        else:
            gamma = np.exp(-n / self.coherence_cutoff)
            right = gamma * left + np.sqrt(1.0 - gamma**2) * other
        return {"n": n, "dn": np.asarray(dn), "k": k, "left": left, "right": right, "period": np.asarray(period)}

    def wheel_inputs(self, t: NDArray[np.float64], speed: float, wheelbase: float) -> NDArray[np.float64]:
        """Road height (m) under fl, fr, rl, rr at times ``t`` (s), one seeded realisation: shape (4, T)."""
        t = np.asarray(t, dtype=float)
        check_positive("speed", speed, "m/s")
        dt = float(t[1] - t[0])
        comp = self.components(t.size, dt, speed)
        period = int(comp["period"])
        delay = np.exp(-2j * math.pi * comp["n"] * wheelbase)
        shift = np.exp(2j * math.pi * comp["n"] * speed * t[0])  # profile position of the first sample
        rows = []
        for coeffs in (comp["left"], comp["right"], comp["left"] * delay, comp["right"] * delay):
            spec = np.zeros(period // 2 + 1, dtype=complex)
            spec[comp["k"]] = coeffs * shift * (period / 2.0)  # irfft: h_j = Re Σ a_k e^{2πi k j/N}
            one = np.fft.irfft(spec, n=period)
            rows.append(np.resize(one, t.size))  # periodic continuation
        return np.stack(rows)

    def default_duration(self, speed: float, wheelbase: float) -> float:
        """A sensible simulated duration (s): 20 s."""
        return 20.0

    def max_step(self, speed: float) -> tuple[float, str]:
        """The largest time step (s) that resolves the band's highest frequency at ``speed`` (m/s), and why (words)."""
        f = self.band[1] * speed
        return 1.0 / (SAMPLES_PER_PERIOD * f), (
            f"{SAMPLES_PER_PERIOD} samples per period of its highest frequency, band edge "
            f"{self.band[1]:g} cycles/m × {speed:g} m/s = {f:g} Hz"
        )


@dataclass(frozen=True)
class MeasuredRoad:
    """A measured profile: ``distance`` (m, strictly increasing) and heights (m) of both tracks.

    The front wheels start one wheelbase into the profile so that both axles are on measured
    road from t = 0; past the last point the height is held. ``source`` names the file.

    Attributes
    ----------
    distance : array (P,)
        Distance along the road (m), strictly increasing, at least 2 points.
    left, right : array (P,)
        Heights of the left and right tracks (m), finite; linearly interpolated between points.
    source : str
        Where the profile comes from (the file, for :meth:`from_csv`).
    description : str
        One line naming the profile (set on construction).

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import MeasuredRoad
    >>> road = MeasuredRoad(np.arange(5.0), np.array([0.0, 0.01, 0.0, -0.01, 0.0]), np.zeros(5))
    >>> road.description
    'measured profile (0–4 m, 5 points)'
    >>> road.wheel_inputs(np.array([0.0, 0.05]), 10.0, 2.7).round(6)  # front wheels start at 2.7 m
    array([[-0.007, -0.008],
           [ 0.   ,  0.   ],
           [ 0.   ,  0.005],
           [ 0.   ,  0.   ]])
    """

    distance: NDArray[np.float64]
    left: NDArray[np.float64]
    right: NDArray[np.float64]
    source: str = ""
    description: str = field(init=False)

    def __post_init__(self) -> None:
        d = np.asarray(self.distance, dtype=float)
        for name, arr in (("distance", d), ("left height", self.left), ("right height", self.right)):
            arr = np.asarray(arr, dtype=float)
            if arr.ndim != 1 or arr.size < 2 or arr.size != d.size:
                raise InputError(f"profile {name}", arr.shape, f"be a 1-D array of >= 2 values, as long as distance ({d.size})")
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise InputError(f"profile {name}", f"{arr[bad[0]]} at point {bad[0] + 1}", "be finite (m)")
        steps = np.diff(d)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0])
            raise InputError("profile distance", f"{d[i + 1]} after {d[i]} at point {i + 2}", "be strictly increasing (m)")
        object.__setattr__(self, "description", f"measured profile {self.source or ''} ({d[0]:g}–{d[-1]:g} m, {d.size} points)".replace("  ", " "))

    @classmethod
    def from_csv(cls, path: str | Path) -> MeasuredRoad:
        """Read ``distance,height`` or ``distance,left,right`` rows (m); one header line allowed."""
        p = Path(path)
        try:
            text = p.read_text()
        except FileNotFoundError:
            raise InputError("road file", str(p), "exist") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError("road file", str(p), f"be a readable text file ({exc})") from None
        # every message names the file and its line number (1-based, blank lines and header counted)
        values: list[list[float]] = []
        lines: list[int] = []
        texts: list[str] = []
        first = True
        for lineno, line in enumerate(text.splitlines(), 1):
            row = next(csv.reader([line]), [])
            if not row or not any(c.strip() for c in row):
                continue
            try:
                values.append([float(c) for c in row])
            except ValueError:
                if first:
                    first = False
                    continue  # header
                raise InputError(f"{p.name} line {lineno}", ",".join(row), "hold numbers: distance (m), height (m)") from None
            first = False
            lines.append(lineno)
            texts.append(",".join(row))
        if len(values) < 2:
            raise InputError("road file", str(p), "hold at least 2 rows of distance (m), height (m)")
        odd = [k for k, v in enumerate(values) if len(v) not in (2, 3) or len(v) != len(values[0])]
        if odd:
            k = odd[0]
            raise InputError(
                f"{p.name} line {lines[k]}", texts[k],
                f"have 2 columns (distance, height) or 3 (distance, left, right), as many as line {lines[0]}",
            )
        table = np.array(values)
        bad = np.flatnonzero(~np.all(np.isfinite(table), axis=1))
        if bad.size:
            raise InputError(f"{p.name} line {lines[bad[0]]}", texts[bad[0]], "hold finite numbers (m)")
        back = np.flatnonzero(np.diff(table[:, 0]) <= 0)
        if back.size:
            i = int(back[0]) + 1
            raise InputError(
                f"{p.name} line {lines[i]}", texts[i],
                f"have a distance greater than the previous row's {table[i - 1, 0]:g} m (line {lines[i - 1]}): distances increase strictly",
            )
        arr = np.array(values)
        right = arr[:, 2] if arr.shape[1] == 3 else arr[:, 1]
        return cls(arr[:, 0], arr[:, 1], right, source=str(p))

    def wheel_inputs(self, t: NDArray[np.float64], speed: float, wheelbase: float) -> NDArray[np.float64]:
        """Road height (m) under fl, fr, rl, rr at times ``t`` (s), interpolated in the profile: shape (4, T)."""
        check_positive("speed", speed, "m/s")
        if self.distance[-1] - self.distance[0] < wheelbase:
            raise InputError("profile length", float(self.distance[-1] - self.distance[0]), f"be at least the wheelbase {wheelbase:g} m")
        s = self.distance[0] + wheelbase + speed * np.asarray(t, dtype=float)

        def at(x: NDArray[np.float64], h: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.interp(x, self.distance, h)

        return _axles(at(s, self.left), at(s, self.right), at(s - wheelbase, self.left), at(s - wheelbase, self.right))

    def default_duration(self, speed: float, wheelbase: float) -> float:
        """The time (s) until the rear wheels reach the end of the profile at ``speed`` (m/s)."""
        return max((self.distance[-1] - self.distance[0] - wheelbase) / speed, 0.0)

    def max_step(self, speed: float) -> tuple[float, str]:
        """The largest time step (s): one sample per smallest profile spacing at ``speed`` (m/s), and why (words)."""
        # the profile's own sampling sets its highest frequency: speed/(2·spacing) at its Nyquist
        # limit; a time step longer than one spacing would skip measured points (aliasing). We
        # require one sample per smallest spacing, not 10 per Nyquist period: a measured
        # profile's content near its own Nyquist limit is measurement noise, not road.
        spacing = float(np.min(np.diff(self.distance)))
        return spacing / speed, f"one sample per profile spacing of {spacing:g} m at {speed:g} m/s"


def check_step(road: RoadProfile, speed: float, dt: float) -> None:
    """InputError unless the time step ``dt`` (s) resolves ``road`` at ``speed`` (m/s).

    The one check against aliasing for every road (see :data:`SAMPLES_PER_PERIOD` and each road's
    ``max_step``); the message names the road and the step, and the largest step allowed.
    """
    limit, why = road.max_step(speed)
    if dt > limit * (1.0 + 1e-12):
        raise InputError(
            "road",
            road.description,
            f"be resolved by the time step: dt = {dt:g} s is above {limit:.3g} s ({why}); "
            "choose a smaller time step (dt, --dt) or a road of lower frequency (--road)",
        )


ROAD_CHOICES = (
    "jump, jump-left, sine10, sine15, sine:<Hz>, iso:<A..H>[:seed], pothole:<depth m>:<length m>[:<start m>], "
    "or a .csv file"
)


def parse_road(text: str) -> RoadProfile:
    """The road named on the command line (see ``ROAD_CHOICES``).

    Parameters
    ----------
    text : str
        ``jump`` (the seed's jump, :class:`Jump`), ``jump-left`` (left wheels only), ``sine10``,
        ``sine15`` or ``sine:<Hz>`` (a 5 mm :class:`Sine`), ``iso:<A..H>[:seed]`` (a
        :class:`RandomRoad` of that ISO 8608 class, seed default 0),
        ``pothole:<depth>:<length>[:<start>]`` (a ``Pothole`` on the left track, metres; start
        default ``POTHOLE_START``) or a path ending in ``.csv`` (a :class:`MeasuredRoad`,
        :meth:`MeasuredRoad.from_csv`).

    Returns
    -------
    RoadProfile
        The road: heights (m) under the four wheels at sample times (s), ``wheel_inputs`` of shape
        (4, T).

    Raises
    ------
    InputError
        If ``text`` names no road, or the CSV file cannot be read (the message names the line).

    Examples
    --------
    >>> from mounttune import parse_road
    >>> parse_road("sine:12").description
    'sine 12 Hz, amplitude 5 mm from t = 0 s, both tracks'
    >>> road = parse_road("iso:c:3")
    >>> type(road).__name__, road.label, road.seed
    ('RandomRoad', 'ISO C', 3)
    >>> parse_road("pothole:0.05:0.6").description
    'pothole 50 mm deep, 0.6 m long (1 − cos dip) from 1 m, left track'
    """
    if text == "jump":
        return Jump()
    if text == "jump-left":
        return Jump(tracks="left")
    if text in ("sine10", "sine15"):
        return Sine(float(text[4:]))
    m = re.fullmatch(r"sine:([0-9.eE+-]+)", text)
    if m:
        try:
            freq = float(m.group(1))
        except ValueError:
            raise InputError("--road", text, "give the sine frequency as a number of Hz, e.g. sine:12") from None
        return Sine(freq)
    m = re.fullmatch(r"iso:([A-Ha-h])(?::(\d+))?", text)
    if m:
        return RandomRoad.iso(m.group(1).upper(), seed=int(m.group(2) or 0))
    if text == "pothole" or text.startswith("pothole:"):
        parts = text.split(":")
        if len(parts) not in (3, 4):
            raise InputError("--road", text, "give a pothole as pothole:<depth m>:<length m>[:<start m>], e.g. pothole:0.05:0.6")
        try:
            values = [float(p) for p in parts[1:]]
        except ValueError:
            raise InputError("--road", text, "give the pothole's depth, length and start as numbers of m, e.g. pothole:0.05:0.6") from None
        return Pothole(values[0], values[1], values[2] if len(values) == 3 else POTHOLE_START)
    if text.lower().endswith(".csv"):
        return MeasuredRoad.from_csv(text)
    raise InputError("--road", text, "be " + ROAD_CHOICES)
