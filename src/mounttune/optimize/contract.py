"""The optimiser contract: design variables, the problem protocol and its evaluation."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..units import unit_of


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
        import numpy as np

        if self.log:
            return np.log(np.asarray(x, dtype=float) / self.low) / math.log(self.high / self.low)
        return (np.asarray(x, dtype=float) - self.low) / (self.high - self.low)

    def as_dict(self) -> dict[str, Any]:
        return {"low": self.low, "high": self.high, "scale": self.scale, "unit": unit_of(self.name)}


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
