"""Motor mounts as small networks between the hub (x1) and the motor (x3) of the suspended motor.

A mount is a layout plus its coefficients; :meth:`Mount.add_to` adds its springs, dampers,
inerters and massless internal nodes to a :class:`~mounttune.models.network.Network`, so every
exact metric (transfer polynomials and Åström's recursion, numeric and casadi), the state space
and the time simulation work on it unchanged. SI units: N/m, N·s/m, kg (inertance).

Layouts (``K*(s)``: force on the motor over hub-minus-motor displacement, Laplace variable s):

``kelvin-voigt``         :class:`KelvinVoigt` — ``K* = k3 + c3 s`` (today's mount; the default).
``generalised-maxwell``  :class:`GeneralisedMaxwell` — ``K* = k0 + c0 s + Σ k_i c_i s/(k_i + c_i s)``:
                         a spring k0 and a dashpot c0 in parallel with N spring–damper pairs in
                         series (Maxwell elements; ``c0 = 0`` gives the classical generalised Maxwell
                         or Wiechert model). Each pair's middle is a massless node: a first-order state.
``inerter-parallel``     :class:`InerterParallel` — ``K* = k3 + c3 s + b3 s²``.
``inerter-series``       :class:`InerterSeries` — ``K* = k3 + c3 b3 s²/(c3 + b3 s)``: the damper in
                         series with the inerter (their joint is a node of zero mass that the
                         inerter gives inertance, so it is a second-order coordinate).

The car's ``k3`` and ``c3`` stay the mount's design parameters in every layout, so studies,
batches and the IPOPT path vary them as before:

* Kelvin–Voigt and the inerter layouts: k3 and c3 are the spring and the damper of the layout.
* Generalised Maxwell: the mount's coefficients are a *reference shape*; in a car, every stiffness
  (k0, k_i) is multiplied by ``k3 / k0`` and every damping (c0, c_i) by ``c3 / (c0 + Σ c_i)``. So
  k3 is the mount's static stiffness K*(0) and c3 its low-frequency damping
  ``lim_{ω→0} K''(ω)/ω``, and a fitted mount is reproduced exactly with ``k3 = k0`` and
  ``c3 = c0 + Σ c_i`` (:meth:`GeneralisedMaxwell.nominal`). The mount sag m3·g/k3 stays exact.
* Inerter layouts: the inertance b3 (kg) written in the mount is the default; the car's ``b3``
  (scalar, array over designs, casadi expression) replaces it when set, so b3 is a design
  variable like k3 and c3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Mapping, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, check_nonnegative, check_positive
from ..units import check_parameter
from .network import Network, Term

if TYPE_CHECKING:
    from pathlib import Path

__all__ = [
    "GeneralisedMaxwell",
    "InerterParallel",
    "InerterSeries",
    "KelvinVoigt",
    "LAYOUTS",
    "load_mount",
    "Mount",
    "mount_from_table",
    "mount_to_toml",
]

Value = Union[float, NDArray[np.float64]]


def _rel(a: str, b: str) -> dict[str, float]:
    return {a: 1.0, b: -1.0}


@dataclass(frozen=True)
class Mount:
    """Base of the mount layouts (see the module docstring)."""

    layout: ClassVar[str] = ""

    def validated(self) -> "Mount":
        """Check the coefficients; raise :class:`InputError` naming the first bad one."""
        return self

    #: whether the layout has an inerter, whose inertance b3 (kg) is then a car parameter
    has_inerter: ClassVar[bool] = False

    def add_to(self, net: Network, hub: str, motor: str, k3: Any, c3: Any, b3: Any = None) -> tuple[Term, ...]:
        """Add the mount between coordinates ``hub`` and ``motor``; return the terms of its force.

        The force is the one the mount exerts on the motor, positive upwards (the seed's
        ``Fd = k3(x1 − x3) + c3(ẋ1 − ẋ3)`` for Kelvin–Voigt). ``k3``, ``c3`` and (inerter layouts)
        ``b3`` may be arrays over designs or casadi expressions; ``b3 = None`` is the mount's own.
        """
        self._build(net, hub, motor, k3, c3, b3)
        return self.force_terms(net)

    def force_terms(self, net: Network) -> tuple[Term, ...]:
        """Terms of the mount's force on the motor, from the links :meth:`add_to` put in ``net``."""
        return tuple(t for name in self.force_links() for t in net.link_force(name).terms)

    def force_links(self) -> tuple[str, ...]:
        """Names of the links whose forces on the motor add up to the mount force."""
        raise NotImplementedError

    def _build(self, net: Network, hub: str, motor: str, k3: Any, c3: Any, b3: Any) -> None:
        raise NotImplementedError

    def stiffness(self, freqs_hz: ArrayLike, k3: Any, c3: Any, b3: Any = None) -> NDArray[np.complex128]:
        """Dynamic stiffness ``K*(j2πf) = K' + iK''`` (N/m) of the mount in a car with k3, c3 (, b3).

        Shape: broadcast of ``freqs_hz`` with k3, c3 and b3 (put the frequency axis last).
        ``b3 = None`` (inerter layouts) is the mount's own inertance; other layouts ignore it.
        """
        raise NotImplementedError

    def check_inertance(self, b3: Any, field: str = "b3") -> None:
        """Raise :class:`InputError` if a *scalar* inertance ``b3`` (kg) is not allowed by the layout.

        The range itself is :data:`mounttune.units.PARAMETERS` ``["b3"]``'s; this adds the
        layout's own rule (the series layout needs b3 > 0). Arrays (batches) are not checked: a
        bad design gives NaN or inf for itself only.
        """

    def nominal(self) -> dict[str, float]:
        """The car's k3 and c3 that reproduce this mount as written (empty: any k3, c3)."""
        return {}

    def table(self) -> dict[str, Any]:
        """The mount as a TOML-ready table (``layout`` plus coefficients, SI units)."""
        return {"layout": self.layout}


