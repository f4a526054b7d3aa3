"""One call to plot a result onto matplotlib axes, for notebooks and scripts (``ax=None`` convention).

Each function draws onto ``ax`` when given and returns it; with ``ax=None`` it creates a figure with
pyplot (so that Jupyter shows it and ``plt.savefig`` saves it) and returns its axes. The drawing
itself is that of the command-line figures (``mounttune.report.plots_pareto``); nothing is
computed here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..optimizers.front import Front
from ..review.results import Results
from ..units import title as title_of
from .plots_pareto import plot_front as _draw_front
from .plots_response import FrequencyResponse as _Response  # what plot_response reads of a FrequencyResponse

__all__ = ["plot_front", "plot_response"]


def _axes(ax: Any) -> Any:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    return plt.subplots()[1]


def plot_front(
    result: Front | Results,
    ax: Any = None,
    baselines: Mapping[str, Sequence[float] | NDArray[np.float64]] | None = None,
    knee: int | None = None,
) -> Any:
    """Plot a Pareto front (objective 1 against objective 2) with its candidates and baselines.

    Parameters
    ----------
    result : Front or Results
        A front (:func:`mounttune.optimize`) or a results folder read back
        (:func:`mounttune.load_results`), whose baselines and knee front.json supplies.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; ``None`` creates a figure (pyplot).
    baselines : mapping of str to sequence of float, optional
        Objective values (SI units, one per objective) of designs to mark, by name.
    knee : int, optional
        Row of the front to mark as the knee.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on: the front (line and dots), dominated and infeasible candidates
        (faint), the baselines and knee; axis labels with units.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from mounttune import QuarterCarProblem, optimize, parse_study, plot_front
    >>> study = parse_study({"variables": {"k3": {"low": 1e4, "high": 1e5}, "c3": {"low": 100.0, "high": 3000.0}}})
    >>> front = optimize(QuarterCarProblem(study), "grid", {"points": 10})
    >>> ax = Figure().subplots()
    >>> plot_front(front, ax=ax) is ax, ax.get_xlabel()
    (True, 'RMS contact_force (N)')
    """
    if isinstance(result, Results):
        front = result.front
        if baselines is None:
            rows = result.data.get("baselines") or {}
            baselines = {name: [float(entry.get(o, np.nan)) for o in front.objectives] for name, entry in rows.items()}
        if knee is None and isinstance(result.data.get("knee"), dict):
            knee = int(result.data["knee"]["index"])
    else:
        front = result
    as_arrays = {k: np.asarray(v, dtype=float) for k, v in (baselines or {}).items()}
    return _draw_front(front, as_arrays, ax=_axes(ax), knee=knee)


def plot_response(
    response: _Response,
    output: str | None = None,
    ax: Any = None,
    labels: Sequence[str] | None = None,
) -> Any:
    """Plot one output's steady-state amplitude against frequency, one line per design of the batch.

    Parameters
    ----------
    response : FrequencyResponse
        A sine-road sweep (:func:`mounttune.frequency_response`), for one design or a batch.
    output : str, optional
        The output to plot (default: the response's first).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; ``None`` creates a figure (pyplot).
    labels : sequence of str, optional
        One legend label per design (default: ``design 0``, ``design 1``, ...; none for one design).

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on: amplitude (unit of the output) against road frequency (Hz).

    Examples
    --------
    >>> import numpy as np
    >>> from matplotlib.figure import Figure
    >>> from mounttune import frequency_response, plot_response, preset
    >>> fr = frequency_response(preset("seed-low", "suspended", k3=np.array([2e4, 5e4])), outputs=["contact_force"])
    >>> ax = plot_response(fr, ax=Figure().subplots())
    >>> len(ax.lines), ax.get_ylabel()
    (2, 'contact_force amplitude (N)')
    """
    name = output if output is not None else next(iter(response.amplitude))
    if name not in response.amplitude:
        raise InputError("output", name, "be an output of this response: " + ", ".join(response.amplitude))
    amp = np.asarray(response.amplitude[name], dtype=float)
    freqs = np.asarray(response.freqs_hz, dtype=float)
    lines = amp.reshape(-1, freqs.size)
    if labels is not None and len(labels) != lines.shape[0]:
        raise InputError("labels", f"{len(labels)} labels", f"give one label per design ({lines.shape[0]})")
    ax = _axes(ax)
    for i, row in enumerate(lines):
        label = labels[i] if labels is not None else (f"design {i}" if lines.shape[0] > 1 else None)
        ax.plot(freqs, row, label=label)
    ax.set_title(title_of(name), fontsize=9)
    ax.set_xlabel("road frequency (Hz)")
    ax.set_ylabel(f"{name} amplitude ({response.units[name]})")
    ax.grid(True, alpha=0.3)
    if labels is not None or lines.shape[0] > 1:
        ax.legend(fontsize=8)
    return ax
