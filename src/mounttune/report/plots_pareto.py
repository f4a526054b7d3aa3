"""Figures of Pareto fronts (matplotlib's object API, no pyplot). Functions take ``ax=None`` and return the axes.

Plotting only consumes results: a :class:`~mounttune.optimizers.front.Front` and baseline objective
values. Objectives are shown in SI units.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from ..review.methods import is_rms
from ..optimizers.front import Front
from ..units import unit_of
from .files import plain_text, save_figure

__all__ = ["plot_front", "save_front_figure"]


def _label(name: str) -> str:
    """Axis label: RMS outputs are labelled as such, derived metrics by their name (unit from the table)."""
    prefix = "RMS " if is_rms(name) else ""
    return f"{prefix}{name} ({unit_of(name)})"


def plot_front(
    front: Front,
    baselines: Mapping[str, NDArray[np.float64]] | None = None,
    ax: Any = None,
    max_candidates: int = 20000,
    knee: int | None = None,
    axes: tuple[int, int] = (0, 1),
) -> Any:
    """Front (line and dots), dominated feasible candidates (faint), infeasible (fainter), baselines.

    With one objective the front is a single point drawn against the first design variable.
    """
    if ax is None:
        ax = Figure(figsize=(6.4, 4.8)).subplots()
    i, j = axes
    cand = front.candidates
    rng = np.random.default_rng(0)
    if front.F.shape[1] < 2:
        ax.plot(cand.X[:, 0], cand.F[:, 0], ".", color="0.8", ms=2)
        ax.plot(front.X[:, 0], front.F[:, 0], "o", color="C0", label="optimum")
        ax.set_xlabel(front.variables[0])
        ax.set_ylabel(_label(front.objectives[0]))
        ax.legend()
        return ax
    dom = front.dominated_candidates()
    inf = front.infeasible_candidates()
    for idx, colour, alpha, lab in ((inf, "C3", 0.08, "infeasible"), (dom, "0.5", 0.15, "dominated")):
        if idx.size > max_candidates:
            idx = rng.choice(idx, max_candidates, replace=False)
        if idx.size:
            f = cand.F[idx]
            ok = np.all(np.isfinite(f), axis=1)
            ax.plot(f[ok, i], f[ok, j], ".", color=colour, alpha=alpha, ms=2, label=lab, rasterized=True)
    if len(front):
        ax.plot(front.F[:, i], front.F[:, j], "-o", color="C0", ms=3, lw=1.2, label=f"front ({front.provenance.optimizer})")
        if knee is not None and knee >= 0:
            ax.plot(front.F[knee, i], front.F[knee, j], "*", color="C1", ms=14, label="knee")
    markers = "sD^vP"
    for k, (name, f) in enumerate((baselines or {}).items()):
        f = np.ravel(f)
        if np.all(np.isfinite(f[[i, j]])):
            ax.plot(f[i], f[j], markers[k % len(markers)], color=f"C{k + 2}", ms=8, label=plain_text(name), mec="k")
    ax.set_xlabel(_label(front.objectives[i]))
    ax.set_ylabel(_label(front.objectives[j]))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def save_front_figure(path: str, front: Front, baselines: Mapping[str, NDArray[np.float64]] | None = None, title: str = "", knee: int | None = None) -> None:
    """Write ``plot_front`` to ``path`` (PNG, 150 dpi)."""
    fig = Figure(figsize=(6.4, 4.8))
    ax = fig.subplots()
    plot_front(front, baselines, ax=ax, knee=knee)
    if title:
        ax.set_title(plain_text(title), fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=150)
