"""Quarter-car models of the three in-wheel-motor structures of the seed paper, and its presets.

One physical description (:class:`CarSpec`: wheel, motor and body masses, tyre, suspension and mount)
gives the three structures compared by the seed paper (Yu et al., "Evaluation of Influence of
Motorized Wheels on Contact Force and Comfort for Electric Vehicle", ``shared/seed``):

``integral``   motor rigid on the wheel, 2 DOF: m1 = wheel + motor, m2 = body (seed Fig. 2);
``detached``   motor on the body, 2 DOF: m1 = wheel, m2 = body + motor (Fig. 3);
``suspended``  motor on the hub through k3/c3, 3 DOF: m1 = wheel, m2 = body, m3 = motor (Fig. 12).

:class:`QuarterCar` holds the seed's own parameter names (m1, m2, m3, k1, c1, k2, c2, k3, c3; SI
units) and builds the :class:`~mounttune.models.network.Network`. Any parameter may be an array over a
batch of designs.

Coordinates: x1 wheel, x2 body, x3 motor (absolute, m, positive up); x0 the road. Outputs follow the
seed's definitions: ``Ft = k1(x1 − x0) + c1(ẋ1 − ẋ0)`` (contact-force fluctuation),
``Fn = k2(x1 − x2) + c2(ẋ1 − ẋ2)`` (the suspension's force on the body) and
``Fd = k3(x1 − x3) + c3(ẋ1 − ẋ3)`` (the mount's force on the motor).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING, Any, Callable, Collection, Union

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, check_choice
from ..units import PARAMETERS, QUANTITIES, check_parameter
from .network import Network, Output, Term

if TYPE_CHECKING:
    from .mounts import Mount

__all__ = ["CarSpec", "G", "MOTOR_POSITIONS", "preset", "PRESET_NOTES", "PRESETS", "QuarterCar", "Value"]

MOTOR_POSITIONS: tuple[str, ...] = ("integral", "detached", "suspended")
Value = Union[float, NDArray[np.float64]]
G = 9.80665  # standard gravity, m/s² (ISO 80000-3)

_DESCRIPTIONS = {name: q.description for name, q in QUANTITIES.items()}


@dataclass(frozen=True)
class QuarterCar:
    """A quarter car in the seed's notation. SI units: kg, N/m, N·s/m.

    For the 2-DOF structures ``m3``, ``k3`` and ``c3`` are carried but unused (the motor's mass is
    already inside m1 or m2).

    ``mount`` (suspended motor only) is the mount's layout, a ``mounttune.models.mounts.Mount``;
    None is today's Kelvin–Voigt k3/c3 mount, built exactly as before. In every layout k3 and c3
    remain the mount's design parameters (see ``mounttune.models.mounts`` for what they mean).
    ``repr`` shows the mount only when one is set, so existing fingerprints are unchanged.

    Construction does not check values; :meth:`validated` does.

    Attributes
    ----------
    motor : str
        Motor position: ``"integral"``, ``"detached"`` or ``"suspended"`` (:data:`MOTOR_POSITIONS`).
    m1, m2, m3 : float or array (...)
        Wheel (unsprung), body (sprung) and motor mass (kg); m3 used by the suspended motor only.
    k1, c1 : float or array (...)
        Tyre stiffness (N/m) and damping (N·s/m).
    k2, c2 : float or array (...)
        Suspension stiffness (N/m) and damping (N·s/m).
    k3, c3 : float or array (...)
        Motor mount stiffness (N/m) and damping (N·s/m), suspended motor only; default 0.
    mount : Mount or None
        The mount's layout (suspended motor only); None for the Kelvin–Voigt k3/c3 mount.
    b3 : float, array (...) or None
        Inertance (kg) of the mount's inerter (inerter layouts only); None (default) uses the
        mount's own b3. An array makes b3 a design variable of the batch, like k3 and c3.

    Every numeric parameter may be an array over a batch of designs; the batch shape is their
    broadcast shape (...), and every metric returns arrays of that shape.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import QuarterCar
    >>> car = QuarterCar("integral", m1=60.0, m2=330.0, k1=180000.0, c1=50.0, k2=16000.0, c2=1496.0)
    >>> car.output_names()[:3], round(float(car.static_load), 4)  # static load (m1 + m2)·g in N
    (['contact_force', 'contact_force_total', 'body_accel'], 3824.5935)
    >>> np.shape(car.with_(k2=np.array([12000.0, 16000.0, 20000.0])).k2)  # a batch of 3 designs
    (3,)
    """

    motor: str
    m1: Value
    m2: Value
    k1: Value
    c1: Value
    k2: Value
    c2: Value
    m3: Value = 0.0
    k3: Value = 0.0
    c3: Value = 0.0
    # a Mount or None; annotated Any so that QuarterCar(motor, **{seed name: float}) type-checks
    mount: Any = field(default=None, repr=False)
    # the inerter's inertance (kg) of an inerter mount; None: the mount's own b3
    b3: Any = field(default=None, repr=False)

    def __repr__(self) -> str:
        shown = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in fields(self) if f.repr)
        extra = (f", mount={self.mount!r}" if self.mount is not None else "") + (f", b3={self.b3!r}" if self.b3 is not None else "")
        return f"QuarterCar({shown}{extra})"

    @property
    def has_inerter(self) -> bool:
        """True for a suspended motor on a mount layout with an inerter (b3 is then a parameter)."""
        return self.motor == "suspended" and self.mount is not None and self.mount.has_inerter

    @property
    def inertance(self) -> Value:
        """The mount inerter's b3 in use (kg): the car's ``b3`` if set, else the mount's own; 0 without an inerter."""
        if not self.has_inerter:
            return 0.0
        return self.mount.inertance(self.b3)

    def kelvin_voigt(self) -> "QuarterCar":
        """The same car with its mount layout replaced by the plain k3/c3 (Kelvin–Voigt) mount.

        For models whose own force element takes the mount's place (the LQ limit's actuator, the
        semi-active damper), so that no layout-internal state is left behind.
        """
        return replace(self, mount=None, b3=None)

    def validated(self) -> "QuarterCar":
        """Check every scalar parameter at the edge; raise :class:`InputError` naming the first bad one.

        A scalar must be finite and inside its plausible range (``mounttune.units.PARAMETERS``,
        ``mounttune.units.check_parameter``). An array is a batch of designs and is not
        rejected for the values of single designs: a design with a negative stiffness or damping
        gives ``inf`` (unstable), one with a NaN, inf or singular value (k3 = 0, m = 0) gives NaN,
        and the other designs of the batch are unaffected.
        """
        check_choice("motor", self.motor, MOTOR_POSITIONS)
        for name in self.parameter_names():
            value = getattr(self, name)
            if value is None:  # b3 unset: the mount's own, which the mount checks
                continue
            if np.ndim(value) == 0:
                check_parameter(name, value)
            elif not np.issubdtype(np.asarray(value).dtype, np.number) or np.iscomplexobj(value):
                raise InputError(name, value, "be an array of real numbers (one per design)")
        if self.mount is not None:
            self.mount.validated()
        if self.b3 is not None and not self.has_inerter:
            raise InputError("b3", self.b3, "be given only for a suspended motor on an inerter mount layout (inerter-parallel, inerter-series)")
        if self.has_inerter:
            self.mount.check_inertance(self.inertance)
        return self

    def parameter_names(self) -> tuple[str, ...]:
        """The seed names of the parameters this structure uses (b3 only with an inerter mount)."""
        base = ("m1", "m2", "k1", "c1", "k2", "c2")
        if self.motor != "suspended":
            return base
        return base + ("m3", "k3", "c3") + (("b3",) if self.has_inerter else ())

    def params(self) -> dict[str, Value]:
        """Every model parameter by its seed name (SI units); ``b3`` only when it is set."""
        return {k: getattr(self, k) for k in PARAMETERS if not (k == "b3" and self.b3 is None)}

    def mount_table(self) -> dict[str, Any] | None:
        """The mount as a table (``Mount.table``) with the b3 in use (:attr:`inertance`); None without a mount."""
        if self.mount is None:
            return None
        table = self.mount.table()
        if self.has_inerter and np.ndim(self.inertance) == 0:
            table["b3"] = float(self.inertance)
        return table

    def value_of(self, name: str) -> Value:
        """The value in use of parameter ``name`` (seed name; ``b3`` resolved as :attr:`inertance`)."""
        return self.inertance if name == "b3" else getattr(self, name)

    def with_(self, **changes: Any) -> "QuarterCar":
        """A copy with parameters replaced by seed name (scalars or arrays over designs)."""
        return replace(self, **changes)

    @property
    def static_load(self) -> Value:
        """Static wheel load (m1 + m2 + m3)·g for the suspended motor, (m1 + m2)·g otherwise (N)."""
        total = np.add(self.m1, self.m2)
        if self.motor == "suspended":
            total = total + self.m3
        return total * G

    def network(self) -> Network:
        """The car as a :class:`~mounttune.Network` (coordinates x1, x2 and x3 for a suspended motor; its links by name)."""
        net = Network()
        net.coordinate("x1", self.m1).coordinate("x2", self.m2)
        net.spring("tyre_spring", "x1", "road", self.k1)
        net.damper("tyre_damper", "x1", "road", self.c1)
        net.spring("suspension_spring", "x1", "x2", self.k2)
        net.damper("suspension_damper", "x1", "x2", self.c2)
        if self.motor == "suspended":
            net.coordinate("x3", self.m3)
            if self.mount is None:
                net.spring("mount_spring", "x1", "x3", self.k3)
                net.damper("mount_damper", "x1", "x3", self.c3)
            else:
                self.mount.add_to(net, "x1", "x3", self.k3, self.c3, self.b3)
        return net

    def mount_force_terms(self, net: Network) -> tuple[Term, ...]:
        """Terms of the mount's force on the motor in ``net`` (suspended motor), for any layout."""
        if self.mount is None:
            return net.link_force("mount_spring").terms + net.link_force("mount_damper").terms
        return self.mount.force_terms(net)

    def with_mount(self, mount: "Mount") -> "QuarterCar":
        """The car with ``mount``, and k3, c3 set to the values that reproduce it as written."""
        return replace(self, mount=mount.validated()).with_(**mount.nominal())

    def outputs(self, net: Network | None = None, names: Collection[str] | None = None) -> list[Output]:
        """The quarter car's named outputs (descriptions from ``mounttune.units.QUANTITIES``),
        in the order of :meth:`output_names`; with ``names``, only those (unknown names are skipped)."""
        net = net or self.network()
        d = _DESCRIPTIONS
        motor_point = {"integral": "x1", "detached": "x2", "suspended": "x3"}[self.motor]

        def force(*links: str) -> tuple[Term, ...]:
            return tuple(t for name in links for t in net.link_force(name).terms)

        terms: dict[str, Callable[[], tuple[Term, ...]]] = {
            "contact_force": lambda: force("tyre_spring"),
            "contact_force_total": lambda: force("tyre_spring", "tyre_damper"),
            "body_accel": lambda: (Term({"x2": 1.0}, 2),),
            "body_force": lambda: force("suspension_spring", "suspension_damper"),
            "suspension_travel": lambda: (Term({"x2": 1.0, "x1": -1.0}, 0),),
            "motor_rattle": lambda: (Term({"x3": 1.0, "x1": -1.0}, 0),),
            "mount_force": lambda: self.mount_force_terms(net),
            "wheel_accel": lambda: (Term({"x1": 1.0}, 2),),
            "motor_accel": lambda: (Term({motor_point: 1.0}, 2),),
            "tyre_deflection": lambda: (Term({"x1": 1.0, "road": -1.0}, 0),),
        }
        return [
            Output(name, _UNITS[name], terms[name](), d[name])
            for name in self.output_names()
            if names is None or name in names
        ]

    def output_names(self) -> list[str]:
        """Names of the structure's outputs (:meth:`outputs`), without forming them."""
        return list(_SUSPENDED_OUTPUTS if self.motor == "suspended" else _RIGID_OUTPUTS)


