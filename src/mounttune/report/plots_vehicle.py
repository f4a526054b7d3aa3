"""Figures of whole-vehicle time simulations (like seed Figs. 18–26). matplotlib's object API, ``ax=None``.

Functions only draw already computed :class:`mounttune.simulate.VehicleRun` results.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, Sequence

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..units import title, unit_of
from .files import plain_text, save_figure


class VehicleRun(Protocol):
    """What these figures read of :class:`mounttune.simulate.vehicle_run.VehicleRun` (its ``result``
    a :class:`~mounttune.simulate.engine.SimulationResult`: ``t``, ``road``, ``names``, ``trace``)."""

    @property
    def result(self) -> Any: ...
    @property
    def motor(self) -> str: ...
    @property
    def road(self) -> Any: ...
    @property
    def speed(self) -> float: ...


__all__ = ["COLOURS", "road_panel", "save", "trace_figure", "trace_panel"]

COLOURS = {"integral": "C0", "detached": "C1", "suspended": "C2"}


def trace_panel(runs: Sequence[VehicleRun], output: str, ax: Axes | None = None) -> Axes:
    """One output of several configurations overlaid against time."""
    if ax is None:
        ax = Figure(figsize=(7, 3)).subplots()
    for run in runs:
        res = run.result
        if output in res.names:
            ax.plot(res.t, res.trace(output), lw=0.8, color=COLOURS.get(run.motor), label=run.motor)
    ax.set_title(f"{title(output)} ({unit_of(output)})", fontsize=9)
    ax.set_xlabel("time (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def road_panel(run: VehicleRun, ax: Axes | None = None) -> Axes:
    """Road height under the front-left and rear-left wheels (m)."""
    if ax is None:
        ax = Figure(figsize=(7, 3)).subplots()
    ax.plot(run.result.t, run.result.road[0], lw=0.8, color="k", label="front left")
    ax.plot(run.result.t, run.result.road[2], lw=0.8, color="0.5", ls="--", label="rear left")
    ax.set_title(plain_text(f"Road: {run.road.description} at {run.speed:g} m/s"), fontsize=9)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("height (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def trace_figure(
    runs: Sequence[VehicleRun], outputs: Sequence[str] = ("cg_accel", "wheel_accel_fl", "contact_force_total_fl"), fig: Figure | None = None
) -> Figure:
    """The road and ``outputs`` stacked, configurations overlaid (seed Figs. 18–26 layout)."""
    if fig is None:
        fig = Figure(figsize=(8, 2.2 * (len(outputs) + 1)))
    axes = fig.subplots(len(outputs) + 1, 1, sharex=True)
    road_panel(runs[0], axes[0])
    for ax, name in zip(axes[1:], outputs):
        trace_panel(runs, name, ax)
    fig.tight_layout()
    return fig


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (PNG, 120 dpi) atomically and close it."""
    return save_figure(fig, path, dpi=120)
