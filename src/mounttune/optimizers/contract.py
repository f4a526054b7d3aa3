"""The optimiser contract: design variables, the problem, its evaluation, optimiser settings and registry.

An optimiser sees a :class:`Problem` (pymoo style): bounds on the variables, objectives ``F`` (n, m)
to minimise and constraint values ``C`` (n, c) that must be ≤ their ``limits`` (c,), SI units. Every
optimiser module declares

* a frozen, typed :class:`Settings` dataclass — its defaults and its validation, in one place, which
  the study parser (``[optimizer.<method>]`` tables) and the command-line overrides also use;
* one ``run(problem, settings, seed, progress, **run_options) -> Front``;

and registers both as an :class:`Optimizer` named in :data:`OPTIMIZER_MODULES`. Modules are imported
only when their optimiser is first asked for, and the heavy libraries (casadi, optuna) only when it
runs. Every optimiser sees the constraints in one normalised form, :func:`~mounttune.optimizers.constraints.normalised_constraints`.

``symbolic(x)`` (for optimisers with exact derivatives, IPOPT) gives the objectives and the constraint
values as casadi expressions of the variables x (SI units). An entry may instead be a list of smooth
*pieces* whose maximum is the value — a worst-of-wheels or worst-of-operating-points metric, whose
maximum has a kink where two pieces are equal. The optimiser then uses the epigraph: a constraint
``max_i g_i ≤ c`` is every ``g_i ≤ c``, an objective ``max_i f_i`` an extra variable t with every
``f_i ≤ t`` (:func:`symbolic_pieces` reads either form). A problem whose expressions need casadi's
matrix graph (linear solves of matrices of symbols) says so with ``symbolic_type = "MX"``; the
default, without the attribute, is scalar ``"SX"`` (:func:`symbolic_type`).
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..units import unit_of

if TYPE_CHECKING:  # front.py imports this module; the type is only needed for annotations
    from .front import Front

Progress = Callable[[int, int], None]
"""``progress(done, total)``: work done so far and the (estimated) total, in evaluations or points."""


# ----- the parts of a study ------------------------------------------------------------------------
@dataclass(frozen=True)
class Variable:
    """A design variable by its seed name, with bounds (SI units) and search scale."""

    name: str
    low: float
    high: float
    scale: str = "log"

    @property
    def log(self) -> bool:
        return self.scale == "log"

    def from_unit(self, u: Any) -> Any:
        """Map u ∈ [0, 1] to the variable's value (geometric for log scale)."""
        if self.log:
            return self.low * (self.high / self.low) ** u
        return self.low + (self.high - self.low) * u

    def to_unit(self, x: Any) -> Any:
        if self.log:
            return np.log(np.asarray(x, dtype=float) / self.low) / math.log(self.high / self.low)
        return (np.asarray(x, dtype=float) - self.low) / (self.high - self.low)

    def as_dict(self) -> dict[str, Any]:
        return {"low": self.low, "high": self.high, "scale": self.scale, "unit": unit_of(self.name)}


def design_matrix(X: Any, variables: tuple[Variable, ...] | list[Variable]) -> NDArray[np.float64]:
    """The designs ``X`` as a float array (n, v), one column per variable; one design may be (v,).

    The one check of a problem's public entry (``evaluate``, ``car_for``): real numbers only and
    one column per design variable, so a wrong array is refused instead of evaluated.

    Raises
    ------
    InputError
        ``X`` not real numbers (text, None, complex), not 1- or 2-dimensional, or with another
        number of columns than the problem's variables.
    """
    names = ", ".join(v.name for v in variables)
    if X is None or isinstance(X, (str, bytes)):
        raise InputError("X", X, f"be an array of designs (n, {len(variables)}): columns {names}")
    array = np.asarray(X)
    if array.dtype.kind not in "iuf":
        raise InputError("X", f"an array of dtype {array.dtype}", f"hold real numbers (designs (n, {len(variables)}): columns {names})")
    array = np.atleast_2d(array.astype(float))
    if array.ndim != 2 or array.shape[1] != len(variables):
        raise InputError("X", f"shape {np.shape(X)}", f"have shape (n, {len(variables)}), one column per design variable ({names})")
    return array


