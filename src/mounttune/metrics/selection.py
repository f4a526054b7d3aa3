"""Selecting a quarter car's outputs and cutting batches of designs into cache-sized chunks."""

from __future__ import annotations

from typing import Any, Iterator, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..models.linalg import broadcast_shape
from ..models.network import Network, Output, Transfer, TransferStructure, _is_zero, transfer_structure
from ..models.quarter import QuarterCar
from ..models.straightline import Program, Tape
from .comfort import WK_OUTPUT, WK_SOURCE

__all__ = ["batch_shape", "car_structure", "checked_batch", "chosen_outputs", "design_chunks", "select_outputs", "with_frequency_axis"]


# ----- the public entry's check -------------------------------------------------------------------
def checked_batch(car: Any, outputs: Any = None) -> QuarterCar:
    """``car`` with every parameter as a real float array (a scalar stays a scalar), checked once at
    the public entry of :func:`~mounttune.metrics.rms.rms` and
    :func:`~mounttune.metrics.response.frequency_response`.

    Raises
    ------
    InputError
        ``car`` not a :class:`QuarterCar`; a parameter (``car.k3``) that is not numbers (None, text,
        objects), complex, or an empty array; parameters whose shapes do not broadcast to one batch;
        ``outputs`` a single string instead of a sequence of names.
    """
    if not isinstance(car, QuarterCar):
        raise InputError("car", type(car).__name__, "be a QuarterCar (mounttune.preset(...) or QuarterCar(...))")
    if isinstance(outputs, (str, bytes)):
        raise InputError("outputs", outputs, "be a sequence of output names, not one string (write [name])")
    values: dict[str, Any] = {}
    changed = False
    params = car.params()
    for name, value in params.items():
        if type(value) is float or (type(value) is np.ndarray and value.dtype == np.float64 and value.size):
            values[name] = value  # the optimisers' hot path: already what the metrics compute with
            continue
        changed = True
        field = f"car.{name}"
        if value is None or isinstance(value, (str, bytes, bool)):
            raise InputError(field, value, "be a number or an array of real numbers (SI units)")
        array = np.asarray(value)
        if array.dtype.kind not in "iuf":  # complex, text, objects: no silent cast
            raise InputError(field, _shown(array), "be a number or an array of real numbers (SI units)")
        if array.size == 0:
            raise InputError(field, "an empty array", "hold at least one design")
        values[name] = float(array) if array.ndim == 0 else array.astype(float)
    shapes_seen = {v.shape for v in values.values() if type(v) is np.ndarray} - {()}  # the others are floats
    try:
        if len(shapes_seen) > 1:  # (np.broadcast_shapes costs ~0.1 ms: only where shapes differ)
            np.broadcast_shapes(*shapes_seen)
    except ValueError:
        shapes = {k: np.shape(v) for k, v in values.items() if np.shape(v)}
        raise InputError("car", ", ".join(f"{k} {s}" for k, s in shapes.items()), "have parameters whose shapes broadcast to one batch of designs") from None
    return car.with_(**values) if changed else car


def _shown(array: NDArray[Any]) -> Any:
    return array.item() if array.size == 1 else f"an array of dtype {array.dtype}"


# ----- helpers ----------------------------------------------------------------------------------
def batch_shape(car: QuarterCar) -> tuple[int, ...]:
    return broadcast_shape(car.params().values())


def with_frequency_axis(car: QuarterCar, axes: int = 1) -> QuarterCar:
    """The car with a trailing broadcast axis on every parameter (for a frequency axis)."""
    return car.with_(**{k: np.asarray(v, dtype=float)[(...,) + (None,) * axes] for k, v in car.params().items()})


def select_outputs(car: QuarterCar, names: Sequence[str] | None) -> tuple[list[Output], Transfer]:
    """The outputs ``names`` of the car (:func:`chosen_outputs`) and their transfer polynomials."""
    net = car.network()
    outs = chosen_outputs(car, names, net)
    return outs, net.transfer(outs)


