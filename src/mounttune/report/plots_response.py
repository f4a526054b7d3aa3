"""Figures of quarter-car results. The only core module that imports matplotlib (Agg backend).

Functions take already-computed results and an optional ``ax``/``fig`` and return the handles;
no computation happens here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..metrics.response import FrequencyResponse
from .files import temporary_path

matplotlib.use("Agg")

TITLES = {
    "contact_force": "Contact-force fluctuation (tyre spring)",
    "contact_force_total": "Contact-force fluctuation Ft (incl. c1)",
    "body_accel": "Body acceleration",
    "body_accel_wk": "Body acceleration, Wk-weighted",
    "body_force": "Body vertical force Fn",
    "suspension_travel": "Suspension travel",
    "motor_rattle": "Motor rattle",
    "mount_force": "Mount force",
    "wheel_accel": "Wheel acceleration",
    "motor_accel": "Motor acceleration",
    "tyre_deflection": "Tyre deflection",
}


COLOURS = {"integral": "C0", "detached": "C1", "suspended": "C2"}


def response_panel(
    responses: Mapping[str, FrequencyResponse], output: str, ax: Axes | None = None
) -> Axes:
    """One output's amplitude against frequency, one line per configuration (the seed's Figs. 6–15)."""
    if ax is None:
        _, ax = plt.subplots()
    for label, fr in responses.items():
        if output in fr.amplitude:
            ax.plot(fr.freqs_hz, fr.amplitude[output], label=label, color=COLOURS.get(label))
            unit = fr.units[output]
    ax.set_title(TITLES.get(output, output), fontsize=9)
    ax.set_xlabel("road frequency (Hz)")
    ax.set_ylabel(f"amplitude ({unit})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return ax


def response_figure(
    responses: Mapping[str, FrequencyResponse], outputs: Sequence[str], title: str = ""
) -> Figure:
    """A grid of panels, one per output, configurations overlaid."""
    n = len(outputs)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    for ax, name in zip(axes.ravel(), outputs):
        response_panel(responses, name, ax)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def save(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` atomically (a temporary file renamed into place) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_path(path)
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    tmp.replace(path)
    return path