@dataclass(frozen=True)
class Evaluation:
    """Objectives ``F`` (n, m) and constraint values ``C`` (n, c) of n designs, SI units."""

    F: NDArray[np.float64]
    C: NDArray[np.float64]


class Problem(Protocol):
    """What an optimiser needs; see the module docstring."""

    variables: tuple[Variable, ...]
    objectives: tuple[str, ...]
    constraint_names: tuple[str, ...]
    limits: NDArray[np.float64]

    def evaluate(self, X: NDArray[np.float64]) -> Evaluation: ...

    def symbolic(self, x: Any) -> tuple[list[Any], list[Any]]: ...


def symbolic_pieces(entry: Any) -> list[Any]:
    """The smooth pieces of one entry of ``symbolic(x)``: the list itself, or ``[entry]`` for one expression.

    >>> symbolic_pieces([1.0, 2.0]), symbolic_pieces(3.0)
    ([1.0, 2.0], [3.0])
    """
    return list(entry) if isinstance(entry, (list, tuple)) else [entry]


def symbolic_type(problem: Any) -> str:
    """The casadi symbol type ``problem.symbolic`` needs: its ``symbolic_type`` ("SX" or "MX"), default "SX"."""
    kind = str(getattr(problem, "symbolic_type", "SX"))
    if kind not in ("SX", "MX"):
        raise ValueError(f"symbolic_type must be SX or MX, got {kind!r}")
    return kind


# ----- settings ------------------------------------------------------------------------------------
S = TypeVar("S", bound="Settings")
_KINDS = {int: "an integer", float: "a number", str: "a string", dict: "a table"}