@dataclass(frozen=True)
class KelvinVoigt(Mount):
    """Spring k3 and damper c3 in parallel (the car's own k3, c3): ``K* = k3 + c3 s``."""

    layout: ClassVar[str] = "kelvin-voigt"

    def force_links(self) -> tuple[str, ...]:
        return ("mount_spring", "mount_damper")

    def _build(self, net: Network, hub: str, motor: str, k3: Any, c3: Any, b3: Any) -> None:
        net.spring("mount_spring", hub, motor, k3)
        net.damper("mount_damper", hub, motor, c3)

    def stiffness(self, freqs_hz: ArrayLike, k3: Any, c3: Any, b3: Any = None) -> NDArray[np.complex128]:
        s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        return np.asarray(k3 + c3 * s, dtype=complex)


@dataclass(frozen=True)
class GeneralisedMaxwell(Mount):
    """``K*(s) = k0 + c0 s + Σ k_i c_i s/(k_i + c_i s)`` as a reference shape (see module docstring).

    Parameters
    ----------
    k0 : float
        Parallel (static) stiffness, N/m, > 0 (the motor needs static support).
    elements : sequence of (k_i, c_i)
        Maxwell elements: stiffness N/m > 0 and damping N·s/m > 0; relaxation rate k_i/c_i (rad/s).
    c0 : float
        Parallel dashpot, N·s/m, >= 0 (0 for the classical model).
    """

    k0: float
    elements: tuple[tuple[float, float], ...] = ()
    c0: float = 0.0
    layout: ClassVar[str] = "generalised-maxwell"

    def __post_init__(self) -> None:
        object.__setattr__(self, "elements", tuple((float(k), float(c)) for k, c in self.elements))

    def validated(self) -> "GeneralisedMaxwell":
        check_positive("mount.k0", self.k0, "N/m")
        check_nonnegative("mount.c0", self.c0, "N·s/m")
        for i, (k, c) in enumerate(self.elements):
            check_positive(f"mount.elements[{i}].k", k, "N/m")
            check_positive(f"mount.elements[{i}].c", c, "N·s/m")
        if self.low_frequency_damping <= 0:
            raise InputError("mount", "c0 = 0 and no elements", "have damping (c0 > 0 or at least one element)")
        return self

    @property
    def low_frequency_damping(self) -> float:
        """``c0 + Σ c_i = lim_{ω→0} K''(ω)/ω`` (N·s/m)."""
        return float(self.c0 + sum(c for _, c in self.elements))

    def nominal(self) -> dict[str, float]:
        return {"k3": float(self.k0), "c3": self.low_frequency_damping}

    def scaled(self, k3: Any, c3: Any) -> tuple[Any, Any, list[tuple[Any, Any]]]:
        """``(k0', c0', [(k_i', c_i')])`` in a car with k3, c3 (stiffness × k3/k0, damping × c3/(c0+Σc))."""
        sk = k3 / self.k0
        sc = c3 / self.low_frequency_damping
        return sk * self.k0, sc * self.c0, [(sk * k, sc * c) for k, c in self.elements]

    def force_links(self) -> tuple[str, ...]:
        # each element's force on the motor is its damper's (the node between is massless)
        parallel = ("mount_spring", "mount_damper") if self.c0 > 0 else ("mount_spring",)
        return parallel + tuple(f"mount_damper{i}" for i in range(1, len(self.elements) + 1))

    def _build(self, net: Network, hub: str, motor: str, k3: Any, c3: Any, b3: Any) -> None:
        k0, c0, elements = self.scaled(k3, c3)
        net.spring("mount_spring", hub, motor, k0)
        if self.c0 > 0:
            net.damper("mount_damper", hub, motor, c0)
        for i, (k, c) in enumerate(elements, start=1):
            node = f"mount_node{i}"
            net.coordinate(node, 0.0)  # massless: its position is a first-order state
            net.spring(f"mount_spring{i}", hub, node, k)
            net.damper(f"mount_damper{i}", node, motor, c)

    def stiffness(self, freqs_hz: ArrayLike, k3: Any, c3: Any, b3: Any = None) -> NDArray[np.complex128]:
        s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        k0, c0, elements = self.scaled(k3, c3)
        out = k0 + c0 * s
        for k, c in elements:
            out = out + k * c * s / (k + c * s)
        return np.asarray(out, dtype=complex)

    def table(self) -> dict[str, Any]:
        return {
            "layout": self.layout,
            "k0": float(self.k0),
            "c0": float(self.c0),
            "elements": [{"k": k, "c": c} for k, c in self.elements],
        }


