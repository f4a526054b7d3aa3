"""Figures of whole-vehicle time simulations (like seed Figs. 18–26). Agg backend, ``ax=None``.

Functions only draw already computed :class:`mounttune.simulate.VehicleRun` results.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..simulate.vehicle_run import VehicleRun
from .plots_response import save as save_figure

matplotlib.use("Agg")

COLOURS = {"integral": "C0", "detached": "C1", "suspended": "C2"}
TITLES = {
    "cg_accel": "Vertical acceleration of the mass centre (m/s²)",
    "wheel_accel_fl": "Vertical acceleration of the wheel centre, front left (m/s²)",
    "contact_force_fl": "Dynamic contact force, front left (N)",
    "suspension_travel_fl": "Suspension travel, front left (m)",
    "motor_rattle_fl": "Motor rattle, front left (m)",
    "pitch": "Pitch (rad)",
    "roll": "Roll (rad)",
}


def trace_panel(runs: Sequence[VehicleRun], output: str, ax: Axes | None = None) -> Axes:
    """One output of several configurations overlaid against time."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3))
    for run in runs:
        res = run.result
        if output in res.names:
            ax.plot(res.t, res.trace(output), lw=0.8, color=COLOURS.get(run.motor), label=run.motor)
    ax.set_title(TITLES.get(output, output), fontsize=9)
    ax.set_xlabel("time (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def road_panel(run: VehicleRun, ax: Axes | None = None) -> Axes:
    """Road height under the front-left and rear-left wheels (m)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3))
    ax.plot(run.result.t, run.result.road[0], lw=0.8, color="k", label="front left")
    ax.plot(run.result.t, run.result.road[2], lw=0.8, color="0.5", ls="--", label="rear left")
    ax.set_title(f"Road: {run.road.description} at {run.speed:g} m/s", fontsize=9)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("height (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def trace_figure(
    runs: Sequence[VehicleRun], outputs: Sequence[str] = ("cg_accel", "wheel_accel_fl", "contact_force_fl"), fig: Figure | None = None
) -> Figure:
    """The road and ``outputs`` stacked, configurations overlaid (seed Figs. 18–26 layout)."""
    if fig is None:
        fig = plt.figure(figsize=(8, 2.2 * (len(outputs) + 1)))
    axes = fig.subplots(len(outputs) + 1, 1, sharex=True)
    road_panel(runs[0], axes[0])
    for ax, name in zip(axes[1:], outputs):
        trace_panel(runs, name, ax)
    fig.tight_layout()
    return fig


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (PNG, 120 dpi) atomically and close it."""
    return save_figure(fig, path, dpi=120)