_RIGID_OUTPUTS = ("contact_force", "contact_force_total", "body_accel", "body_force", "suspension_travel",
                  "wheel_accel", "motor_accel", "tyre_deflection")
_SUSPENDED_OUTPUTS = _RIGID_OUTPUTS[:5] + ("motor_rattle", "mount_force") + _RIGID_OUTPUTS[5:]
_UNITS = {"contact_force": "N", "contact_force_total": "N", "body_accel": "m/s²", "body_force": "N", "suspension_travel": "m",
          "motor_rattle": "m", "mount_force": "N", "wheel_accel": "m/s²", "motor_accel": "m/s²", "tyre_deflection": "m"}


@dataclass(frozen=True)
class CarSpec:
    """Physical description of one corner: the same masses whatever the motor position. SI units.

    ``m_wheel`` is the unsprung mass without the motor (wheel, hub, brake, upright share).

    Attributes
    ----------
    m_wheel : float
        Unsprung mass of the corner without the motor (kg).
    m_motor : float
        Mass of the motor (kg).
    m_body : float
        Body (sprung) mass of the corner without the motor (kg).
    k1, c1 : float
        Tyre stiffness (N/m) and damping (N·s/m).
    k2, c2 : float
        Suspension stiffness (N/m) and damping (N·s/m).
    k3, c3 : float
        Motor mount stiffness (N/m, default 32000) and damping (N·s/m, default 1000), used when the
        motor is suspended.

    :meth:`quarter` maps it to the seed's m1, m2, m3 for a motor position: integral m1 = wheel +
    motor, detached m2 = body + motor, suspended m3 = motor.

    Examples
    --------
    >>> from mounttune import CarSpec
    >>> corner = CarSpec(m_wheel=30.0, m_motor=30.0, m_body=330.0, k1=180000.0, c1=50.0, k2=16000.0, c2=1496.0)
    >>> corner.quarter("integral").m1, corner.quarter("detached").m2, corner.quarter("suspended").m3
    (60.0, 360.0, 30.0)
    """

    m_wheel: float
    m_motor: float
    m_body: float
    k1: float
    c1: float
    k2: float
    c2: float
    k3: float = 32000.0
    c3: float = 1000.0

    def quarter(self, motor: str, **overrides: Value) -> QuarterCar:
        """The quarter car of this corner with the motor at ``motor``; ``overrides`` by seed name."""
        check_choice("motor", motor, MOTOR_POSITIONS)
        if motor == "integral":
            m1, m2, m3 = self.m_wheel + self.m_motor, self.m_body, 0.0
        elif motor == "detached":
            m1, m2, m3 = self.m_wheel, self.m_body + self.m_motor, 0.0
        else:
            m1, m2, m3 = self.m_wheel, self.m_body, self.m_motor
        car = QuarterCar(motor, m1, m2, self.k1, self.c1, self.k2, self.c2, m3, self.k3, self.c3)
        unknown = set(overrides) - set(PARAMETERS)
        if unknown:
            name = sorted(unknown)[0]
            raise InputError("parameter", name, "be one of " + ", ".join(PARAMETERS))
        return car.with_(**overrides)


