"""The ``[car]`` table: the quarter car (with its ``mount``) or the whole vehicle (with its ``seat``).

A quarter-car study's ``[car]`` is a preset, a motor position, seed parameters to override and an
optional mount (a ``[car.mount]`` table or a mount file relative to the study file); a vehicle
study's (``model = "vehicle"``) is a vehicle preset or file, the corners' preset, per-axle values,
the tracks and an optional seat. The layout is in :mod:`mounttune.design.study`.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..inputs import note_input
from ...errors import InputError
from ...metrics.vehicle_exact import TRACKS
from ...models.mounts import Mount, mount_from_table
from ...models.quarter import MOTOR_POSITIONS, PRESETS, QuarterCar, preset
from ...models.vehicle import (
    AXLE_FIELDS,
    PRESET_NOTES,
    SEAT_PRESETS,
    Seat,
    VehicleSpec,
    load_vehicle,
    seat_from_table,
    vehicle_preset,
)
from ...units import PARAMETERS, axle_parameter, check_parameter
from ._common import keys, number, string

__all__ = ["parse_car", "parse_vehicle_car", "seat_label", "VEHICLE_CAR_KEYS", "vehicle_file_named"]


def _mount(value: Any, path: Path | None) -> tuple[Mount, str]:
    """The ``mount`` of ``[car]``: a table (``car.mount.<key>`` in messages) or a mount file's path
    relative to the study file (``car.mount = '<path>': <key in the file>`` in messages)."""
    if isinstance(value, dict):
        return mount_from_table(value, where="car.mount"), "[car.mount]"
    if not isinstance(value, str) or not value:
        raise InputError("car.mount", value, "be a [car.mount] table (layout and coefficients) or a mount file's path")
    file = Path(value) if path is None else path.parent / value
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else "not UTF-8"
        raise InputError("car.mount", value, f"name a readable mount file relative to the study file ({file}: {why})") from None
    note_input("car.mount", value, file)
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("car.mount", value, f"name a valid TOML mount file ({exc})") from None
    try:
        return mount_from_table(table, where="mount"), value
    except InputError as exc:
        raise InputError(f"car.mount = {value!r}: {exc.field}", exc.value, exc.rule) from None


def parse_car(t: dict[str, Any], path: Path | None = None) -> tuple[QuarterCar, str]:
    if "seat" in t:
        raise InputError("car.seat", t["seat"], 'be given only for a vehicle study ([car] model = "vehicle"): the quarter car has no seat')
    keys("car", t, ("model", "preset", "motor", "mount") + tuple(PARAMETERS))
    motor = string("car.motor", t.get("motor", "suspended"))
    if motor not in MOTOR_POSITIONS:
        raise InputError("car.motor", motor, "be one of " + ", ".join(MOTOR_POSITIONS))
    overrides = {}
    for k in PARAMETERS:
        if k in t:
            zero_ok = PARAMETERS[k].zero_allowed
            overrides[k] = check_parameter(k, number(f"car.{k}", t[k], positive=not zero_ok, nonnegative=zero_ok), f"car.{k}")
    mount: Mount | None = None
    nominal: dict[str, float] = {}
    if "mount" in t:
        if motor != "suspended":
            raise InputError("car.mount", t["mount"], f"be given only for a suspended motor (car.motor is {motor!r})")
        mount, source = _mount(t["mount"], path)
        # the study's own k3, c3 win; otherwise the values that reproduce the mount as written
        nominal = {k: v for k, v in mount.nominal().items() if k not in overrides}
    if "b3" in overrides:
        if mount is None or not mount.has_inerter:
            raise InputError("car.b3", overrides["b3"], "be given only with an inerter mount layout ([car.mount] layout inerter-parallel or inerter-series)")
        mount.check_inertance(overrides["b3"], "car.b3")
    if "preset" in t or not overrides:
        name = string("car.preset", t.get("preset", "seed-low"))
        if name not in PRESETS:
            raise InputError("car.preset", name, "be one of " + ", ".join(PRESETS))
        car = preset(name, motor, **overrides)
        label = name + (" with " + ", ".join(f"{k}={v:g}" for k, v in overrides.items()) if overrides else "")
    else:
        needed = QuarterCar(motor, 1, 1, 1, 1, 1, 1, 1, 1, 1).parameter_names()
        missing = [k for k in needed if k not in overrides and k not in nominal]
        if missing:
            raise InputError(f"car.{missing[0]}", None, "be given when no preset is named")
        values: dict[str, Any] = {k: overrides.get(k, 0.0) for k in PARAMETERS if k != "b3"}
        car = QuarterCar(motor, **values, b3=overrides.get("b3"))  # b3 None: the mount's own inertance
        label = "explicit parameters"
    if mount is not None:
        car = replace(car, mount=mount).with_(**nominal)
        label += f"; {mount.layout} mount from {source}" + (
            " at " + ", ".join(f"{k}={v:g}" for k, v in nominal.items()) if nominal else ""
        )
    return car.validated(), label


VEHICLE_CAR_KEYS: tuple[str, ...] = ("model", "vehicle", "preset", "motor", "tracks", "seat") + tuple(
    f"{p}{suffix}" for p in AXLE_FIELDS[1:] for suffix in ("", "_front", "_rear")
)


def parse_vehicle_car(t: dict[str, Any], path: Path | None) -> tuple[QuarterCar, str, VehicleSpec, str]:
    """The ``[car]`` table of a vehicle study: the corner car (a quarter-car preset, for display), its
    label, the vehicle at its nominal values and the tracks (``correlated`` | ``independent``).

    ``vehicle`` is a preset (small-ev, decoupled) or a vehicle file (TOML, relative to the study
    file, :func:`~mounttune.models.vehicle.load_vehicle`); ``preset`` the quarter-car preset of the
    corners; corner values (k1 … c3, shared or ``_front``/``_rear``) override either.
    """
    keys("car", t, VEHICLE_CAR_KEYS)
    motor = string("car.motor", t.get("motor", "suspended"))
    if motor not in MOTOR_POSITIONS:
        raise InputError("car.motor", motor, "be one of " + ", ".join(MOTOR_POSITIONS))
    corner_preset = string("car.preset", t.get("preset", "seed-low"))
    if corner_preset not in PRESETS:
        raise InputError("car.preset", corner_preset, "be one of " + ", ".join(PRESETS))
    tracks = string("car.tracks", t.get("tracks", "independent"))
    if tracks not in TRACKS:
        raise InputError("car.tracks", tracks, "be one of " + ", ".join(TRACKS))
    overrides: dict[str, float] = {}
    for key in VEHICLE_CAR_KEYS[6:]:
        if key in t:
            base = key.rpartition("_")[0] if axle_parameter(key) else key
            zero_ok = PARAMETERS[base].zero_allowed
            overrides[key] = check_parameter(base, number(f"car.{key}", t[key], positive=not zero_ok, nonnegative=zero_ok), f"car.{key}")
    name = string("car.vehicle", t.get("vehicle", "small-ev"))
    if name in PRESET_NOTES:
        spec = vehicle_preset(name, corner_preset, motor)
        label = f"{name} body, {corner_preset} corners"
    elif name.endswith(".toml"):
        file = Path(name) if path is None else path.parent / name
        try:
            spec = load_vehicle(file, motor)
        except InputError as exc:
            raise InputError(f"car.vehicle = {name!r}: {exc.field}", exc.value, exc.rule) from None
        note_input("car.vehicle", name, file)
        label = f"vehicle file {name}"
    else:
        raise InputError("car.vehicle", name, "be " + ", ".join(PRESET_NOTES) + " or a vehicle file (.toml, relative to the study file)")
    try:
        spec = spec.with_(**overrides)
    except InputError as exc:
        raise InputError(f"car.{exc.field}", exc.value, exc.rule) from None
    if overrides:
        label += " with " + ", ".join(f"{k}={v:g}" for k, v in overrides.items())
    label += f", {tracks} tracks"
    if "seat" in t:  # the study's seat replaces a vehicle file's [seat]
        spec = spec.with_(seat=_seat(t["seat"]))
    if spec.seat is not None:
        label += "; " + seat_label(spec.seat)
    car = preset(corner_preset, motor, **{k: v for k, v in overrides.items() if k in PARAMETERS})
    return car.validated(), label, spec, tracks


def vehicle_file_named(data: Mapping[str, Any]) -> str | None:
    """The vehicle file a study's ``[car]`` names, as written (a path relative to the study file).

    Parameters
    ----------
    data : mapping
        The study's tables as :func:`tomllib.loads` returns them (a study
        :func:`~mounttune.design.study.parse_study` accepts).

    Returns
    -------
    str or None
        ``car.vehicle`` when it names a vehicle file (the rule of :func:`parse_vehicle_car`), else None
        (a quarter-car study, a vehicle preset, no ``vehicle`` key).
    """
    car = data.get("car")
    if not isinstance(car, Mapping) or car.get("model") != "vehicle":
        return None
    name = car.get("vehicle", "small-ev")
    if isinstance(name, str) and name not in PRESET_NOTES and name.endswith(".toml"):
        return name
    return None


def _seat(value: Any) -> Seat:
    """``[car] seat``: a preset name (:data:`~mounttune.models.vehicle.SEAT_PRESETS`) or a
    ``[car.seat]`` table (the fields of a vehicle file's ``[seat]``)."""
    if isinstance(value, str):
        if value not in SEAT_PRESETS:
            raise InputError("car.seat", value, "be a seat preset (" + ", ".join(SEAT_PRESETS) + ") or a [car.seat] table (preset, k, c, mass, x, y)")
        return SEAT_PRESETS[value]
    return seat_from_table(value, "car.seat", "[car.seat]")


def seat_label(seat: Seat) -> str:
    """The seat's name and values (SI units), as the study's car label and report list it."""
    return (f"seat {seat.name}: k = {seat.k:.6g} N/m, c = {seat.c:.6g} N·s/m, occupant {seat.mass:g} kg "
            f"at x = {seat.x:g} m, y = {seat.y:g} m from the body's mass centre")
