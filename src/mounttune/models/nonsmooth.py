"""Non-smooth elements of a ride model: tyre lift-off, bump/rebound stops, rattle end-stops, asymmetric damping.

The spectral metrics stay linear; these elements are used only by the time simulation of
:mod:`mounttune.simulate.nonsmooth`, and only when asked for (:class:`NonSmooth`).

Every element is *one-sided and piecewise linear*: an affine switching function

    h = hq·q + hv·q̇ + h0·x0 + hu·ẋ0 + hc

of the coordinates q (deviations from the static position, as in
:meth:`mounttune.models.network.Network.state_space`), the road heights x0 and road velocities ẋ0;
while ``h > 0`` the element adds the generalised force ``Q = force · h`` to the linear network.
Because the added force vanishes at ``h = 0`` the vector field is continuous across every switch
(no impacts, no sliding modes), and within a fixed set of active elements the car is linear and
affine, so it can be discretised exactly (:mod:`mounttune.simulate.nonsmooth`).

The elements, for a link between points a (the lower one: wheel, hub) and b (body corner, road,
motor), with ``t·q + e·x0 = a − b`` its relative displacement (deviation from static):

``liftoff``        tyre: the tyre force is ``max(0, k1·δ + c1·δ̇)`` with δ the tyre compression
                   *including the static part* ``W/k1`` (W the static wheel load). The linear model
                   applies ``W − Ft`` (Ft = k1(x1 − x0) + c1(ẋ1 − ẋ0), the seed's contact-force
                   fluctuation), so with ``h = Ft − W`` (N) the correction ``+h`` on the wheel
                   cancels the tension the tyre cannot carry: the wheel is airborne while h > 0.
``bump_stop``      ``h = (x1 − x2) − clearance`` (m): a spring ``k·h`` pushes body and wheel apart.
``rebound_stop``   ``h = (x2 − x1) − clearance`` (m): a spring ``k·h`` pulls them together.
``rattle_down`` / ``rattle_up``   the same on the motor mount, ``(x1 − x3)`` / ``(x3 − x1)`` beyond the
                   rattle space, stiffness ``rattle_stop_rate·k3``.
``damper_bump`` / ``damper_rebound``   ``h = ±(ẋ1 − ẋ2)`` (m/s): the damper coefficient is ``c2_bump``
                   while the suspension closes and ``c2_rebound`` while it opens (the base network
                   keeps c2; the element adds ``(c2_bump − c2)`` or ``(c2_rebound − c2)``).

A progressive stop is a stack of such springs with increasing onsets (``stop_progression``): the
stop stays piecewise linear, hence exact.

Each element is passive, with storage ``½·k·max(h, 0)²`` for the springs and
``½·k1·max(δ, 0)²`` for the tyre (whose force is zero whenever k1·δ + c1·δ̇ ≤ 0), so a car on a
constant road never gains energy (tests/test_nonsmooth.py checks it across every switch).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, check_nonnegative, check_positive, closest
from .network import Network

__all__ = [
    "DEFAULT_CLEARANCE",
    "DEFAULT_RATTLE_SPACE",
    "DEFAULT_STOP_RATE",
    "element_names",
    "NonSmooth",
    "quarter_elements",
    "Unilateral",
    "vehicle_elements",
]

Array = NDArray[np.float64]

# Defaults, SI units. Sources:
DEFAULT_CLEARANCE = 0.08  # m: the default study's 3σ suspension-travel limit (studies/default.toml,
#   docs/optimisation.md: "3σ suspension travel within the bump-stop clearance", ±80 mm)
DEFAULT_RATTLE_SPACE = 0.015  # m: the default study's rattle space (3σ motor rattle ≤ 15 mm)
DEFAULT_STOP_RATE = 10.0  # stop stiffness / the spring it backs (k2 or k3): our choice, see NonSmooth


@dataclass(frozen=True)
class NonSmooth:
    """Which non-smooth elements a time simulation adds, and their parameters (SI units).

    Attributes
    ----------
    liftoff : tyre lift-off on (the tyre cannot pull the wheel down).
    bump_clearance, rebound_clearance : suspension travel from the static position (m) at which the
        bump (closing) and rebound (opening) stops engage; None = no stop. Default 0.08 m, the
        default study's travel limit (``docs/optimisation.md``).
    stop_rate : stop stiffness as a multiple of k2 (–). Default 10, **our choice** (no source gives
        the seed car's stops): an order of magnitude stiffer than the spring it backs, so a stop
        limits the travel within a few centimetres at the §V jump's loads, while the stop's own
        frequency on the wheel (√((k1 + 10·k2)/m1) ≈ 17 Hz for seed-low) stays far below the
        1 kHz sampling.
    stop_progression : extra stages of a progressive stop: pairs (onset beyond the clearance (m),
        added stiffness as a multiple of k2), e.g. ``((0.02, 30.0),)``; default none (linear stop).
    rattle_space : motor travel on the hub from its static position (m) at which the motor meets its
        end-stops (both ways); None = no end-stops. Default 0.015 m, the default study's rattle space.
    rattle_stop_rate : end-stop stiffness as a multiple of k3 (–), default 10 (our choice, as
        ``stop_rate``). Suspended motor only.
    c2_bump, c2_rebound : suspension damping while closing / opening (N·s/m); None = c2 (symmetric,
        the default: the seed gives one c2).
    """

    liftoff: bool = True
    bump_clearance: float | None = DEFAULT_CLEARANCE
    rebound_clearance: float | None = DEFAULT_CLEARANCE
    stop_rate: float = DEFAULT_STOP_RATE
    stop_progression: tuple[tuple[float, float], ...] = ()
    rattle_space: float | None = DEFAULT_RATTLE_SPACE
    rattle_stop_rate: float = DEFAULT_STOP_RATE
    c2_bump: float | None = None
    c2_rebound: float | None = None

    def __post_init__(self) -> None:
        for name in ("bump_clearance", "rebound_clearance", "rattle_space"):
            value = getattr(self, name)
            if value is not None:
                check_positive(name, value, "m")
        check_positive("stop_rate", self.stop_rate)
        check_positive("rattle_stop_rate", self.rattle_stop_rate)
        for name in ("c2_bump", "c2_rebound"):
            value = getattr(self, name)
            if value is not None:
                check_nonnegative(name, value, "N·s/m")
        last = 0.0
        for i, stage in enumerate(self.stop_progression):
            if len(stage) != 2:
                raise InputError(f"stop_progression[{i}]", stage, "be a pair (onset m, added stiffness / k2)")
            onset = check_positive(f"stop_progression[{i}] onset", stage[0], "m")
            check_positive(f"stop_progression[{i}] rate", stage[1])
            if onset <= last:
                raise InputError(f"stop_progression[{i}] onset", onset, f"be > the previous onset {last:g} m")
            last = onset

    @classmethod
    def none(cls) -> "NonSmooth":
        """Every element off: the non-smooth simulation is then the linear one."""
        return cls(liftoff=False, bump_clearance=None, rebound_clearance=None, rattle_space=None)

    @classmethod
    def from_table(cls, table: Mapping[str, Any], where: str = "[nonlinear]") -> "NonSmooth":
        """From a ``[nonlinear]`` TOML table; keys as the attributes, ``false`` switches a stop off."""
        allowed = {f for f in cls.__dataclass_fields__}
        kwargs: dict[str, Any] = {}
        for key, value in table.items():
            if key not in allowed:
                raise InputError(f"{where} key", key, "be one of " + ", ".join(sorted(allowed)) + closest(key, sorted(allowed)))
            if key == "liftoff":
                if not isinstance(value, bool):
                    raise InputError(f"{where} liftoff", value, "be true or false")
                kwargs[key] = value
            elif key == "stop_progression":
                try:
                    kwargs[key] = tuple((float(a), float(b)) for a, b in value)
                except (TypeError, ValueError):
                    raise InputError(f"{where} stop_progression", value, "be a list of [onset m, rate] pairs") from None
            elif value is False:
                kwargs[key] = None
            elif isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(f"{where} {key}", value, "be a number (SI units) or false")
            else:
                kwargs[key] = float(value)
        return cls(**kwargs)

    def describe(self) -> dict[str, Any]:
        """The settings as plain JSON values (SI units; None = off)."""
        return {
            "liftoff": self.liftoff,
            "bump_clearance_m": self.bump_clearance,
            "rebound_clearance_m": self.rebound_clearance,
            "stop_rate_per_k2": self.stop_rate,
            "stop_progression": [list(s) for s in self.stop_progression],
            "rattle_space_m": self.rattle_space,
            "rattle_stop_rate_per_k3": self.rattle_stop_rate,
            "c2_bump_N_s_m": self.c2_bump,
            "c2_rebound_N_s_m": self.c2_rebound,
        }


@dataclass(frozen=True)
class Unilateral:
    """One one-sided element: while ``h > 0`` the generalised force ``force·h`` acts (see the module).

    Attributes (batch shape ``B`` of the network in front; n coordinates, r road inputs)
    ----------
    name, kind, corner : e.g. ``bump_stop_fl``, ``bump_stop``, ``fl`` (``""`` for a quarter car).
    unit : unit of h (N for lift-off, m for stops, m/s for dampers).
    hq, hv : (B + (n,)) coefficients of q (per m) and q̇ (per m/s).
    h0, hu : (B + (r,)) coefficients of x0 and ẋ0.
    hc : (B) constant part.
    force : (B + (n,)) generalised force per unit h (N or N·m per unit of h).
    gain : (B) the element's force per unit h (N per unit of h): the reported stop force is gain·h.
    adds : (output name, sign): outputs that include the element's force ``sign·gain·h``.
    holds : (output name, value (B)): outputs that equal ``value`` while the element is active.
    """

    name: str
    kind: str
    corner: str
    unit: str
    hq: Array
    hv: Array
    h0: Array
    hu: Array
    hc: Array
    force: Array
    gain: Array
    adds: tuple[tuple[str, float], ...] = ()
    holds: tuple[tuple[str, Array], ...] = field(default=(), repr=False)


def _vector(net: Network, point: Mapping[str, float]) -> tuple[Array, Array]:
    """Coordinate and input coefficients of a point of ``net`` (its own copy of the network rule)."""
    names = net.names
    t, e = np.zeros(len(names)), np.zeros(len(net.inputs))
    for key, v in point.items():
        if key in names:
            t[names.index(key)] += v
        elif key in net.inputs:
            e[net.inputs.index(key)] += v
        else:
            raise KeyError(f"unknown coordinate or input {key!r}")
    return t, e


def _relative(net: Network, link: str) -> tuple[Array, Array, Array]:
    """(t, e, value) of link ``link``: ``a − b = t·q + e·x0``, value its stiffness or damping."""
    lk = net.link(link)
    ta, ea = _vector(net, lk.a)
    tb, eb = _vector(net, lk.b)
    return ta - tb, ea - eb, np.asarray(lk.value, dtype=float)


def _corner_elements(net: Network, suffix: str, corner: str, load: Any, ns: NonSmooth, outputs: set[str]) -> list[Unilateral]:
    shape = net.batch_shape()
    n, r = len(net.names), len(net.inputs)

    def full(v: Any) -> Array:
        return np.broadcast_to(np.asarray(v, dtype=float), shape).copy()

    def vec(v: Array, gain: Any, size: int) -> Array:
        return np.asarray(gain, dtype=float)[..., None] * np.broadcast_to(v, shape + (size,))

    out: list[Unilateral] = []
    zq, zr = np.zeros(shape + (n,)), np.zeros(shape + (r,))
    if ns.liftoff:
        t, e, k1 = _relative(net, f"tyre_spring{suffix}")
        _, _, c1 = _relative(net, f"tyre_damper{suffix}")
        w = full(load)
        holds = tuple((name, w) for name in (f"contact_force{suffix}", f"contact_force_total{suffix}") if name in outputs)
        out.append(
            Unilateral(
                f"liftoff{suffix}", "liftoff", corner, "N", vec(t, k1, n), vec(t, c1, n), vec(e, k1, r), vec(e, c1, r),
                -w, np.broadcast_to(t, shape + (n,)).copy(), full(1.0), (), holds,
            )
        )

    def stops(link: str, kind_pos: str, kind_neg: str, clear_pos: float | None, clear_neg: float | None,
              stiffness: Array, stages: tuple[tuple[float, float], ...], base: Array, force_output: str) -> None:
        t, e, _ = _relative(net, link)
        adds_name = force_output if force_output in outputs else None
        for kind, sigma, clearance in ((kind_pos, 1.0, clear_pos), (kind_neg, -1.0, clear_neg)):
            if clearance is None:
                continue
            for stage, (onset, rate) in enumerate(((0.0, None),) + stages):
                k = stiffness if rate is None else rate * base
                name = f"{kind}{'' if stage == 0 else f'_stage{stage + 1}'}{suffix}"
                out.append(
                    Unilateral(
                        name, kind, corner, "m", sigma * vec(t, 1.0, n), zq.copy(), sigma * vec(e, 1.0, r), zr.copy(),
                        full(-(clearance + onset)), -sigma * vec(t, k, n), full(k),
                        ((adds_name, sigma),) if adds_name else (),
                    )
                )

    if ns.bump_clearance is not None or ns.rebound_clearance is not None:
        _, _, k2 = _relative(net, f"suspension_spring{suffix}")
        stops(f"suspension_spring{suffix}", "bump_stop", "rebound_stop", ns.bump_clearance, ns.rebound_clearance,
              ns.stop_rate * k2, ns.stop_progression, k2, f"body_force{suffix}")
    has_mount = any(lk.name == f"mount_spring{suffix}" for lk in net.links)
    if has_mount and ns.rattle_space is not None:
        _, _, k3 = _relative(net, f"mount_spring{suffix}")
        stops(f"mount_spring{suffix}", "rattle_down", "rattle_up", ns.rattle_space, ns.rattle_space,
              ns.rattle_stop_rate * k3, (), k3, f"mount_force{suffix}")
    for kind, sigma, coef in (("damper_bump", 1.0, ns.c2_bump), ("damper_rebound", -1.0, ns.c2_rebound)):
        if coef is None:
            continue
        t, e, c2 = _relative(net, f"suspension_damper{suffix}")
        extra = coef - c2
        if np.all(extra == 0):
            continue
        name = f"body_force{suffix}"
        out.append(
            Unilateral(
                f"{kind}{suffix}", kind, corner, "m/s", zq.copy(), sigma * vec(t, 1.0, n), zr.copy(), sigma * vec(e, 1.0, r),
                full(0.0), -sigma * vec(t, extra, n), full(extra), ((name, sigma),) if name in outputs else (),
            )
        )
    return out


def quarter_elements(car: Any, ns: NonSmooth, net: Network | None = None, outputs: set[str] | None = None) -> list[Unilateral]:
    """The elements of a :class:`~mounttune.models.quarter.QuarterCar` (static load ``car.static_load``)."""
    net = net or car.network()
    names = outputs if outputs is not None else set(car.output_names())
    return _corner_elements(net, "", "", car.static_load, ns, names)


def vehicle_elements(spec: Any, motor: str, ns: NonSmooth, net: Network | None = None, outputs: set[str] | None = None) -> list[Unilateral]:
    """The elements of every corner of a :class:`~mounttune.models.vehicle.VehicleSpec` (per-wheel static loads)."""
    from .vehicle import CORNERS

    net = net or spec.network(motor)
    names = outputs if outputs is not None else {o.name for o in spec.outputs(motor, net)}
    loads = spec.static_wheel_loads(motor)
    out: list[Unilateral] = []
    for c in CORNERS:
        out += _corner_elements(net, f"_{c}", c, loads[c], ns, names)
    return out


def element_names(elements: list[Unilateral]) -> tuple[str, ...]:
    return tuple(el.name for el in elements)

