"""Whole-vehicle ride model: body heave, pitch and roll on four corners (seed §V, Figs. 16–17).

The body is a rigid sprung mass with heave ``z`` (m, up), pitch ``theta`` (rad) and roll ``phi``
(rad), axes of ISO 8855 (x forward, y left, z up): positive pitch is nose *down* and positive roll
lifts the left side, so the body's corner above wheel ``c`` moves

    front left  z − lf·θ + (t/2)·φ        front right  z − lf·θ − (t/2)·φ
    rear left   z + lr·θ + (t/2)·φ        rear right   z + lr·θ − (t/2)·φ

Each corner carries the quarter car of :mod:`mounttune.models.quarter`: a wheel on its tyre (k1, c1) and
suspension (k2, c2) to the body corner, with the motor

``integral``
    in the wheel: the wheel coordinate carries wheel + motor mass (7 DOF);
``detached``
    on the body at the corner: the motor masses join the sprung body, which shifts the sprung
    mass centre and adds to the pitch and roll inertia (7 DOF);
``suspended``
    on the hub through k3/c3 with its own heave coordinate (11 DOF).

An optional ``Seat`` adds one DOF: the occupant's mass on the seat cushion (a spring and a
damper) at a point ``(x, y)`` of the body, which moves ``z − x·θ + y·φ``; the cushion's force acts
on the body at that point (the body carries the occupant). Without a seat the network is unchanged.

Road inputs are ``road_fl``, ``road_fr``, ``road_rl``, ``road_rr`` (m). The network is built with
:class:`mounttune.models.network.Network`, the same builder as the quarter car, so every parameter may be an
array over a batch of designs.

The seed does not give the body (it cites its ref. 11); ``PRESET_NOTES`` and ``docs/vehicle.md``
state our choice. In the *decoupled* configuration (lf = lr, pitch inertia m·lf·lr, roll inertia
m·(t/2)²) the body is dynamically four independent corner masses m/4 and each corner of the vehicle
responds exactly as the quarter car to any road input without warp (x_fl + x_rr = x_fr + x_rl).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Mapping, Union

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, check_choice, closest
from ..units import BODY_PARAMETERS, PARAMETERS, check_parameter, describe
from .linalg import batched_eig, batched_solve
from .network import Network, Output, StateSpace, Term
from .quarter import MOTOR_POSITIONS, PRESETS, CarSpec, G

__all__ = ["AXLE_FIELDS", "AXLES", "CORNERS", "decoupled_body", "DRIVER_SEAT", "Seat", "seat_from_table", "SEAT_PRESETS", "FIELDS", "load_vehicle", "Mode", "PITCH_DYNAMIC_INDEX", "PRESET_NOTES", "ROAD_INPUTS", "ROLL_INDEX", "small_ev_body", "SMALL_EV_GEOMETRY", "Value", "vehicle_preset", "VehicleSpec"]

Value = Union[float, NDArray[np.float64]]
CORNERS: tuple[str, ...] = ("fl", "fr", "rl", "rr")
ROAD_INPUTS: tuple[str, ...] = tuple(f"road_{c}" for c in CORNERS)
AXLES: tuple[str, ...] = ("front", "rear")
# corner fields that may differ between the axles (VehicleSpec.front / .rear); m_motor is shared
# because the detached motor's body (VehicleSpec.body) places four equal motor masses
AXLE_FIELDS: tuple[str, ...] = ("m_wheel", "k1", "c1", "k2", "c2", "k3", "c3")

VEHICLE_FILE_TABLES = ("vehicle", "seat", "nonlinear")  # the tables a vehicle file may hold
# field -> (unit, zero allowed)
FIELDS: dict[str, tuple[str, bool]] = {
    k: (BODY_PARAMETERS[k].unit, BODY_PARAMETERS[k].zero_allowed) for k in BODY_PARAMETERS
} | {k: (PARAMETERS[k].unit, PARAMETERS[k].zero_allowed) for k in ("k1", "c1", "k2", "c2", "k3", "c3")}  # corner: as the quarter car


@dataclass(frozen=True)
class Seat:
    """A seat cushion and its occupant on the body: one vertical DOF. SI units, scalars.

    Attributes
    ----------
    k : float
        Cushion vertical stiffness under the occupant (N/m).
    c : float
        Cushion vertical damping (N·s/m).
    mass : float
        Occupant mass on the cushion (kg), one rigid mass (the seat-surface acceleration of
        ISO 2631-1 is taken as this mass's acceleration).
    x, y : float
        Seat position (m) ahead of and left of the body's own mass centre (ISO 8855 axes, as
        :class:`VehicleSpec`'s lf); the body point under it moves ``z − x·θ + y·φ``.
    name : str
        Display name.

    Raises
    ------
    InputError
        A value outside its range of :data:`mounttune.units.SEAT_PARAMETERS`, named ``seat.<field>``.

    Examples
    --------
    >>> seat = Seat(k=47374.0, c=1131.0, mass=75.0, x=0.1, y=0.37)
    >>> round(seat.natural_frequency_hz, 3), round(seat.damping_ratio, 3)
    (4.0, 0.3)
    """

    k: float
    c: float
    mass: float
    x: float = 0.0
    y: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        for f in ("k", "c", "mass", "x", "y"):
            check_parameter(f"seat_{f}", getattr(self, f), f"seat.{f}")

    @property
    def natural_frequency_hz(self) -> float:
        """√(k/m)/2π (Hz): the occupant's bounce frequency on a rigid floor."""
        return math.sqrt(self.k / self.mass) / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> float:
        """c / (2√(k·m)) (dimensionless) on a rigid floor."""
        return self.c / (2.0 * math.sqrt(self.k * self.mass))


# Driver seat of the small-EV preset: every value is OUR CHOICE, labelled as such (no source gives
# this car's seat). A 75 kg occupant (a round adult mass) on a cushion with a 4.0 Hz bounce
# frequency on a rigid floor (k = m·(2π·4)²) and damping ratio 0.3; the driver's hip point 1.25 m
# behind the front axle (x = 1.35 − 1.25 = 0.10 m ahead of the mass centre of the equal-split
# body) and 0.37 m left of the centre line (a left-hand-drive driver seat).
_SEAT_MASS, _SEAT_FREQ_HZ, _SEAT_ZETA = 75.0, 4.0, 0.3
_SEAT_K = _SEAT_MASS * (2.0 * math.pi * _SEAT_FREQ_HZ) ** 2
DRIVER_SEAT = Seat(
    k=_SEAT_K, c=2.0 * _SEAT_ZETA * math.sqrt(_SEAT_K * _SEAT_MASS), mass=_SEAT_MASS, x=0.10, y=0.37,
    name="driver (our choice: 75 kg, 4.0 Hz, ζ 0.3, 0.10 m ahead, 0.37 m left)",
)
SEAT_PRESETS: dict[str, Seat] = {"driver": DRIVER_SEAT}


@dataclass(frozen=True)
class VehicleSpec:
    """A four-wheeled car with the same corner at all four wheels unless ``front``/``rear`` say otherwise. SI units.

    Attributes
    ----------
    sprung_mass : float
        Body mass without the motors (kg).
    pitch_inertia, roll_inertia : float
        Body inertia about its own mass centre, without motors (kg·m²).
    lf, lr : float
        Distance from the body's mass centre to the front and rear axle (m).
    track : float
        Lateral distance between left and right wheel centres (m).
    m_wheel : float or array (...)
        Unsprung mass of one corner without its motor (kg).
    m_motor : float or array (...)
        Mass of one motor (kg).
    k1, c1 : float or array (...)
        Tyre stiffness (N/m) and damping (N·s/m), per wheel.
    k2, c2 : float or array (...)
        Suspension stiffness (N/m) and damping (N·s/m), per corner.
    k3, c3 : float or array (...)
        Motor mount stiffness (N/m, default 32000) and damping (N·s/m, default 1000), suspended
        motor only.
    name, source : str
        Display name and where the values come from.
    front, rear : mapping of str -> float or array (...)
        Per-axle values of corner fields (``AXLE_FIELDS``) that replace the shared value on
        that axle's two corners, e.g. ``front={"k3": 4e4}``; empty (the default): the same corner
        at all four wheels. :meth:`with_` sets them as ``k3_front``, ``k3_rear``.
    seat : Seat or None
        An optional seat and occupant (one more DOF, outputs ``seat_accel`` and ``seat_travel``);
        None (default) leaves the model exactly as without it.

    Corner parameters may be arrays over a batch of designs (e.g. a k3 × c3 grid); the geometry
    and body values are scalars. Scalars are checked on construction (InputError outside their
    plausible range, :func:`mounttune.units.check_parameter`).

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import PRESETS, VehicleSpec
    >>> corner = PRESETS["seed-low"]("integral")  # the CarSpec of the seed-low corner
    >>> spec = VehicleSpec.from_corner(corner, k3=np.array([2e4, 4e4]))
    >>> spec.sprung_mass, spec.wheelbase, spec.batch_shape()  # small-EV body: 4 × 330 kg
    (1320.0, 2.7, (2,))
    >>> [round(float(w), 1) for w in spec.static_wheel_loads("integral").values()]  # N, fl fr rl rr
    [3824.6, 3824.6, 3824.6, 3824.6]
    """

    sprung_mass: float
    pitch_inertia: float
    roll_inertia: float
    lf: float
    lr: float
    track: float
    m_wheel: Value
    m_motor: Value
    k1: Value
    c1: Value
    k2: Value
    c2: Value
    k3: Value = 32000.0
    c3: Value = 1000.0
    name: str = ""
    source: str = ""
    front: Mapping[str, Value] = field(default_factory=dict)
    rear: Mapping[str, Value] = field(default_factory=dict)
    seat: Seat | None = None

    def __post_init__(self) -> None:
        """Scalars must be finite and in their plausible range (:func:`mounttune.units.check_parameter`).

        A corner parameter given as an array is a batch of designs: it is not rejected for the
        values of single designs (a NaN, inf or singular value gives NaN for that design, an
        unstable one ``stable = False``), as for :meth:`QuarterCar.validated`.
        """
        for fname in FIELDS:
            value = getattr(self, fname)
            if np.ndim(value) == 0:
                check_parameter(fname, value)
            elif fname in BODY_PARAMETERS and fname not in ("m_wheel", "m_motor"):
                raise InputError(fname, value, "be a scalar (body and geometry are not batched)")
            elif not np.issubdtype(np.asarray(value).dtype, np.number) or np.iscomplexobj(value):
                raise InputError(fname, value, "be an array of real numbers (one per design)")
        for axle in AXLES:
            for fname, value in getattr(self, axle).items():
                label = f"{fname}_{axle}"
                if fname not in AXLE_FIELDS:
                    raise InputError(f"{axle} axle field", fname, "be one of " + ", ".join(AXLE_FIELDS))
                if np.ndim(value) == 0:
                    check_parameter(fname, value, label)
                elif not np.issubdtype(np.asarray(value).dtype, np.number) or np.iscomplexobj(value):
                    raise InputError(label, value, "be an array of real numbers (one per design)")
        if self.seat is not None and not isinstance(self.seat, Seat):
            raise InputError("seat", self.seat, "be a Seat or None")

    # ----- construction -------------------------------------------------------------------
    @classmethod
    def from_corner(cls, corner: CarSpec, body: Mapping[str, float] | None = None, **changes: Any) -> "VehicleSpec":
        """A car whose four corners are ``corner`` (a quarter-car :class:`CarSpec`).

        ``body`` gives sprung_mass, pitch_inertia, roll_inertia, lf, lr, track; by default the
        small-EV body of ``small_ev_body`` scaled to ``4 × corner.m_body``.
        """
        b: dict[str, Any] = dict(body) if body is not None else small_ev_body(4.0 * corner.m_body)
        spec = cls(
            m_wheel=corner.m_wheel, m_motor=corner.m_motor, k1=corner.k1, c1=corner.c1, k2=corner.k2,
            c2=corner.c2, k3=corner.k3, c3=corner.c3, **b,
        )
        return replace(spec, **changes) if changes else spec

    def with_(self, **changes: Any) -> "VehicleSpec":
        """A copy with fields replaced; ``<field>_front`` / ``<field>_rear`` (``AXLE_FIELDS``)
        set one axle. A shared corner field set here applies to both axles (it drops that
        field's per-axle values unless they are set in the same call)."""
        axles: dict[str, dict[str, Value]] = {a: dict(getattr(self, a)) for a in AXLES}
        plain: dict[str, Any] = {}
        for key, value in changes.items():
            base, _, axle = key.rpartition("_")
            if axle in AXLES and base in AXLE_FIELDS:
                continue
            if key not in {f.name for f in fields(self)}:
                raise InputError("vehicle field", key, "be one of " + ", ".join(FIELDS) + " or <field>_front, <field>_rear")
            plain[key] = value
            if key in AXLE_FIELDS:
                for a in AXLES:
                    axles[a].pop(key, None)
        for key, value in changes.items():
            base, _, axle = key.rpartition("_")
            if axle in AXLES and base in AXLE_FIELDS:
                axles[axle][base] = value
        # by identity: a value may be an array over designs, whose == is elementwise (not a bool)
        old = {a: getattr(self, a) for a in AXLES}
        if any(axles[a].keys() != old[a].keys() or any(v is not old[a][k] for k, v in axles[a].items()) for a in AXLES):
            plain.update(axles)
        return replace(self, **plain) if plain else self

    def corner_value(self, name: str, corner: str) -> Value:
        """Corner field ``name`` at ``corner`` (fl, fr, rl, rr): its axle's value, else the shared one."""
        axle = self.front if corner[0] == "f" else self.rear
        return axle[name] if name in axle else getattr(self, name)

    @property
    def axle_dependent(self) -> bool:
        """True when some corner field differs by axle (a per-axle value is set)."""
        return bool(self.front or self.rear)

    @property
    def wheelbase(self) -> float:
        """lf + lr (m)."""
        return self.lf + self.lr

    def batch_shape(self) -> tuple[int, ...]:
        """The broadcast shape of every parameter (the batch of designs; () for one)."""
        axle_shapes = [np.shape(v) for a in AXLES for v in getattr(self, a).values()]
        return np.broadcast_shapes(*(np.shape(getattr(self, f)) for f in FIELDS), *axle_shapes)

    # ----- the body as seen by the network ------------------------------------------------
    def body(self, motor: str) -> dict[str, Value]:
        """Mass (kg), inertias (kg·m²) and axle arms (m) of the sprung body for ``motor``.

        With the detached motor the four motors sit on the body at the corners: the sprung mass
        centre moves to ``x_c = 2·m_motor·(lf − lr)/(m + 4·m_motor)`` forward of the body's own
        and the inertias follow by the parallel-axis theorem. Otherwise the body is as specified.
        """
        check_choice("motor", motor, MOTOR_POSITIONS)
        m, iy, ix, lf, lr = self.sprung_mass, self.pitch_inertia, self.roll_inertia, self.lf, self.lr
        if motor != "detached":
            return {"mass": m, "pitch_inertia": iy, "roll_inertia": ix, "lf": lf, "lr": lr}
        mm = np.asarray(self.m_motor, dtype=float)
        total = m + 4.0 * mm
        xc = 2.0 * mm * (lf - lr) / total
        lf_c, lr_c = lf - xc, lr + xc
        iy_c = iy + m * xc**2 + 2.0 * mm * (lf_c**2 + lr_c**2)
        ix_c = ix + 4.0 * mm * (self.track / 2.0) ** 2
        return {"mass": total, "pitch_inertia": iy_c, "roll_inertia": ix_c, "lf": lf_c, "lr": lr_c}

    # ----- network ------------------------------------------------------------------------
    def network(self, motor: str) -> Network:
        """The mass–spring–damper network of the car with the motor at ``motor`` (7 or 11 DOF)."""
        b = self.body(motor)
        net = Network(inputs=ROAD_INPUTS)
        net.coordinate("z", b["mass"]).coordinate("theta", b["pitch_inertia"]).coordinate("phi", b["roll_inertia"])
        for c in CORNERS:
            m_wheel = self.corner_value("m_wheel", c)
            net.coordinate(f"w_{c}", np.add(m_wheel, self.m_motor) if motor == "integral" else m_wheel)
        if motor == "suspended":
            for c in CORNERS:
                net.coordinate(f"m_{c}", self.m_motor)
        for c in CORNERS:
            w, road, top = f"w_{c}", f"road_{c}", self._corner_point(c, b)
            net.spring(f"tyre_spring_{c}", w, road, self.corner_value("k1", c))
            net.damper(f"tyre_damper_{c}", w, road, self.corner_value("c1", c))
            net.spring(f"suspension_spring_{c}", w, top, self.corner_value("k2", c))
            net.damper(f"suspension_damper_{c}", w, top, self.corner_value("c2", c))
            if motor == "suspended":
                net.spring(f"mount_spring_{c}", w, f"m_{c}", self.corner_value("k3", c))
                net.damper(f"mount_damper_{c}", w, f"m_{c}", self.corner_value("c3", c))
        if self.seat is not None:  # the occupant on the cushion; its reaction acts on the body point
            net.coordinate("seat", self.seat.mass)
            net.spring("seat_spring", "seat", self._seat_point(b), self.seat.k)
            net.damper("seat_damper", "seat", self._seat_point(b), self.seat.c)
        return net

    def _seat_point(self, b: Mapping[str, Value]) -> dict[str, Any]:
        """The body point under the seat, ``z − x_c·θ + y·φ`` with x_c measured from the sprung mass
        centre of ``b`` (which the detached motor moves ``lf − b["lf"]`` forward)."""
        assert self.seat is not None
        return {"z": 1.0, "theta": -(self.seat.x - (self.lf - b["lf"])), "phi": self.seat.y}

    def _corner_point(self, corner: str, b: Mapping[str, Value]) -> dict[str, Any]:
        arm = -b["lf"] if corner[0] == "f" else b["lr"]
        side = self.track / 2.0 if corner[1] == "l" else -self.track / 2.0
        return {"z": 1.0, "theta": arm, "phi": side}

    def outputs(self, motor: str, net: Network | None = None) -> list[Output]:
        """Named outputs (SI units); per-corner names end in ``_fl``, ``_fr``, ``_rl``, ``_rr``.

        ``cg_accel`` (m/s²) is the vertical acceleration of the sprung mass centre; ``pitch``,
        ``roll`` (rad) are absolute angles; ``contact_force_<c>`` is the tyre spring force k1(x1 − x0) and
        ``contact_force_total_<c>`` the seed's Ft = k1(x1 − x0) + c1(ẋ1 − ẋ0) (N, on top of the static
        load), with the same meaning as in the quarter car (``mounttune.units``); ``suspension_travel_<c>`` is
        body corner minus wheel (m); ``motor_rattle_<c>`` motor minus wheel (m, suspended only).
        """
        net = net or self.network(motor)
        b = self.body(motor)
        outs = [
            Output("cg_accel", "m/s²", (Term({"z": 1.0}, 2),), "vertical acceleration of the sprung mass centre"),
            Output("pitch", "rad", (Term({"theta": 1.0}, 0),), "pitch angle, positive nose down (ISO 8855)"),
            Output("roll", "rad", (Term({"phi": 1.0}, 0),), "roll angle, positive left side up (ISO 8855)"),
            Output("pitch_accel", "rad/s²", (Term({"theta": 1.0}, 2),), "pitch angular acceleration"),
            Output("roll_accel", "rad/s²", (Term({"phi": 1.0}, 2),), "roll angular acceleration"),
        ]
        for c in CORNERS:
            top = self._corner_point(c, b)
            w = f"w_{c}"
            spring = net.link_force(f"tyre_spring_{c}").terms
            ft = spring + net.link_force(f"tyre_damper_{c}").terms
            travel = dict(top)
            travel[w] = -1.0
            outs += [
                Output(f"wheel_accel_{c}", "m/s²", (Term({w: 1.0}, 2),), f"wheel-centre vertical acceleration, {c}"),
                Output(f"body_accel_{c}", "m/s²", (Term(top, 2),), f"body vertical acceleration above wheel {c}"),
                Output(f"contact_force_{c}", "N", spring, describe(f"contact_force_{c}")),
                Output(f"contact_force_total_{c}", "N", ft, describe(f"contact_force_total_{c}")),
                Output(f"suspension_travel_{c}", "m", (Term(travel, 0),), f"suspension travel body − wheel, {c}"),
            ]
            if motor == "suspended":
                outs.append(
                    Output(f"motor_rattle_{c}", "m", (Term({f"m_{c}": 1.0, w: -1.0}, 0),), f"motor − wheel travel, {c}")
                )
        if self.seat is not None:
            cushion = {k: -v for k, v in self._seat_point(b).items()}
            cushion["seat"] = 1.0
            outs += [
                Output("seat_accel", "m/s²", (Term({"seat": 1.0}, 2),), describe("seat_accel")),
                Output("seat_travel", "m", (Term(cushion, 0),), describe("seat_travel")),
            ]
        return outs

    def state_space(self, motor: str) -> tuple[Network, list[Output], StateSpace]:
        """Network, outputs and road-velocity state space (see :meth:`Network.state_space`)."""
        net = self.network(motor)
        outs = self.outputs(motor, net)
        return net, outs, net.state_space(outs)

    # ----- statics and modes --------------------------------------------------------------
    def static_wheel_loads(self, motor: str) -> dict[str, Value]:
        """Static tyre load of each wheel (N), exact solution of K q = f_gravity on the network.

        Four supports under a rigid body are statically indeterminate; the linear network resolves
        it by the stiffnesses (with equal corners: the lever rule front/rear, equal left/right).
        """
        net = self.network(motor)
        mats = net.matrices()
        names = net.names
        heave = np.array([1.0 if (n in ("z", "seat") or n.startswith(("w_", "m_"))) else 0.0 for n in names])
        masses = np.stack([np.broadcast_to(np.asarray(net.coordinates[n], dtype=float), net.batch_shape()) for n in names], -1)
        f = -G * masses * heave
        q = batched_solve(mats["K"], f[..., None])[..., 0]  # NaN for a design with a singular K
        return {c: -np.asarray(self.corner_value("k1", c)) * q[..., names.index(f"w_{c}")] for c in CORNERS}

    def modes(self, motor: str) -> list["Mode"]:
        """Natural frequencies (Hz), damping ratios and labels of the modes of one design.

        The eigenvalues λ of A (upper half plane) give ``f_n = |λ|/2π`` and ``ζ = −Re λ/|λ|``. A mode is
        labelled by the group (body, wheel, motor) holding most of its kinetic energy ``|v_i|²·m_i``
        and, for wheels and motors, by the corner pattern its shape projects on most: heave
        (+ + + +), pitch (+ + − −), roll (+ − + −) or warp (+ − − +), in the order fl fr rl rr.
        A mode with Re λ >= 0 (it does not decay: the design is unstable) has ``(unstable)`` appended
        to its label and ζ <= 0. A design whose matrices are not finite has no modes (empty list).
        """
        net = self.network(motor).first_design()
        mats = net.matrices()
        names = net.names
        n = len(names)
        lam, vec = batched_eig(net.state_space([]).A)
        keep = np.imag(lam) >= 0
        lam, vec = lam[keep], vec[:, keep]
        mdiag = np.diag(mats["M"])
        patterns = {"heave": (1, 1, 1, 1), "pitch": (1, 1, -1, -1), "roll": (1, -1, 1, -1), "warp": (1, -1, -1, 1)}
        body_names = {"z": "body heave", "theta": "body pitch", "phi": "body roll"}
        out: list[Mode] = []
        for i in np.argsort(np.abs(lam)):
            v = vec[n:, i]  # velocity part of the eigenvector
            energy = mdiag * np.abs(v) ** 2
            groups = {"body": ("z", "theta", "phi"), "wheel": tuple(f"w_{c}" for c in CORNERS)}
            if motor == "suspended":
                groups["motor"] = tuple(f"m_{c}" for c in CORNERS)
            if self.seat is not None:
                groups["seat"] = ("seat",)
            share = {g: sum(energy[names.index(q)] for q in qs) / energy.sum() for g, qs in groups.items()}
            group = max(share, key=share.__getitem__)
            if group == "body":
                j = max(groups["body"], key=lambda q: energy[names.index(q)])
                label = body_names[j]
            elif group == "seat":
                label = "seat (occupant bounce)"
            else:
                shape = np.array([v[names.index(q)] for q in groups[group]])
                proj = {k: abs(np.vdot(np.array(p, float), shape)) for k, p in patterns.items()}
                label = f"{group} hop ({max(proj, key=proj.__getitem__)})" if group == "wheel" else f"motor ({max(proj, key=proj.__getitem__)})"
            wn = abs(lam[i])
            zeta = float(-np.real(lam[i]) / wn) if wn > 0 else math.nan
            if np.real(lam[i]) >= 0:
                label += " (unstable)"
            out.append(Mode(wn / (2 * math.pi), zeta, label, float(share[group])))
        return out


@dataclass(frozen=True)
class Mode:
    """One natural mode: frequency (Hz), damping ratio (–), label and its group's kinetic-energy share."""

    frequency_hz: float
    damping_ratio: float
    label: str
    share: float


# ----- presets ------------------------------------------------------------------------------
# A representative small electric car (the seed cites its ref. 11 for the body, which we do not
# have). Geometry: Nissan Leaf (ZE0, 2010), wheelbase 2.700 m, front track 1.540 m (manufacturer
# data). We split the wheelbase equally (lf = lr = 1.35 m) so that every corner carries the seed's
# 330 kg body share (Table I), which is the premise of the seed's quarter-car tables; the Leaf's
# real split is nearer 57/43. Inertias: pitch from the dynamic index DI = k_y²/(lf·lr) = 0.9 (cars
# lie near 1, Gillespie, Fundamentals of Vehicle Dynamics, SAE 1992, ch. 5), roll from
# k_x² = 0.55·(t/2)² (k_x ≈ 0.57 m, a typical sedan value). Both are our engineering choices.
SMALL_EV_GEOMETRY = dict(lf=1.35, lr=1.35, track=1.54)
PITCH_DYNAMIC_INDEX = 0.9
ROLL_INDEX = 0.55


def small_ev_body(sprung_mass: float) -> dict[str, float]:
    """Body values of the small-EV preset for a sprung mass (kg): inertias (kg·m²), geometry (m)."""
    g = SMALL_EV_GEOMETRY
    return {
        "sprung_mass": sprung_mass,
        "pitch_inertia": PITCH_DYNAMIC_INDEX * sprung_mass * g["lf"] * g["lr"],
        "roll_inertia": ROLL_INDEX * sprung_mass * (g["track"] / 2.0) ** 2,
        **g,
    }


def decoupled_body(sprung_mass: float, half_wheelbase: float = 1.35, track: float = 1.54) -> dict[str, float]:
    """A body that is dynamically four independent corner masses m/4 (for checks against the quarter car)."""
    return {
        "sprung_mass": sprung_mass,
        "pitch_inertia": sprung_mass * half_wheelbase**2,
        "roll_inertia": sprung_mass * (track / 2.0) ** 2,
        "lf": half_wheelbase,
        "lr": half_wheelbase,
        "track": track,
    }


PRESET_NOTES: dict[str, str] = {
    "small-ev": "small electric car: sprung mass 4 × corner body mass (1320 kg with the seed presets), "
    "wheelbase 2.70 m split 1.35/1.35, track 1.54 m (Nissan Leaf ZE0 geometry), pitch inertia "
    "0.9·m·lf·lr, roll inertia 0.55·m·(t/2)²; corners from the quarter-car preset (--car)",
    "decoupled": "as small-ev but pitch inertia m·lf·lr and roll inertia m·(t/2)²: each corner is its quarter car",
}


def vehicle_preset(name: str, car: str, motor: str, **changes: Any) -> VehicleSpec:
    """Vehicle preset ``name`` (small-ev | decoupled) with corners from quarter-car preset ``car``.

    Parameters
    ----------
    name : str
        ``"small-ev"`` or ``"decoupled"`` (see ``PRESET_NOTES``); the sprung mass is 4 × the
        corner's body mass.
    car : str
        Quarter-car preset of the four corners (:data:`mounttune.PRESETS`).
    motor : str
        Motor position the corner preset is taken for: ``"integral"``, ``"detached"`` or
        ``"suspended"`` (the seed presets' suspended motor is 20 kg, otherwise 30 kg).
    **changes : float or array (...)
        :class:`VehicleSpec` fields replaced (SI units); corner fields may be arrays over a batch.

    Returns
    -------
    VehicleSpec
        The vehicle, named ``"<name>/<car>"``, with ``source`` stating the preset's choices.

    Raises
    ------
    InputError
        If a name is unknown or a changed scalar is outside its plausible range.

    Examples
    --------
    >>> from mounttune import vehicle_preset
    >>> spec = vehicle_preset("small-ev", "seed-low", "suspended", k3=20000.0)
    >>> spec.name, spec.sprung_mass, spec.m_motor, spec.k3
    ('small-ev/seed-low', 1320.0, 20.0, 20000.0)
    >>> round(spec.pitch_inertia, 3), round(spec.roll_inertia, 3)  # kg·m²: 0.9·m·lf·lr, 0.55·m·(t/2)²
    (2165.13, 430.445)
    """
    check_choice("vehicle", name, tuple(PRESET_NOTES))
    check_choice("car", car, tuple(PRESETS))
    check_choice("motor", motor, MOTOR_POSITIONS)
    corner = PRESETS[car](motor)
    m = 4.0 * corner.m_body
    body = small_ev_body(m) if name == "small-ev" else decoupled_body(m)
    source = f"{PRESET_NOTES[name]}; corner: quarter-car preset {car}"
    return VehicleSpec.from_corner(corner, body, name=f"{name}/{car}", source=source, **changes)


def load_vehicle(path: str | Path, motor: str) -> VehicleSpec:
    """Read a vehicle file (TOML) and validate it.

    Layout: a ``[vehicle]`` table with optional ``preset`` (small-ev | decoupled), ``car``
    (a quarter-car preset for the corners, default seed-low) and any ``FIELDS`` (SI units)
    overriding the preset. Without ``preset`` every field must be given. An optional ``[seat]``
    table adds a ``Seat``: ``preset = "driver"`` (``SEAT_PRESETS``) and/or ``k``, ``c``,
    ``mass``, ``x``, ``y`` (SI units; without the preset k, c and mass must be given).

    Parameters
    ----------
    path : str or Path
        The TOML file. Fields are SI scalars (a vehicle file describes one design).
    motor : str
        Motor position the corner preset is taken for (``"integral"``, ``"detached"``,
        ``"suspended"``); used with ``preset`` only.

    Returns
    -------
    VehicleSpec
        The validated vehicle; ``source`` is the file's path unless the file or the preset sets it.

    Raises
    ------
    InputError
        If the file is missing or not TOML, has no ``[vehicle]`` table, names an unknown field, gives
        a non-number, or (without ``preset``) misses a field other than k3 and c3.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from mounttune import load_vehicle
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Path(tmp, "car.toml")
    ...     _ = path.write_text('[vehicle]\\npreset = "small-ev"\\nk2 = 20000\\n')
    ...     spec = load_vehicle(path, "integral")
    >>> spec.name, spec.k2, spec.k1
    ('small-ev/seed-low', 20000.0, 180000.0)
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise InputError("vehicle file", str(p), "exist") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError("vehicle file", str(p), f"be valid TOML ({exc})") from None
    table = data.get("vehicle")
    if not isinstance(table, dict):
        raise InputError("vehicle file", str(p), "have a [vehicle] table")
    for key in data:  # a misspelt table ([seet], [non-linear]) would silently drop what it sets
        if key not in VEHICLE_FILE_TABLES:
            raise InputError("table", f"[{key}]", "be one of " + ", ".join(f"[{t}]" for t in VEHICLE_FILE_TABLES)
                             + closest(key, VEHICLE_FILE_TABLES))
    table = dict(table)
    name = table.pop("preset", None)
    car = table.pop("car", "seed-low")
    unknown = set(table) - set(FIELDS) - {"name", "source"}
    if unknown:
        key = sorted(unknown)[0]
        raise InputError("vehicle field", key, "be one of " + ", ".join(FIELDS) + closest(key, [*FIELDS, "name", "source", "preset", "car"]))
    for k, v in table.items():
        if k in FIELDS and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise InputError(k, v, f"be a number ({FIELDS[k][0]})")
    values: dict[str, Any] = {k: float(v) if k in FIELDS else v for k, v in table.items()}
    if "seat" in data:
        values["seat"] = _seat_from_table(data["seat"], p)
    if name is not None:
        return vehicle_preset(str(name), str(car), motor, **values)
    missing = [f for f in FIELDS if f not in values and f not in ("k3", "c3")]
    if missing:
        raise InputError("vehicle file", str(p), "give every field or a preset; missing " + ", ".join(missing))
    values.setdefault("source", str(p))
    return VehicleSpec(**values)


def seat_from_table(table: Any, where: str = "seat", name: str = "") -> Seat:
    """The ``Seat`` of a ``[seat]`` table: ``preset`` (``SEAT_PRESETS``) and/or ``k``, ``c``,
    ``mass``, ``x``, ``y`` (SI units; without the preset k, c and mass must be given).

    The one parser of a seat table: a vehicle file's ``[seat]`` (``where = "seat"``) and a vehicle
    study's ``[car.seat]`` (``where = "car.seat"``) both use it; ``where`` prefixes every field in
    messages and ``name`` names a seat without a preset.

    Examples
    --------
    >>> seat_from_table({"preset": "driver", "mass": 90.0}).mass
    90.0
    >>> seat_from_table({"k": 4e4, "mass": 75.0}, where="car.seat")
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: car.seat must give k, c and mass or a seat preset (missing c), got {'k': 40000.0, 'mass': 75.0}
    """
    if not isinstance(table, dict):
        raise InputError(where, table, "be a table (preset, k, c, mass, x, y)")
    table = dict(table)
    preset = table.pop("preset", None)
    unknown = set(table) - {"k", "c", "mass", "x", "y"}
    if unknown:
        key = sorted(unknown)[0]
        raise InputError(f"{where} field", key, "be one of preset, k, c, mass, x, y" + closest(key, ["preset", "k", "c", "mass", "x", "y"]))
    for k, v in table.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(f"{where}.{k}", v, "be a number (SI units)")
    try:
        if preset is not None:
            check_choice(f"{where}.preset", preset, tuple(SEAT_PRESETS))
            base = SEAT_PRESETS[str(preset)]
            return replace(base, **{k: float(v) for k, v in table.items()}, name=base.name if not table else f"{preset} (modified)")
        missing = [f for f in ("k", "c", "mass") if f not in table]
        if missing:
            raise InputError(where, table, f"give k, c and mass or a seat preset (missing {', '.join(missing)})")
        return Seat(**{k: float(v) for k, v in table.items()}, name=name)
    except InputError as exc:  # Seat names its fields seat.<field>
        if where != "seat" and exc.field.startswith("seat."):
            raise InputError(where + exc.field[len("seat"):], exc.value, exc.rule) from None
        raise


def _seat_from_table(table: Any, path: Path) -> Seat:
    """The ``Seat`` of a vehicle file's ``[seat]`` table (see :func:`load_vehicle`)."""
    if not isinstance(table, dict):
        raise InputError("vehicle file", str(path), "have [seat] as a table")
    if "preset" not in table:
        missing = [f for f in ("k", "c", "mass") if f not in table]
        if missing:
            raise InputError("vehicle file", str(path), "give seat." + ", seat.".join(missing) + " or a seat preset")
    return seat_from_table(table, "seat", str(path))