# ----- presets -------------------------------------------------------------------------------
# Seed Table I: detached m1 = 30, m2 = 360; integrated m1 = 60, m2 = 330; c1 = 50, c2 = 1496.
# Both columns are one corner with wheel 30 kg, motor 30 kg, body 330 kg. Table II (high
# stiffness): k1 = 360000, k2 = 32000. Table III (low): k1 = 180000, k2 = 16000.
# §IV (suspended motor): m3 = 20 kg, k3 = 32000 N/m, c3 = 1000 N·s/m, "other parameters are shown
# in Table I and Tab. III", and "m1 does not include the motor mass". The paper does not say m2.
# Our reading: m1 = 30 kg (the wheel, Table I's detached m1) and m2 = 330 kg (the body without the
# motor, Table I's integrated m2), with m3 = 20 kg as §IV states, although Table I's motor is 30 kg.
# The "consistent-*" presets keep wheel 30 kg, motor 30 kg and body 330 kg in all three positions,
# for like-for-like comparisons.
_TABLE_I = dict(m_wheel=30.0, m_motor=30.0, m_body=330.0, c1=50.0, c2=1496.0)
_TABLE_II = dict(k1=360000.0, k2=32000.0)
_TABLE_III = dict(k1=180000.0, k2=16000.0)
_SECTION_IV = dict(m_motor=20.0, k3=32000.0, c3=1000.0)