@dataclass(frozen=True)
class Settings:
    """Base of every optimiser's settings: a frozen dataclass whose fields are the settings.

    A field's annotation gives its type (``int``, ``float``, ``str``, ``dict[str, float]``, or any of
    them ``| None``); its metadata the rule: ``minimum`` (int fields; default 1), ``choices`` (str
    fields). ``float`` fields must be finite and > 0; the entries of a ``dict`` field must be
    numbers ≥ 0. A value is validated when the settings are built, from a table
    (:meth:`from_mapping`), in code, or changed (:meth:`replace`); the error names the field as the
    user wrote it (``optimizer.grid.points``, ``--points``).
    """

    optimizer: ClassVar[str] = ""  # the registry name, for the default field names

    def __post_init__(self) -> None:
        values = {}
        for f in dataclasses.fields(self):
            values[f.name] = _checked(f"optimizer.{self.optimizer}.{f.name}", f, getattr(self, f.name), self._hints())
            object.__setattr__(self, f.name, values[f.name])  # ints of float fields become floats
        self.check_together(values, f"optimizer.{self.optimizer}")

    @classmethod
    def _hints(cls) -> dict[str, Any]:
        return typing.get_type_hints(cls)

    @classmethod
    def check_together(cls, values: Mapping[str, Any], where: str) -> None:
        """Rules between fields (override); ``values`` are already valid one by one."""

    @classmethod
    def from_mapping(cls, table: Mapping[str, Any], where: str | None = None) -> typing.Self:
        """Settings from a table (a study's ``[optimizer.<method>]``); unknown keys, wrong types and
        out-of-range values raise :class:`InputError` naming ``<where>.<key>``."""
        where = where or f"optimizer.{cls.optimizer}"
        if not isinstance(table, Mapping):
            raise InputError(where, table, "be a table")
        fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        values = {}
        for key, value in table.items():
            if key not in fields:
                raise InputError(f"{where} key", key, "be one of " + ", ".join(fields))
            values[key] = _checked(f"{where}.{key}", fields[key], value, cls._hints())
        cls.check_together({f: values.get(f, fields[f].default) for f in fields}, where)
        return cls(**values)

    def check_objectives(self, objectives: tuple[str, ...], where: str | None = None) -> None:
        """Rules that need the problem's objective names (override); :class:`InputError` naming
        ``<where>.<field>`` when one breaks. Called by the study parser and before a run."""

    def replace(self, names: Mapping[str, str] | None = None, **changes: Any) -> typing.Self:
        """:func:`dataclasses.replace` with each changed value validated under ``names[field]``
        (e.g. ``{"points": "--points"}``; default ``optimizer.<method>.<field>``)."""
        names = names or {}
        fields = {f.name: f for f in dataclasses.fields(self)}
        for key, value in changes.items():
            if key not in fields:
                raise InputError(names.get(key, f"optimizer.{self.optimizer} key"), key, "be one of " + ", ".join(fields))
            changes[key] = _checked(names.get(key, f"optimizer.{self.optimizer}.{key}"), fields[key], value, self._hints())
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """The settings by field name (what a front's provenance records unless its optimiser says more)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def _checked(label: str, f: dataclasses.Field[Any], value: Any, hints: Mapping[str, Any]) -> Any:
    """``value`` if it suits field ``f`` (float fields get a float), else :class:`InputError` naming ``label``."""
    hint = hints[f.name]
    optional = False
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        optional, hint = len(args) < len(typing.get_args(hint)), args[0]
    kind = typing.get_origin(hint) or hint
    if value is None and optional:
        return None
    ok = isinstance(value, kind if kind is not float else (int, float)) and not isinstance(value, bool)
    if not ok:
        raise InputError(label, value, f"be {_KINDS[kind]}")
    if kind is int:
        minimum = f.metadata.get("minimum", 1)
        if value < minimum:
            raise InputError(label, value, f"be an integer >= {minimum}")
    elif kind is float:
        if not (math.isfinite(value) and value > 0):
            raise InputError(label, value, "be a number > 0")
        return float(value)
    elif kind is str:
        choices = f.metadata.get("choices")
        if choices is not None and value not in choices:
            raise InputError(label, value, "be one of " + ", ".join(choices))
    elif kind is dict:
        out = {}
        for k, w in value.items():
            if isinstance(w, bool) or not isinstance(w, (int, float)):
                raise InputError(f"{label}.{k}", w, "be a number")
            if not math.isfinite(w):
                raise InputError(f"{label}.{k}", w, "be a finite number")
            if not w >= 0:
                raise InputError(f"{label}.{k}", w, "be a number >= 0")
            out[str(k)] = float(w)
        return out
    return value


# ----- the registry --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Optimizer:
    """A registered optimiser: its name, settings class and
    ``run(problem, settings, seed, progress, **run_options) -> Front``."""

    name: str
    settings: type[Settings]
    run: Callable[..., Front]


# name → module (relative to this package) that defines ``OPTIMIZER``; imported on first use
OPTIMIZER_MODULES: dict[str, str] = {"grid": ".grid", "ipopt": ".ipopt", "optuna": ".optuna", "scipy": ".scipy"}


def optimizer_names() -> tuple[str, ...]:
    """The registered optimisers' names."""
    return tuple(OPTIMIZER_MODULES)


def get_optimizer(name: str, field: str = "optimizer") -> Optimizer:
    """The optimiser registered as ``name``; :class:`InputError` naming ``field`` if there is none."""
    if name not in OPTIMIZER_MODULES:
        raise InputError(field, name, "be one of " + ", ".join(OPTIMIZER_MODULES))
    module = importlib.import_module(OPTIMIZER_MODULES[name], __package__)
    opt: Optimizer = module.OPTIMIZER
    return opt


def settings_for(method: str, settings: Settings | Mapping[str, Any] | None, field: str = "optimizer") -> Settings:
    """Typed settings of ``method`` from a settings object, a table (validated) or ``None`` (defaults)."""
    cls = get_optimizer(method, field).settings
    if settings is None:
        return cls()
    if isinstance(settings, Settings):
        if not isinstance(settings, cls):
            raise InputError(f"optimizer.{method}", type(settings).__name__, f"be a {cls.__name__}")
        return settings
    return cls.from_mapping(settings)


__all__ = [
    "design_matrix",
    "OPTIMIZER_MODULES",
    "Evaluation",
    "Optimizer",
    "Problem",
    "Progress",
    "Settings",
    "Variable",
    "get_optimizer",
    "optimizer_names",
    "settings_for",
    "symbolic_pieces",
    "symbolic_type",
]