@dataclass(frozen=True)
class _InerterMount(Mount):
    """What the two inerter layouts share: the inertance ``b3`` (kg, the mount's own) that a car's
    ``b3`` replaces when set, and the table that records it."""

    b3: float = 0.0
    has_inerter: ClassVar[bool] = True

    def inertance(self, b3: Any = None) -> Any:
        """The inertance in use (kg): the car's ``b3`` (scalar or per design) if given, else the mount's."""
        return self.b3 if b3 is None else b3

    def table(self) -> dict[str, Any]:
        return {"layout": self.layout, "b3": float(self.b3)}


@dataclass(frozen=True)
class InerterParallel(_InerterMount):
    """Spring k3, damper c3 and inerter b3 (kg) in parallel: ``K* = k3 + c3 s + b3 s²``.

    ``b3`` here is the mount's own inertance; a car's ``b3`` (:class:`~mounttune.models.quarter.QuarterCar`,
    a scalar or an array over designs, a design variable of studies) replaces it when set.
    b3 = 0 is allowed (the mount is then Kelvin–Voigt).
    """

    b3: float = 0.0
    layout: ClassVar[str] = "inerter-parallel"

    def validated(self) -> "InerterParallel":
        check_nonnegative("mount.b3", self.b3, "kg")
        check_parameter("b3", self.b3, "mount.b3")  # the plausible range of units.PARAMETERS
        return self

    def force_links(self) -> tuple[str, ...]:
        return ("mount_spring", "mount_damper", "mount_inerter")

    def _build(self, net: Network, hub: str, motor: str, k3: Any, c3: Any, b3: Any) -> None:
        net.spring("mount_spring", hub, motor, k3)
        net.damper("mount_damper", hub, motor, c3)
        net.inerter("mount_inerter", hub, motor, self.inertance(b3))

    def stiffness(self, freqs_hz: ArrayLike, k3: Any, c3: Any, b3: Any = None) -> NDArray[np.complex128]:
        s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        b = self.inertance(b3)
        return np.asarray(k3 + c3 * s + b * s**2, dtype=complex)

@dataclass(frozen=True)
class InerterSeries(_InerterMount):
    """Spring k3 in parallel with damper c3 in series with inerter b3 (kg): ``K* = k3 + c3 b3 s²/(c3 + b3 s)``.

    ``b3`` must be > 0 (an inerter of zero inertance transmits nothing, and the damper–inerter
    joint would have no inertia). A car's ``b3`` replaces the mount's own when set, as for
    :class:`InerterParallel`; a design of a batch with b3 = 0 gives NaN for itself only.
    """

    b3: float = 1.0
    layout: ClassVar[str] = "inerter-series"

    def validated(self) -> "InerterSeries":
        check_positive("mount.b3", self.b3, "kg")
        check_parameter("b3", self.b3, "mount.b3")  # the plausible range of units.PARAMETERS
        return self

    def check_inertance(self, b3: Any, field: str = "b3") -> None:
        if np.ndim(b3) == 0 and not float(b3) > 0:
            raise InputError(field, b3, "be > 0 kg for the inerter-series mount (a zero inertance leaves the damper–inerter joint without inertia)")

    def force_links(self) -> tuple[str, ...]:
        # on the joint of zero mass the damper's force equals the inerter's: use the first-order one
        return ("mount_spring", "mount_damper")

    def _build(self, net: Network, hub: str, motor: str, k3: Any, c3: Any, b3: Any) -> None:
        net.coordinate("mount_node", 0.0)  # zero mass, but the inerter gives it inertance
        net.spring("mount_spring", hub, motor, k3)
        net.damper("mount_damper", hub, "mount_node", c3)
        net.inerter("mount_inerter", "mount_node", motor, self.inertance(b3))

    def stiffness(self, freqs_hz: ArrayLike, k3: Any, c3: Any, b3: Any = None) -> NDArray[np.complex128]:
        s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        b = self.inertance(b3)
        return np.asarray(k3 + c3 * b * s**2 / (c3 + b * s), dtype=complex)


