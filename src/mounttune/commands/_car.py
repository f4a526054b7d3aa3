"""Command-line options shared by the commands that take a car: --car, --motor, parameter overrides."""

from __future__ import annotations

import argparse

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


def motors_from_args(args: argparse.Namespace) -> list[str]:
    chosen = args.motor or ["all"]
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
    return out


def car_from_args(args: argparse.Namespace, motor: str | None = None) -> QuarterCar:
    """The validated quarter car named by ``--car``/``--motor`` with any parameter overrides."""
    overrides = {name: getattr(args, name) for name in PARAMETERS if getattr(args, name, None) is not None}
    try:
        return preset(args.car, motor or args.motor, **overrides).validated()
    except InputError as exc:
        raise as_flag_error(exc, args) from None


def as_flag_error(exc: InputError, args: argparse.Namespace) -> InputError:
    """A parameter error from a model, renamed to the flag (``--k3``) when the user gave that flag.

    A bad value that came from a preset or a file keeps its own name, so the message points at
    where the user wrote it.
    """
    if exc.field in PARAMETERS and getattr(args, exc.field, None) is not None:
        return InputError(f"--{exc.field}", exc.value, exc.rule)
    return exc
