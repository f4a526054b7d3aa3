"""The ``[road]`` table: one ISO 8608 class and speed, or ``points`` = [{class, speed, weight}, ...]."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ...errors import InputError
from ...road.spectrum import ISO_CLASSES, RoadSpectrum
from ._common import keys, number, string, table

__all__ = ["OperatingPoint", "parse_point", "parse_road"]


@dataclass(frozen=True)
class OperatingPoint:
    """An ISO 8608 road class at a speed (m/s), with a weight in the robust mean square."""

    road_class: str
    speed: float
    weight: float = 1.0

    def spectrum(self) -> RoadSpectrum:
        return RoadSpectrum.iso(self.road_class, self.speed)

    def as_dict(self) -> dict[str, Any]:
        return {"class": self.road_class, "speed": self.speed, "weight": self.weight}


def parse_road(t: dict[str, Any]) -> tuple[OperatingPoint, ...]:
    if "points" in t:
        keys("road", t, ("points",))
        pts = t["points"]
        if not isinstance(pts, list) or not pts:
            raise InputError("road.points", pts, "be a non-empty list of {class, speed, weight} tables")
        out = []
        for i, p in enumerate(pts):
            p = table(f"road.points[{i}]", p)
            keys(f"road.points[{i}]", p, ("class", "speed", "weight"))
            out.append(parse_point(f"road.points[{i}]", p, weighted=True))
        return tuple(out)
    keys("road", t, ("class", "speed"))
    return (parse_point("road", t, weighted=False),)


def parse_point(where: str, t: dict[str, Any], weighted: bool) -> OperatingPoint:
    cls = string(f"{where}.class", t.get("class", "C"))
    if cls not in ISO_CLASSES:
        raise InputError(f"{where}.class", cls, "be one of " + ", ".join(ISO_CLASSES))
    speed = number(f"{where}.speed", t.get("speed", 20.0), positive=True)
    weight = number(f"{where}.weight", t.get("weight", 1.0), positive=True) if weighted else 1.0
    return OperatingPoint(cls, speed, weight)