LAYOUTS: dict[str, type[Mount]] = {
    cls.layout: cls for cls in (KelvinVoigt, GeneralisedMaxwell, InerterParallel, InerterSeries)
}


# ----- mount files -----------------------------------------------------------------------------
def _number(field: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(field, value, "be a number")
    if not math.isfinite(value):
        raise InputError(field, value, "be finite")
    return float(value)


def mount_from_table(table: Mapping[str, Any], where: str = "mount") -> Mount:
    """A validated mount from a TOML table ``{layout = ..., coefficients}`` (SI units).

    ``where`` prefixes the field names in error messages (``mount.k0 must ...``). Keys of the
    table other than the layout's own (and an informational ``[fit]`` table) are refused.
    """
    if not isinstance(table, Mapping):
        raise InputError(where, table, "be a table")
    layout = table.get("layout")
    if layout not in LAYOUTS:
        raise InputError(f"{where}.layout", layout, "be one of " + ", ".join(LAYOUTS))
    allowed = {"kelvin-voigt": set(), "generalised-maxwell": {"k0", "c0", "elements"}}.get(layout, {"b3"})
    extra = sorted(set(table) - allowed - {"layout", "fit", "source"})
    if extra:
        raise InputError(f"{where}.{extra[0]}", table[extra[0]], f"not be given for layout {layout!r} (allowed: {', '.join(sorted(allowed)) or 'none'})")
    mount: Mount
    if layout == "kelvin-voigt":
        mount = KelvinVoigt()
    elif layout == "generalised-maxwell":
        if "k0" not in table:
            raise InputError(f"{where}.k0", None, "be given (N/m)")
        elements = table.get("elements", [])
        if not isinstance(elements, list):
            raise InputError(f"{where}.elements", elements, "be a list of {k = ..., c = ...} tables")
        pairs = []
        for i, el in enumerate(elements):
            if not isinstance(el, Mapping) or set(el) != {"k", "c"}:
                raise InputError(f"{where}.elements[{i}]", el, "be a table {k = N/m, c = N·s/m}")
            pairs.append((_number(f"{where}.elements[{i}].k", el["k"]), _number(f"{where}.elements[{i}].c", el["c"])))
        mount = GeneralisedMaxwell(_number(f"{where}.k0", table["k0"]), tuple(pairs), _number(f"{where}.c0", table.get("c0", 0.0)))
    else:
        if "b3" not in table:
            raise InputError(f"{where}.b3", None, "be given (kg)")
        mount = LAYOUTS[layout](b3=_number(f"{where}.b3", table["b3"]))  # type: ignore[call-arg]
    try:
        return mount.validated()
    except InputError as exc:
        raise InputError(exc.field.replace("mount", where, 1), exc.value, exc.rule) from None


def load_mount(path: str | Path) -> Mount:
    """Read a mount file (TOML, as written by ``mounttune fit-mount --out``)."""
    import tomllib  # here with pathlib (with urllib and ipaddress, 13 ms): `mounttune rms` reads no file
    from pathlib import Path

    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError("mount file", str(p), f"be readable ({exc.strerror})") from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("mount file", str(p), f"be valid TOML ({exc})") from None
    return mount_from_table(table)


def mount_to_toml(mount: Mount, header: Sequence[str] = (), fit: Mapping[str, Any] | None = None) -> str:
    """TOML text of a mount file: ``header`` comment lines, the layout table, an optional ``[fit]``."""
    lines = [f"# {h}" for h in header]
    for key, value in mount.table().items():
        lines.append(f"{key} = {_toml_value(value)}")
    if fit:
        lines.append("")
        lines.append("[fit]  # how the mount was obtained (informational)")
        lines += [f"{k} = {_toml_value(v)}" for k, v in fit.items()]
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value)) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(v, Mapping) for v in value):
            return "[\n" + "".join(f"  {_toml_value(v)},\n" for v in value) + "]"
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")