def chosen_outputs(car: QuarterCar, names: Sequence[str] | None, net: Network | None = None) -> list[Output]:
    """The car's outputs named in ``names`` (all for None), in the car's order; ``body_accel_wk``
    stands for its source ``body_accel``. Raises InputError naming an unknown output."""
    if names is None:
        return car.outputs(net)
    known = set(car.output_names())
    wanted = [n for n in names if n != WK_OUTPUT]
    if WK_OUTPUT in names and WK_SOURCE not in wanted:
        wanted.append(WK_SOURCE)
    for n in wanted:
        if n not in known:
            raise InputError("output", n, f"be one of {', '.join(sorted(known | {WK_OUTPUT}))} for the {car.motor} motor")
    return car.outputs(net, set(wanted))


CarStructure = tuple[TransferStructure, list[Any], list[str], dict[str, str]]
_CAR_PLANS: dict[Any, tuple[TransferStructure, Program, list[str], dict[str, str]]] = {}
_MAX_CAR_PLANS = 256


def car_structure(car: QuarterCar, names: Sequence[str] | None) -> CarStructure:
    """``(structure, values, outputs, units)``: the transfer structure of the car's outputs ``names``
    (:func:`chosen_outputs`; :func:`~mounttune.models.network.transfer_structure`), the values
    of its slots, the outputs' names and units.

    What depends on the car's structure only (its network and outputs) is formed once per motor
    position, mount, set of parameters and output names, on symbols
    (:mod:`mounttune.models.straightline`); a call maps the parameter values to the slots with
    the recorded program (for the Kelvin–Voigt mount: the values themselves). A car with a
    parameter that is a scalar zero (a structural zero, e.g. a massless motor) is formed as
    written, every time.
    """
    params = car.params()
    key: Any = None
    try:
        if not any(_is_zero(v) for v in params.values()):
            key = (type(car), car.motor, car.mount, tuple(params), None if names is None else tuple(names))
            plan = _CAR_PLANS.get(key)
            if plan is None:
                plan = _record_car(car, names)
                if plan is not None:
                    if len(_CAR_PLANS) >= _MAX_CAR_PLANS:
                        _CAR_PLANS.pop(next(iter(_CAR_PLANS)))
                    _CAR_PLANS[key] = plan
            if plan is not None:
                structure, program, outs, units = plan
                return structure, list(program.function(list(params.values()))), outs, units
    except TypeError:  # an unhashable mount: formed as written
        pass
    net = car.network()
    chosen = chosen_outputs(car, names, net)
    structure, values = transfer_structure(net, chosen)
    return structure, values, [o.name for o in chosen], {o.name: o.unit for o in chosen}


def _record_car(car: QuarterCar, names: Sequence[str] | None) -> tuple[TransferStructure, Program, list[str], dict[str, str]] | None:
    """The plan of :func:`car_structure`, or None where the car's network cannot be formed on
    symbols (a mount that needs numeric values)."""
    tape = Tape()
    params = car.params()
    symbolic = car.with_(**{k: tape.leaf() for k in params})
    try:
        net = symbolic.network()
        chosen = chosen_outputs(symbolic, names, net)
        structure, values = transfer_structure(net, chosen)
        program = tape.compile(tuple(values), "slots")
    except InputError:
        raise
    except Exception:  # noqa: BLE001 (any failure on symbols: the numeric path decides, and reports)
        return None
    return structure, program, [o.name for o in chosen], {o.name: o.unit for o in chosen}


def design_chunks(car: QuarterCar, size: int) -> Iterator[tuple[slice, QuarterCar]]:
    """Split a 1-D batch of designs into chunks small enough to stay in cache."""
    shape = batch_shape(car)
    n = int(np.prod(shape)) if shape else 1
    if len(shape) > 1:
        flat = car.with_(**{k: np.broadcast_to(v, shape).ravel() for k, v in car.params().items()})
        yield from design_chunks(flat, size)
        return
    if n <= size or not shape:
        yield slice(None), car
        return
    arrays = {k: np.broadcast_to(np.asarray(v, dtype=float), shape) for k, v in car.params().items()}
    for start in range(0, n, size):
        sl = slice(start, min(n, start + size))
        yield sl, car.with_(**{k: v[sl] for k, v in arrays.items()})
