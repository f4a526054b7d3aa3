"""Command-line options shared by the commands that take a car: --car, --motor, parameter overrides."""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..errors import InputError
from ..models.quarter import MOTOR_POSITIONS, PRESETS, QuarterCar, preset
from ..units import PARAMETERS

__all__ = ["add_car_arguments", "as_flag_error", "car_from_args", "finite_float", "motors_from_args"]


def finite_float(text: str) -> float:
    """argparse type: a float (NaN and inf are caught later by the parameter rules)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def add_car_arguments(parser: argparse.ArgumentParser, multiple_motors: bool = False) -> None:
    parser.add_argument("--car", default="seed-low", help=f"car preset: {', '.join(PRESETS)} (default seed-low)")
    if multiple_motors:
        parser.add_argument(
            "--motor",
            action="append",
            help="motor position: integral, detached, suspended or all; repeat to overlay (default all)",
        )
    else:
        parser.add_argument("--motor", default="suspended", help="motor position: " + ", ".join(MOTOR_POSITIONS))
    for name, par in PARAMETERS.items():
        unit = par.unit
        parser.add_argument(f"--{name}", type=finite_float, metavar=unit.replace("·", ""), help=f"override {name} ({unit})")


def motors_from_args(args: argparse.Namespace, default: str = "all") -> list[str]:
    """The motor positions chosen by ``--motor`` (repeatable; ``all``), ``default`` when none is given.

    A parameter flag that none of the chosen structures has (``--motor integral --k3 -1``) is an
    error, not silently ignored: the one place where "a flag that cannot apply" is decided.
    """
    chosen = args.motor or [default]
    if isinstance(chosen, str):
        chosen = [chosen]
    out: list[str] = []
    for m in chosen:
        if m == "all":
            out += [x for x in MOTOR_POSITIONS if x not in out]
        elif m not in MOTOR_POSITIONS:
            raise InputError("--motor", m, "be one of " + ", ".join(MOTOR_POSITIONS + ("all",)))
        elif m not in out:
            out.append(m)
    used = {name for m in out for name in QuarterCar(m, 1, 1, 1, 1, 1, 1, 1, 1, 1).parameter_names()}
    for name in PARAMETERS:
        value = getattr(args, name, None)
        if value is not None and name not in used:
            having = [m for m in MOTOR_POSITIONS if name in QuarterCar(m, 1, 1, 1, 1, 1, 1, 1, 1, 1).parameter_names()]
            raise InputError(
                f"--{name}", value,
                f"be used with --motor {' or '.join(having)} (the {' and '.join(out)} motor has no {name})",
            )
    return out


def car_from_args(args: argparse.Namespace, motor: str | None = None) -> QuarterCar:
    """The validated quarter car named by ``--car``/``--motor`` with any parameter overrides."""
    overrides = {name: getattr(args, name) for name in PARAMETERS if getattr(args, name, None) is not None}
    try:
        return preset(args.car, motor or args.motor, **overrides).validated()
    except InputError as exc:
        raise as_flag_error(exc, args) from None


FLAG_FIELDS = {"car": "--car", "vehicle": "--vehicle", "motor": "--motor"} | {name: f"--{name}" for name in PARAMETERS}


def _same(a: Any, b: Any) -> bool:
    try:
        return bool(a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)))
    except (TypeError, ValueError):  # an array value: not a flag's scalar
        return False


def as_flag_error(exc: InputError, args: argparse.Namespace, source: str | None = None) -> InputError:
    """A model's error, renamed to where the user wrote the value.

    * to the flag (``--k3``, ``--car``) when the user gave that flag *with that value*;
    * otherwise, when the values came from a file ``source``, to ``<field> in <source>``
      (``k3 in car.toml``), unless the message already names the file;
    * else unchanged (a preset's own value keeps its own name).
    """
    flag = FLAG_FIELDS.get(exc.field)
    given = getattr(args, exc.field, None) if flag else None
    if flag and given is not None and _same(given, exc.value):
        return InputError(flag, exc.value, exc.rule)
    if source is not None and not exc.field.startswith("vehicle file"):
        return InputError(f"{exc.field} in {source}", exc.value, exc.rule)
    return exc
