"""Selecting a quarter car's outputs and cutting batches of designs into cache-sized chunks."""

from __future__ import annotations

from typing import Iterator, Sequence

import numpy as np

from ..errors import InputError
from ..models.linalg import broadcast_shape
from ..models.network import Network, Output, Transfer
from ..models.quarter import QuarterCar
from .comfort import WK_OUTPUT, WK_SOURCE

__all__ = ["batch_shape", "chosen_outputs", "design_chunks", "select_outputs", "with_frequency_axis"]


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
