"""The ``[baselines]`` table: the structures to compare with (``include``) and listed ``designs``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ...errors import InputError
from ...models.mounts import Mount, mount_from_table
from ...models.quarter import MOTOR_POSITIONS, QuarterCar
from ...optimizers.contract import Variable
from ._common import keys, number, string, table

__all__ = ["Baseline", "BASELINE_KINDS", "parse_baselines"]


BASELINE_KINDS: tuple[str, ...] = ("integral", "detached", "nominal")


@dataclass(frozen=True)
class Baseline:
    """A design to compare the front with: the integral or detached motor, or listed values."""

    name: str
    kind: str  # "integral", "detached" or "design"
    values: dict[str, float] = field(default_factory=dict)
    mount: Mount | None = None  # a listed design's own mount layout (None: the study car's)


def parse_baselines(t: dict[str, Any], variables: tuple[Variable, ...], car: QuarterCar) -> tuple[Baseline, ...]:
    keys("baselines", t, ("include", "designs"))
    inc = t.get("include", ["integral", "detached"] if car.motor == "suspended" else [car.motor])
    if not isinstance(inc, list):
        raise InputError("baselines.include", inc, "be a list of " + ", ".join(BASELINE_KINDS))
    out = []
    for k in inc:
        k = string("baselines.include", k)
        if k not in BASELINE_KINDS:
            raise InputError("baselines.include", k, "be one of " + ", ".join(BASELINE_KINDS))
        if k in MOTOR_POSITIONS and car.motor != "suspended" and k != car.motor:
            # the motor mass of a 2-DOF car is lumped into m1 or m2: the other structure is unknown
            raise InputError("baselines.include", k, f"be {car.motor} or nominal for a {car.motor}-motor study car (use a suspended-motor car to compare structures)")
        out.append(Baseline(k, k if k != "nominal" else "design", {}))
    designs = t.get("designs", [])
    if not isinstance(designs, list):
        raise InputError("baselines.designs", designs, "be a list of tables (name and design-variable values)")
    names = {v.name for v in variables}
    for i, d in enumerate(designs):
        d = table(f"baselines.designs[{i}]", d)
        keys(f"baselines.designs[{i}]", d, ("name", "mount") + tuple(sorted(names)))
        nm = string(f"baselines.designs[{i}].name", d.get("name", f"design {i + 1}"))
        vals = {k: number(f"baselines.designs[{i}].{k}", v, positive=True) for k, v in d.items() if k not in ("name", "mount")}
        mount = None
        if "mount" in d:
            if car.motor != "suspended":
                raise InputError(f"baselines.designs[{i}].mount", d["mount"], "be given only for a suspended-motor study car")
            mount = mount_from_table(table(f"baselines.designs[{i}].mount", d["mount"]), where=f"baselines.designs[{i}].mount")
        out.append(Baseline(nm, "design", vals, mount))
    seen = set()
    for b in out:
        if b.name in seen:
            raise InputError("baselines", b.name, "have distinct names")
        seen.add(b.name)
    return tuple(out)
