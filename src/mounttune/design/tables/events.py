"""The ``[[events]]`` tables: transient events whose peaks are study metrics.

::

    [[events]]
    name = "jump"            # metrics jump.peak_motor_rattle, jump.end_stop_force, ... (EVENT_QUANTITIES)
    road = "jump"            # "jump" (the seed's §V jump), "pothole" (depth, length m) or a CSV profile
    speed = 20.0             # m/s
    rattle_space = 0.015     # m: the motor's end-stops (default: the study's rattle constraint's 3σ limit, else 0.015)
    height = 0.1             # jump only: its height (m), default the seed's

Each event runs the exact non-smooth engine (:mod:`mounttune.simulate.events`: tyre lift-off, bump
stops, motor end-stops at the rattle space) for every design in every scenario, batched.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..inputs import note_input
from ...errors import InputError
from ...models.nonsmooth import NonSmooth
from ...road.profiles import Jump, MeasuredRoad, Pothole
from ...simulate.events import EVENT_QUANTITIES, Event
from ._common import keys, number, string, table

__all__ = ["EVENT_KEYS", "MAX_EVENTS", "event_metric_names", "parse_events", "split_event_metric"]

EVENT_KEYS = ("name", "road", "speed", "rattle_space", "height", "depth", "length")
MAX_EVENTS = 8


def event_metric_names(events: tuple[Event, ...]) -> list[str]:
    """``<event>.<quantity>`` for every event and quantity."""
    return [f"{e.name}.{q}" for e in events for q in EVENT_QUANTITIES]


def split_event_metric(name: str) -> tuple[str, str] | None:
    """``(event, quantity)`` of an event metric name, None for any other metric."""
    event, dot, quantity = name.partition(".")
    return (event, quantity) if dot and quantity in EVENT_QUANTITIES else None


def parse_events(value: Any, path: Path | None, rattle_space: float | None, motor: str) -> tuple[Event, ...]:
    """Validate the ``[[events]]`` array of a study.

    Parameters
    ----------
    value : Any
        The array as parsed from TOML.
    path : Path, optional
        The study file (a CSV road is relative to it).
    rattle_space : float, optional
        The study's rattle space (m), the default end-stop position.
    motor : str
        The study car's motor position (events need the suspended motor's end-stops for the
        motor quantities; the others are NaN for another motor).

    Returns
    -------
    tuple of Event

    Examples
    --------
    >>> [e.name for e in parse_events([{"name": "jump", "road": "jump", "speed": 20.0}], None, 0.015, "suspended")]
    ['jump']
    >>> parse_events([{"name": "jump", "road": "bump", "speed": 20.0}], None, 0.015, "suspended")
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: events[0].road must be jump, pothole or a CSV profile (a path ending in .csv), got 'bump'
    """
    if not isinstance(value, list):
        raise InputError("events", value, "be an array of tables ([[events]])")
    if len(value) > MAX_EVENTS:
        raise InputError("events", f"{len(value)} events", f"be at most {MAX_EVENTS}")
    out: list[Event] = []
    for i, raw in enumerate(value):
        where = f"events[{i}]"
        t = table(where, raw)
        keys(where, t, EVENT_KEYS)
        for k in ("name", "road", "speed"):
            if k not in t:
                raise InputError(f"{where}.{k}", None, "be given")
        name = string(f"{where}.name", t["name"]).strip()
        if not name or not name.replace("_", "").replace("-", "").isalnum():
            raise InputError(f"{where}.name", t["name"], "be a name of letters, digits, '-' and '_' (metrics are <name>.<quantity>)")
        if name in [e.name for e in out]:
            raise InputError(f"{where}.name", name, "be unlike the other events' names")
        kind = string(f"{where}.road", t["road"])
        extra = {k for k in ("height", "depth", "length") if k in t}
        if kind == "jump":
            if extra - {"height"}:
                raise InputError(f"{where} key", sorted(extra - {"height"})[0], "not be given for road = 'jump' (only height)")
            road: Any = Jump(height=number(f"{where}.height", t["height"], positive=True)) if "height" in t else Jump()
        elif kind == "pothole":
            if extra - {"depth", "length"} or not {"depth", "length"} <= extra:
                raise InputError(where, sorted(extra), "give depth and length (m) for road = 'pothole', and no height")
            road = Pothole(depth=number(f"{where}.depth", t["depth"], positive=True), length=number(f"{where}.length", t["length"], positive=True))
        elif kind.lower().endswith(".csv"):
            if extra:
                raise InputError(f"{where} key", sorted(extra)[0], "not be given for a CSV road")
            csv = Path(kind)
            if not csv.is_absolute() and path is not None:
                csv = path.parent / csv
            road = MeasuredRoad.from_csv(csv)
            note_input(f"{where}.road", kind, csv)
        else:
            raise InputError(f"{where}.road", kind, "be jump, pothole or a CSV profile (a path ending in .csv)")
        speed = number(f"{where}.speed", t["speed"], positive=True)
        space = number(f"{where}.rattle_space", t["rattle_space"], positive=True) if "rattle_space" in t else (rattle_space or 0.015)
        ns = NonSmooth(rattle_space=space if motor == "suspended" else None)
        out.append(Event(name, road, speed, nonsmooth=ns))
    return tuple(out)
