"""Figures of quarter-car frequency responses (matplotlib's object API: no pyplot, no backend switch).

Functions take already-computed results and an optional ``ax``/``fig`` and return the handles;
no computation happens here.
"""

from __future__ import annotations

from typing import Mapping, Protocol, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from ..units import title as title_of
from .files import plain_text


class FrequencyResponse(Protocol):
    """What these figures read of :class:`mounttune.metrics.response.FrequencyResponse`."""

    @property
    def freqs_hz(self) -> NDArray[np.float64]: ...
    @property
    def amplitude(self) -> Mapping[str, NDArray[np.float64]]: ...
    @property
    def units(self) -> Mapping[str, str]: ...


__all__ = ["COLOURS", "response_figure", "response_panel"]

COLOURS = {"integral": "C0", "detached": "C1", "suspended": "C2"}


def response_panel(
    responses: Mapping[str, FrequencyResponse], output: str, ax: Axes | None = None
) -> Axes:
    """One output's amplitude against frequency, one line per configuration (the seed's Figs. 6–15)."""
    if ax is None:
        ax = Figure().subplots()
    for label, fr in responses.items():
        if output in fr.amplitude:
            ax.plot(fr.freqs_hz, fr.amplitude[output], label=plain_text(label), color=COLOURS.get(label))
            unit = fr.units[output]
    ax.set_title(title_of(output), fontsize=9)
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
    fig = Figure(figsize=(4.2 * cols, 3.2 * rows))
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax, name in zip(axes.ravel(), outputs):
        response_panel(responses, name, ax)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(plain_text(title), fontsize=10)
    fig.tight_layout()
    return fig