PRESET_NOTES: dict[str, str] = {
    "seed-high": "seed Table I masses and damping with Table II stiffness; suspended motor per §IV "
    "(m3 = 20 kg, k3 = 32000 N/m, c3 = 1000 N·s/m, m1 = 30 kg wheel, m2 = 330 kg body: our reading)",
    "seed-low": "seed Table I masses and damping with Table III stiffness; suspended motor per §IV "
    "(m3 = 20 kg, k3 = 32000 N/m, c3 = 1000 N·s/m, m1 = 30 kg wheel, m2 = 330 kg body: our reading)",
    "consistent-high": "wheel 30 kg, motor 30 kg, body 330 kg in every position; Table II stiffness",
    "consistent-low": "wheel 30 kg, motor 30 kg, body 330 kg in every position; Table III stiffness",
}


def _seed(stiffness: dict[str, float]) -> Callable[[str], CarSpec]:
    def spec(motor: str) -> CarSpec:
        base = CarSpec(**_TABLE_I, **stiffness, k3=_SECTION_IV["k3"], c3=_SECTION_IV["c3"])
        return replace(base, m_motor=_SECTION_IV["m_motor"]) if motor == "suspended" else base

    return spec


def _consistent(stiffness: dict[str, float]) -> Callable[[str], CarSpec]:
    return lambda motor: CarSpec(**_TABLE_I, **stiffness, k3=_SECTION_IV["k3"], c3=_SECTION_IV["c3"])


PRESETS: dict[str, Callable[[str], CarSpec]] = {
    "seed-high": _seed(_TABLE_II),
    "seed-low": _seed(_TABLE_III),
    "consistent-high": _consistent(_TABLE_II),
    "consistent-low": _consistent(_TABLE_III),
}


def preset(name: str, motor: str, **overrides: Value) -> QuarterCar:
    """The quarter car of preset ``name`` (see ``PRESET_NOTES``) with the motor at ``motor``.

    Parameters
    ----------
    name : str
        Preset: ``"seed-high"``, ``"seed-low"``, ``"consistent-high"`` or ``"consistent-low"``
        (:data:`PRESETS`).
    motor : str
        Motor position: ``"integral"``, ``"detached"`` or ``"suspended"``.
    **overrides : float or array (...)
        Parameters replaced by seed name (m1, m2, m3, k1, c1, k2, c2, k3, c3; SI units); an array
        makes the car a batch of designs.

    Returns
    -------
    QuarterCar
        The car, SI units. The override values are not range-checked here
        (:meth:`QuarterCar.validated` does that for scalars).

    Raises
    ------
    InputError
        If ``name``, ``motor`` or an override name is unknown.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import preset
    >>> car = preset("seed-low", "suspended")
    >>> car.m1, car.m2, car.m3, car.k3, car.c3
    (30.0, 330.0, 20.0, 32000.0, 1000.0)
    >>> preset("seed-low", "suspended", k3=np.array([20000.0, 32000.0])).k3.shape
    (2,)
    """
    check_choice("car", name, tuple(PRESETS))
    check_choice("motor", motor, MOTOR_POSITIONS)
    return PRESETS[name](motor).quarter(motor, **overrides)
