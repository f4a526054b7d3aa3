"""Figures of the HTML reports, written as inline SVG from the data (:mod:`mounttune.report.svg`).

Each function draws already computed arrays and returns ``(svg, data)``: one ``<svg>`` element
(``role="img"``, a ``<title>``, a ``viewBox``; text kept as text at 12–13 px; ids prefixed per
figure so that several SVGs share one page; dense candidate clouds as one embedded PNG) and
``data``, the numbers it plots (SI units) for the report's JSON block, so tests check figures on
their data. Legends sit outside the data rectangles; the chosen designs and the baselines are
named in the figure itself (callouts with leader lines). No matplotlib: a report's figures cost
milliseconds.
"""

from __future__ import annotations

import math
import re
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..optimizers.front import Front
from ..review.design_space import DesignSpace
from ..review.methods import is_rms
from ..review.numbers import display_unit
from ..units import describe, unit_of
from ..units import title as title_of
from .contours import contour_lines
from .svg import FONT, SMALL, Axes, Canvas, LegendEntry, marker_path, nice_ticks, num, padded, png_data_uri, tick_text

__all__ = [
    "BASELINE_COLOURS", "CHOSEN_COLOURS", "axis_label", "design_space_figure", "front_svg_file", "pairs_figure", "pareto_figure",
    "response_figure", "trace_figure", "variable_label",
]

# colour-blind-safe (Okabe–Ito and Tol) hues: chosen designs warm, baselines cool
CHOSEN_COLOURS = ("#d55e00", "#cc79a7", "#e69f00", "#882255", "#aa4499")
BASELINE_COLOURS = ("#0072b2", "#009e73", "#56b4e9", "#117733", "#999933")
BASELINE_MARKERS = ("square", "diamond", "triangle", "triangle-down", "plus")
FRONT = "#111111"
LIMIT = "#1f77b4"  # the captions call it blue
SEMI = "#c0209a"  # magenta
INFEASIBLE = "#d62728"
DOMINATED = "#8c8c8c"
CONSTRAINT_COLOURS = ("#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf")
WIDTH = 960.0
ZOOM_REACH = 3.0  # an extra item (baseline, band, limit) enters the zoomed axes if they grow at most this much


def _ref(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def axis_label(name: str, statistic: str = "RMS") -> str:
    """A named quantity with its unit for an axis: ``RMS contact-force fluctuation, tyre spring (N)``
    (title from :mod:`mounttune.units`; ``statistic`` prefixed, none for a derived metric)."""
    text = title_of(name)
    unit = unit_of(name)
    unit = "" if unit in ("", "–") else unit
    if text == name:  # unknown to the units table: the name itself
        return f"{name} ({unit})" if unit else name
    text = re.sub(r" \(([^()]*)\)", r", \1", text)
    if statistic:
        text = f"{statistic} {text[0].lower() + text[1:] if len(text) > 1 and text[1].islower() else text}"
    return f"{text} ({unit})" if unit else text


def variable_label(name: str) -> tuple[str, float]:
    """(axis label in the display unit, factor SI → display) of a design variable: ``k3, motor mount
    stiffness (kN/m)``."""
    full = describe(name)
    unit = unit_of(name)
    shown, factor = display_unit(unit)
    text = full.rsplit(" (", 1)[0] if full.endswith(")") else full
    text = text.replace(", suspended motor only", "")
    return f"{name}, {text} ({shown})" if shown else f"{name}, {text}", factor


def _legend_height(n: int, columns: int = 1) -> float:
    return (-(-n // columns)) * SMALL * 1.45 + 24


# ----- Pareto front ------------------------------------------------------------------------------
def _box(points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    P = points[np.all(np.isfinite(points), axis=1)]
    return P.min(axis=0), P.max(axis=0)


def _zoom(core: NDArray[np.float64], extras: Sequence[NDArray[np.float64]]) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axes limits around the ``core`` points (the front), grown by each extra group of points
    (tolerance bands, baselines, the limit curve under the front) that keeps both spans within
    :data:`ZOOM_REACH` times the core's; padded."""
    lo, hi = _box(core)
    span = np.maximum(hi - lo, np.maximum(np.abs(hi), 1e-12) * 1e-4)  # a single design still gets axes
    mid = (lo + hi) / 2
    lo, hi = np.minimum(lo, mid - span / 2), np.maximum(hi, mid + span / 2)
    for pts in extras:
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if not len(pts):
            continue
        nlo, nhi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
        if np.all(nhi - nlo <= ZOOM_REACH * span):
            lo, hi = nlo, nhi
    x = padded(float(lo[0]), float(hi[0]), pad=0.08)
    y = padded(float(lo[1]), float(hi[1]), pad=0.08)
    return x, y


def front_svg_file(front: Front, baselines: Mapping[str, Sequence[float]], reference_point: Sequence[float] | None,
                   knee: int | None) -> str:
    """``pareto.svg`` of a results folder: the report's front figure (:func:`pareto_figure`) as a file.

    The knee (front row ``knee``) is the one chosen design drawn; ``baselines`` maps a name to its
    objective values (SI units); non-finite values are left out as in the report. Returns the
    document text (XML prologue and one ``<svg>`` element with its title; no external resources).
    """
    labels = {o: axis_label(o, "RMS" if is_rms(o) else "") for o in front.objectives}
    base = {k: [float(x) for x in v] for k, v in baselines.items()}
    svg, _ = pareto_figure(front, labels, base, {} if knee is None else {"knee": knee}, {}, reference_point)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + svg + "\n"


def pareto_figure(
    front: Front,
    labels: Mapping[str, str],
    baselines: Mapping[str, Sequence[float]],
    chosen: Mapping[str, int],
    bands: Mapping[str, tuple[Sequence[float], Sequence[float]]],
    reference_point: Sequence[float] | None,
    limit: Sequence[Sequence[float]] | None = None,
    max_candidates: int = 4000,
    semi_active: tuple[Sequence[Sequence[float]], Sequence[Sequence[float]], str] | None = None,
    overlay: tuple[str, Sequence[Sequence[float]]] | None = None,
) -> tuple[str, dict[str, Any]]:
    """The front of the first two objectives, zoomed on it, with the chosen designs and baselines
    named, and a full-range context panel with the candidates.

    ``chosen`` maps a label to a front row; ``bands`` maps a label to the (low, high) objective
    values over its tolerance box, drawn as a shaded rectangle; ``limit`` (k, 2) the active limit
    front's points, drawn as a line (its data under ``"limit"``); ``semi_active`` the semi-active
    front's points (k, 2), their 1σ errors (k, 2) and a tag saying how they were simulated, drawn as
    open circles with ±1σ error bars (its data under ``"semi_active"``: ``points``, ``errors``,
    ``bars_visible``; the key is absent without it); ``overlay`` (label, points (k, 2)) another
    front drawn as a dashed line (e.g. the k3/c3-only front under a co-design front; data under
    ``"overlay"``).

    The main panel's axes span the front and whatever else fits within :data:`ZOOM_REACH` times its
    extent (``data["zoom"]``); a baseline outside is marked at the panel's edge and named "off
    scale". Dominated and infeasible candidates are drawn in the context panel only (at most
    ``max_candidates`` of each, a seeded sample; the counts under ``"candidates"``).
    """
    i, j = 0, 1
    F = np.asarray(front.F[:, [i, j]], dtype=float)
    B = {k: np.asarray([v[i], v[j]], dtype=float) for k, v in baselines.items()}
    L = None if limit is None else np.asarray(limit, dtype=float)[:, [i, j]]
    if L is not None:
        L = L[np.argsort(L[:, 0])]
    band_pts = [np.array([[lo[i], lo[j]], [hi[i], hi[j]]], dtype=float) for lo, hi in bands.values()]
    extras: list[NDArray[np.float64]] = band_pts[:]
    if L is not None and len(F):
        inside = L[(L[:, 0] >= F[:, 0].min()) & (L[:, 0] <= F[:, 0].max())]
        if len(inside):
            extras.append(inside)
    if overlay is not None and len(overlay[1]):
        extras.append(np.asarray(overlay[1], dtype=float)[:, [i, j]])
    extras += sorted((b[None, :] for b in B.values()), key=lambda p: float(np.nansum(np.abs(p[0] - F.mean(axis=0)) / np.ptp(F, axis=0).clip(1e-12))))
    xlim, ylim = _zoom(F, extras)

    cand = front.candidates
    rng = np.random.default_rng(0)
    counts: dict[str, dict[str, int]] = {}
    layers = []
    for name, idx, colour, alpha in (("infeasible", front.infeasible_candidates(), INFEASIBLE, 0.25),
                                     ("dominated", front.dominated_candidates(), DOMINATED, 0.35)):
        total = int(idx.size)
        idx = idx[np.all(np.isfinite(cand.F[idx][:, [i, j]]), axis=1)] if idx.size else idx
        if idx.size > max_candidates:
            idx = np.sort(rng.choice(idx, max_candidates, replace=False))
        counts[name] = {"total": total, "shown": int(idx.size)}
        if idx.size:
            layers.append((cand.F[idx, i], cand.F[idx, j], colour, alpha, name))

    c = Canvas(WIDTH, 600.0, "pareto", f"Pareto front: {labels[front.objectives[i]]} against {labels[front.objectives[j]]}",
               "The front zoomed on its designs with the chosen designs and the baselines named; a context panel shows "
               "every candidate evaluated.")
    ax = c.axes(92, 30, 548, 470, xlim, ylim, xlabel=labels[front.objectives[i]], ylabel=labels[front.objectives[j]],
                title="Pareto front (zoomed)")
    legend: list[LegendEntry] = []
    # tolerance bands first (under everything)
    wide = 0
    for k, (name, (lo, hi)) in enumerate(bands.items()):
        colour = CHOSEN_COLOURS[list(chosen).index(name) % 5] if name in chosen else "#999"
        fits = xlim[0] <= lo[i] and hi[i] <= xlim[1] and ylim[0] <= lo[j] and hi[j] <= ylim[1]
        wide += not fits
        # a range wider than the zoomed axes would shade the whole panel: outlined here, shaded in the context panel
        ax.rect(lo[i], lo[j], hi[i], hi[j], colour, opacity=0.16 if fits else 0.0, stroke=colour, width=1.2 if not fits else 0.8,
                dash="3 2", title=f"{name}: objectives over its tolerance box")
    if bands:
        legend.append(LegendEntry("range over the tolerance box (shaded)" + (
            f"; {wide} of them wider than the zoomed axes, shaded in the context panel" if wide else ""),
            colour="#999", patch=True, opacity=0.3, stroke="#777"))
    if overlay is not None:
        O = np.asarray(overlay[1], dtype=float)[:, [i, j]]
        O = O[np.argsort(O[:, 0])]
        ax.line(O[:, 0], O[:, 1], colour="#555", width=1.6, dash="6 4")
        legend.append(LegendEntry(f"{overlay[0]} ({len(O)} designs)", colour="#555", width=1.6, dash="6 4"))
    if L is not None:
        ax.line(L[:, 0], L[:, 1], colour=LIMIT, width=2.2)
        seen = bool(np.any((L[:, 0] >= xlim[0]) & (L[:, 0] <= xlim[1]) & (L[:, 1] >= ylim[0]) & (L[:, 1] <= ylim[1])))
        legend.append(LegendEntry(f"active limit (exact LQ, {len(L)} points)" + ("" if seen else "; beyond the zoomed axes, see the context panel"),
                                  colour=LIMIT, width=2.2))
    ax.line(F[:, 0], F[:, 1], colour=FRONT, width=1.2)
    front_px = ax.markers(F[:, 0], F[:, 1], "circle", 2.2, FRONT, FRONT, 0.5)
    legend.insert(0, LegendEntry(f"Pareto front ({len(front)} designs)", colour=FRONT, width=1.2, marker="circle", fill=FRONT))
    semi_data: dict[str, Any] | None = None
    if semi_active is not None:
        S, E = np.asarray(semi_active[0], dtype=float)[:, [i, j]], np.asarray(semi_active[1], dtype=float)[:, [i, j]]
        half = ax.error_bars(S[:, 0], S[:, 1], E[:, 0], E[:, 1], colour=SEMI, width=1.2)
        ax.markers(S[:, 0], S[:, 1], "circle", 4.0, "none", SEMI, 1.5)
        visible = int(np.count_nonzero(half > 4.0 + 1.0))
        note = ("" if visible == len(S) else "; ±1σ bars smaller than the markers" if visible == 0
                else f"; ±1σ bars of {len(S) - visible} of them smaller than the markers")
        legend.append(LegendEntry(f"semi-active (simulated ±1σ, {len(S)} pts{note})", colour=SEMI, marker="circle", fill="#fff", stroke=SEMI))
        semi_data = {"points": [[float(p[i]), float(p[j])] for p in semi_active[0]],
                     "errors": [[float(e[i]), float(e[j])] for e in semi_active[1]], "how": semi_active[2],
                     "bars_visible": visible}
    if reference_point is not None and np.all(np.isfinite([reference_point[i], reference_point[j]])):
        ax.markers([reference_point[i]], [reference_point[j]], "cross", 5.0, "#000", "none", 0.0)
        legend.append(LegendEntry("hypervolume reference", marker="cross", fill="#000", stroke="none"))
    callouts: list[str] = []
    pending: list[tuple[float, float, str, float]] = []  # callouts placed once every marker is drawn
    for k, (name, f) in enumerate(B.items()):
        colour, shape = BASELINE_COLOURS[k % 5], BASELINE_MARKERS[k % 5]
        legend.append(LegendEntry(f"baseline: {name}", marker=shape, fill=colour, stroke="#000"))
        if not np.all(np.isfinite(f)):
            continue
        inside = xlim[0] <= f[0] <= xlim[1] and ylim[0] <= f[1] <= ylim[1]
        if inside:
            (px, py), = ax.markers([f[0]], [f[1]], shape, 5.5, colour, "#000", 1.0)
            pending.append((px, py, name, 6.0))
        else:
            gx, gy = ax.px([min(max(f[0], xlim[0]), xlim[1])], [min(max(f[1], ylim[0]), ylim[1])])
            px = min(max(float(gx[0]), ax.x + 8), ax.x + ax.w - 8)
            py = min(max(float(gy[0]), ax.y + 8), ax.y + ax.h - 8)
            ax.over.append(f'<g opacity="0.9">{_marker(shape, px, py, 5.0, colour)}</g>')
            ax.occupied.append((px - 6, py - 6, px + 6, py + 6))
            pending.append((px, py, f"{name} (off scale)", 6.0))
        callouts.append(name)
    for k, (name, row) in enumerate(chosen.items()):
        colour = CHOSEN_COLOURS[k % 5]
        (px, py), = ax.markers([F[row, 0]], [F[row, 1]], "star", 7.5, colour, "#000", 0.8, clip=False)
        pending.insert(k, (px, py, name, 9.0))
        legend.insert(1 + k, LegendEntry(name, marker="star", fill=colour, stroke="#000"))
        callouts.append(name)
    for px, py, text, r in pending:
        ax.callout(px, py, text, colour="#000", avoid=front_px, r=r)

    # context panel: everything, the zoomed region framed
    allpts = [F] + [b[None, :] for b in B.values()] + band_pts + ([L] if L is not None else [])
    cand_pts = [np.column_stack([lay[0], lay[1]]) for lay in layers]
    q = [np.nanpercentile(p, [1, 99], axis=0) for p in cand_pts if len(p)]
    lo = np.nanmin(np.vstack([_box(p)[0] for p in allpts if np.any(np.all(np.isfinite(p), axis=1))] + [r[0] for r in q]), axis=0)
    hi = np.nanmax(np.vstack([_box(p)[1] for p in allpts if np.any(np.all(np.isfinite(p), axis=1))] + [r[1] for r in q]), axis=0)
    lo, hi = np.minimum(lo, [xlim[0], ylim[0]]), np.maximum(hi, [xlim[1], ylim[1]])
    cx_ = padded(float(lo[0]), float(hi[0]), pad=0.04)
    cy_ = padded(float(lo[1]), float(hi[1]), pad=0.04)
    cax = c.axes(735, 30, 205, 165, cx_, cy_, title="Full range (context)")
    if layers:
        cax.raster([(lay[0], lay[1], lay[2], lay[3]) for lay in layers])
    if L is not None:
        cax.line(L[:, 0], L[:, 1], colour=LIMIT, width=1.5)
    for name, (lo_, hi_) in bands.items():
        colour = CHOSEN_COLOURS[list(chosen).index(name) % 5] if name in chosen else "#999"
        cax.rect(lo_[i], lo_[j], hi_[i], hi_[j], colour, opacity=0.25)
    cax.line(F[:, 0], F[:, 1], colour=FRONT, width=1.5)
    for k, f in enumerate(B.values()):
        cax.markers([f[0]], [f[1]], BASELINE_MARKERS[k % 5], 3.5, BASELINE_COLOURS[k % 5], "#000", 0.7)
    cax.rect(xlim[0], ylim[0], xlim[1], ylim[1], "none", opacity=0.0, stroke="#000", width=1.2, dash="4 3",
             title="the zoomed panel's region")
    for name, idx_colour in (("dominated", DOMINATED), ("infeasible", INFEASIBLE)):
        if counts[name]["shown"]:
            legend.append(LegendEntry(f"{name} candidates, context panel ({counts[name]['shown']} of {counts[name]['total']})",
                                      marker="circle", fill=idx_colour, stroke="none"))
    legend.append(LegendEntry("zoomed region (context panel)", colour="#000", width=1.2, dash="4 3"))
    c.height = max(560.0, c.legend(legend, 690, 250, 262) + 10)

    data = {
        "objectives": list(front.objectives[:2]),
        "front": front.F[:, [i, j]].tolist(),
        "baselines": {k: [_ref(v[i]), _ref(v[j])] for k, v in baselines.items()},
        "chosen": {k: front.F[r, [i, j]].tolist() for k, r in chosen.items()},
        "bands": {k: {"low": [lo_[i], lo_[j]], "high": [hi_[i], hi_[j]]} for k, (lo_, hi_) in bands.items()},
        "reference_point": None if reference_point is None else [reference_point[i], reference_point[j]],
        "candidates": counts,
        "limit": None if limit is None else [[float(p[i]), float(p[j])] for p in limit],
        "zoom": {"x": list(xlim), "y": list(ylim)},
        "callouts": callouts,
    }
    if semi_data is not None:
        data["semi_active"] = semi_data
    if overlay is not None:
        data["overlay"] = {"label": overlay[0], "points": [[float(p[i]), float(p[j])] for p in overlay[1]]}
    return c.svg(), data


def _marker(shape: str, x: float, y: float, r: float, colour: str) -> str:
    return marker_path(shape, x, y, r) + f' fill="{colour}" stroke="#000" stroke-width="1"/>'


# ----- every pair of objectives ------------------------------------------------------------------
def pairs_figure(front: Front, labels: Mapping[str, str]) -> tuple[str, dict[str, Any]]:
    """Every pair of objectives of a front with three or more: one panel per pair, all front points.

    Data: ``{"pairs": [{"objectives": [a, b], "points": [[Fa, Fb], …]}, …]}`` in front row order.
    """
    m = front.F.shape[1]
    pairs = [(a, b) for a in range(m) for b in range(a + 1, m)]
    cols = 2 if len(pairs) <= 4 else 3
    rows = -(-len(pairs) // cols)
    pw, ph = (WIDTH - 40) / cols, 330.0
    c = Canvas(WIDTH, rows * ph + 10, "pareto-pairs", f"Pareto front: every pair of its {m} objectives")
    for k, (a, b) in enumerate(pairs):
        x0, y0 = 20 + (k % cols) * pw, 30 + (k // cols) * ph
        P = front.F[:, [a, b]]
        ax = c.axes(x0 + 86, y0, pw - 110, ph - 90, padded(*_finite_range(P[:, 0]), pad=0.06), padded(*_finite_range(P[:, 1]), pad=0.06),
                    xlabel=labels[front.objectives[a]], ylabel=labels[front.objectives[b]])
        ax.markers(P[:, 0], P[:, 1], "circle", 2.6, FRONT, FRONT, 0.5)
    data = {"pairs": [{"objectives": [front.objectives[a], front.objectives[b]], "points": front.F[:, [a, b]].tolist()} for a, b in pairs]}
    return c.svg(), data


def _finite_range(v: Any) -> tuple[float, float]:
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    return (float(v.min()), float(v.max())) if v.size else (0.0, 1.0)


# ----- frequency responses -----------------------------------------------------------------------
def _styles(items: Sequence[Mapping[str, Any]]) -> list[tuple[str, str]]:
    """(colour, dash) per curve: chosen designs solid in warm colours, baselines dashed in cool ones."""
    out, ck, bk = [], 0, 0
    for it in items:
        if it["kind"] == "chosen":
            out.append((CHOSEN_COLOURS[ck % 5], "")); ck += 1
        else:
            out.append((BASELINE_COLOURS[bk % 5], "6 3")); bk += 1
    return out


def response_figure(
    freqs_hz: np.ndarray,
    outputs: Sequence[str],
    labels: Mapping[str, str],
    curves: Sequence[dict[str, Any]],
) -> tuple[str, dict[str, Any]]:
    """Frequency-response overlays: one panel per output (log frequency axis), a line per curve,
    its band if given; the legend below the panels.

    Each curve is ``{"label", "kind": "chosen" | "baseline", "amplitude": {output: (F,)},
    "band": {output: ((F,), (F,))} (optional)}``.
    """
    n = len(outputs)
    cols = 2 if n > 1 else 1
    rows = -(-n // cols)
    pw, ph = (WIDTH - 20) / cols, 280.0
    styles = _styles(curves)
    entries = [LegendEntry(cv["label"] + (" (shaded: tolerance box)" if cv.get("band") else ""), colour=col, width=2.0, dash=dash)
               for cv, (col, dash) in zip(curves, styles)]
    leg_cols = 3 if len(entries) > 3 else max(1, len(entries))
    height = 20 + rows * ph + _legend_height(len(entries), leg_cols)
    c = Canvas(WIDTH, height, "frf", "Frequency responses: " + ", ".join(labels[o] for o in outputs))
    f = np.asarray(freqs_hz, dtype=float)
    for p, out in enumerate(outputs):
        x0, y0 = 10 + (p % cols) * pw, 30 + (p // cols) * ph
        top = 0.0
        for cv in curves:
            if out in cv["amplitude"]:
                top = max(top, float(np.nanmax(cv["amplitude"][out])))
            if out in cv.get("band", {}):
                top = max(top, float(np.nanmax(cv["band"][out][1])))
        ax = c.axes(x0 + 74, y0, pw - 96, ph - 80, (float(f.min()), float(f.max())), (0.0, top * 1.05 if top > 0 else 1.0),
                    xlog=True, xlabel="road frequency (Hz)", title=labels[out])
        for cv, (col, dash) in zip(curves, styles):
            if out in cv.get("band", {}):
                lo, hi = cv["band"][out]
                ax.band(f, lo, hi, col, 0.2)
        for cv, (col, dash) in zip(curves, styles):
            if out in cv["amplitude"]:
                ax.line(f, cv["amplitude"][out], colour=col, width=1.6, dash=dash)
    c.legend(entries, 30, 20 + rows * ph - 10, WIDTH - 50, columns=leg_cols)
    data = {
        "freqs_hz": np.asarray(freqs_hz).tolist(),
        "curves": {
            cv["label"]: {
                "kind": cv["kind"],
                "amplitude": {o: np.asarray(a).tolist() for o, a in cv["amplitude"].items()},
                "band_max": {o: float(np.max(hi)) for o, (lo, hi) in cv.get("band", {}).items()},
            }
            for cv in curves
        },
    }
    return c.svg(), data


# ----- vehicle traces ----------------------------------------------------------------------------
def trace_figure(
    prefix: str,
    title: str,
    t: np.ndarray,
    window: tuple[float, float],
    outputs: Sequence[str],
    labels: Mapping[str, str],
    traces: Sequence[dict[str, Any]],
    road: np.ndarray,
    max_points: int = 800,
) -> tuple[str, dict[str, Any]]:
    """Whole-vehicle time traces in ``window`` (s): the road and one panel per output, stacked on
    one time axis; the legend below.

    Each trace is ``{"label", "kind", "trace": {output: (T,)}, "band": {output: ((T,), (T,))}}``.
    At most ``max_points`` samples are drawn (every k-th sample in the window; k is in ``data``).
    """
    inside = np.flatnonzero((t >= window[0]) & (t <= window[1]))
    step = max(1, int(np.ceil(inside.size / max_points)))
    sel = inside[::step]
    ts = t[sel]
    styles = _styles(traces)
    entries = [LegendEntry("road, front wheels", colour="#000", width=1.4), LegendEntry("road, rear wheels", colour="#777", width=1.4, dash="6 3")]
    entries += [LegendEntry(tr["label"] + (" (shaded: tolerance box)" if tr.get("band") else ""), colour=col, width=2.0, dash=dash)
                for tr, (col, dash) in zip(traces, styles)]
    ph = 150.0
    n = len(outputs) + 1
    leg_cols = 3
    height = 40 + n * ph + 40 + _legend_height(len(entries), leg_cols)
    c = Canvas(WIDTH, height, prefix, f"Whole vehicle, {title}: road and " + ", ".join(labels[o] for o in outputs))
    c.text(20, 18, title, size=FONT, weight="600")
    xlim = (float(window[0]), float(window[1]))
    for p in range(n):
        y0 = 40 + p * ph
        last = p == n - 1
        if p == 0:
            ys = [road[0][sel], road[2][sel]]
            label = "road height (m)"
        else:
            out = outputs[p - 1]
            ys = [tr["trace"][out][sel] for tr in traces if out in tr["trace"]]
            ys += [b[k][sel] for tr in traces if out in tr.get("band", {}) for b in [tr["band"][out]] for k in (0, 1)]
            label = labels[out]
        lo, hi = _finite_range(np.concatenate(ys)) if ys else (0.0, 1.0)
        ax = c.axes(96, y0, WIDTH - 130, ph - 22, xlim, padded(lo, hi, pad=0.06), xlabel="time (s)" if last else "",
                    ylabel="", title=label, xticks_labels=last)
        if p == 0:
            ax.line(ts, road[0][sel], colour="#000", width=1.4)
            ax.line(ts, road[2][sel], colour="#777", width=1.4, dash="6 3")
            continue
        out = outputs[p - 1]
        for tr, (col, dash) in zip(traces, styles):
            if out in tr.get("band", {}):
                blo, bhi = tr["band"][out]
                ax.band(ts, blo[sel], bhi[sel], col, 0.2)
        for tr, (col, dash) in zip(traces, styles):
            if out in tr["trace"]:
                ax.line(ts, tr["trace"][out][sel], colour=col, width=1.4, dash=dash)
    c.legend(entries, 30, 40 + n * ph + 36, WIDTH - 50, columns=leg_cols)
    # the panel titles sit above each panel: move them right of the y tick labels' column
    data = {
        "window_s": list(window),
        "plotted_every_samples": step,
        "peak_in_window": {
            tr["label"]: {o: float(np.max(np.abs(a[inside]))) for o, a in tr["trace"].items()} for tr in traces
        },
    }
    return c.svg(), data


# ----- the design-space map ----------------------------------------------------------------------
def _levels(values: NDArray[np.float64], count: int = 7) -> list[float]:
    """Contour levels of an objective over the map: round values between its 3rd and 97th
    percentiles, on a 1–2–5 log ladder when they span more than a factor of 3."""
    v = values[np.isfinite(values)]
    if v.size < 4:
        return []
    lo, hi = (float(x) for x in np.percentile(v, [3, 97]))
    if not hi > lo:
        return []
    if lo > 0 and hi / lo > 3:
        ladder = [m * 10.0**e for e in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1) for m in (1, 2, 5)]
        lv = [x for x in ladder if lo <= x <= hi]
        if len(lv) >= 3:
            return lv
        ladder = [m * 10.0**e for e in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1) for m in (1, 1.5, 2, 3, 5, 7)]
        return [float(f"{x:.3g}") for x in ladder if lo <= x <= hi]
    return [x for x in nice_ticks(lo, hi, count) if lo <= x <= hi]


def _grid_coord(a: NDArray[np.float64], log: bool) -> NDArray[np.float64]:
    return np.log10(a) if log else a


def _level_text(level: float, levels: Sequence[float]) -> str:
    """A contour label with the digits that tell the levels apart."""
    step = min((b - a for a, b in zip(levels, levels[1:]) if b > a), default=None)
    return tick_text(level, step if step is not None and all(abs(b - a - step) < 1e-9 * abs(b) for a, b in zip(levels, levels[1:])) else None)


def _short(v: float) -> str:
    return f"{v:.3g}"


def design_space_figure(
    space: DesignSpace,
    front: Front,
    chosen: Mapping[str, int],
    tolerance: Mapping[str, float],
    labels: Mapping[str, str],
    constraint_text: Mapping[str, str] | None = None,
    baselines: Mapping[str, Mapping[str, float | None]] | None = None,
) -> tuple[str, dict[str, Any]]:
    """The design-space map: one panel per objective over the two mapped variables, with contours
    of the objective, the boundary ``C = limit`` of every constraint (the infeasible side shaded),
    the front designs, the chosen designs with their tolerance boxes and the baselines that have
    values of both variables.

    ``chosen`` maps a label to a front row; ``tolerance`` the relative tolerance per variable
    (the box is x·(1 ± t)); ``labels`` the objectives' axis labels; ``constraint_text`` a short
    description per constraint for the legend; ``baselines`` each baseline's variable values (None
    where it has none: it is left out).
    """
    va, vb = space.variables
    (la, fa), (lb, fb) = variable_label(va), variable_label(vb)
    xa, xb = space.axes[0] * fa, space.axes[1] * fb
    ga, gb = _grid_coord(space.axes[0], space.log[0]), _grid_coord(space.axes[1], space.log[1])
    m = len(space.objectives)
    cols = 2 if m > 1 else 1
    rows = -(-m // cols)
    pw, ph = (WIDTH - 20) / cols, 440.0
    iva, ivb = list(front.variables).index(va), list(front.variables).index(vb)
    PX = front.X[:, [iva, ivb]] * np.array([fa, fb])
    cons = list(space.constraints)
    feas = space.feasible
    # the infeasible side: max over constraints of C/limit − 1 (> 0 breaks one), bilinear between nodes
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(np.isnan(space.C), -np.inf, space.C / space.limits - 1.0)
    g = np.max(ratio, axis=-1) if cons else np.full(space.F.shape[:2], -1.0)
    g = np.where(np.all(np.isfinite(space.F), axis=-1), g, 1.0)
    entries = [LegendEntry("front designs", marker="circle", fill=FRONT, stroke="none"),
               LegendEntry("infeasible (a constraint broken; shaded)", colour="#9a9a9a", patch=True, opacity=0.35, stroke="none"),
               LegendEntry("objective contours (value labelled)", colour="#4d4d4d", width=1.0)]
    boundaries = {cn: contour_lines(ga, gb, space.C[:, :, k], float(space.limits[k])) for k, cn in enumerate(cons)}
    for k, cn in enumerate(cons):
        text = (constraint_text or {}).get(cn, cn)
        where = "" if boundaries[cn] else (" (not reached on this map: broken everywhere)" if not np.any(ratio[:, :, k] <= 0)
                                            else " (not reached on this map)")
        entries.append(LegendEntry(f"{cn} at its limit: {text}{where}", colour=CONSTRAINT_COLOURS[k % len(CONSTRAINT_COLOURS)],
                                   width=2.2, dash="7 3"))
    for k, name in enumerate(chosen):
        entries.append(LegendEntry(f"{name} (box: its tolerance)", marker="star", fill=CHOSEN_COLOURS[k % 5], stroke="#000"))
    bl = {k: v for k, v in (baselines or {}).items() if v.get(va) is not None and v.get(vb) is not None}
    for k, name in enumerate(bl):
        entries.append(LegendEntry(f"baseline: {name}", marker=BASELINE_MARKERS[list((baselines or {})).index(name) % 5],
                                   fill=BASELINE_COLOURS[list((baselines or {})).index(name) % 5], stroke="#000"))
    leg_cols = 2
    height = 20 + rows * ph
    fixed = ", ".join(f"{k} = {_short(v)}" for k, v in space.fixed.items())
    c = Canvas(WIDTH, height, "design-space", f"Design space: {va} against {vb}, contours of "
               + ", ".join(space.objectives) + ", constraint boundaries, front and chosen designs",
               f"{len(space.axes[0])} × {len(space.axes[1])} grid" + (f"; other variables held at {fixed}" if fixed else ""))
    levels_out: dict[str, list[float]] = {}
    shades: dict[tuple[int, int], str] = {}
    boundary_out: dict[str, int] = {}
    xlim = (float(xa[0]), float(xa[-1]))
    ylim = (float(xb[0]), float(xb[-1]))
    for p, obj in enumerate(space.objectives):
        x0, y0 = 10 + (p % cols) * pw, 30 + (p // cols) * ph
        ax = c.axes(x0 + 84, y0, pw - 110, ph - 84, xlim, ylim, xlog=space.log[0], ylog=space.log[1], xlabel=la, ylabel=lb,
                    title=labels.get(obj, obj))
        # infeasible shading: an image of g > 0 (bilinear in the grid's coordinates)
        _shade(ax, ga, gb, g, shades)
        Z = space.F[:, :, p]
        lv = _levels(np.where(feas, Z, np.nan)) or _levels(Z)
        levels_out[obj] = lv
        label_boxes: list[tuple[float, float]] = []
        for level in lv:
            for line in contour_lines(ga, gb, Z, level):
                X = (10.0 ** line[:, 0] if space.log[0] else line[:, 0]) * fa
                Y = (10.0 ** line[:, 1] if space.log[1] else line[:, 1]) * fb
                ax.line(X, Y, colour="#4d4d4d", width=0.9)
                if len(line) >= 6:
                    mid = len(line) // 2
                    qx, qy = ax.px([X[mid]], [Y[mid]])
                    if all(abs(qx[0] - a) > 40 or abs(qy[0] - b) > 14 for a, b in label_boxes) and ax.contains(qx[0], qy[0], -8):
                        ax.text(float(qx[0]), float(qy[0]) + 4, _level_text(level, lv), size=SMALL, anchor="middle", colour="#333")
                        label_boxes.append((float(qx[0]), float(qy[0])))
        for k, cn in enumerate(cons):
            boundary_out[cn] = sum(len(ln) for ln in boundaries[cn])
            for line in boundaries[cn]:
                X = (10.0 ** line[:, 0] if space.log[0] else line[:, 0]) * fa
                Y = (10.0 ** line[:, 1] if space.log[1] else line[:, 1]) * fb
                ax.line(X, Y, colour=CONSTRAINT_COLOURS[k % len(CONSTRAINT_COLOURS)], width=2.2, dash="7 3")
        front_px = ax.markers(PX[:, 0], PX[:, 1], "circle", 2.2, FRONT, "none", 0.0)
        pending: list[tuple[float, float, str, float]] = []
        for k, (name, row) in enumerate(chosen.items()):
            colour = CHOSEN_COLOURS[k % 5]
            x, y = float(front.X[row, iva]), float(front.X[row, ivb])
            ta, tb = tolerance.get(va, 0.0), tolerance.get(vb, 0.0)
            ax.rect(x * (1 - ta) * fa, y * (1 - tb) * fb, x * (1 + ta) * fa, y * (1 + tb) * fb, colour, opacity=0.12,
                    stroke=colour, width=1.5, title=f"{name}: tolerance box ±{ta:.0%} {va}, ±{tb:.0%} {vb}")
            (px, py), = ax.markers([x * fa], [y * fb], "star", 7.5, colour, "#000", 0.8, clip=False)
            pending.append((px, py, name, 9.0))
        for name, vals in bl.items():
            k = list((baselines or {})).index(name)
            x, y = float(vals[va]) * fa, float(vals[vb]) * fb  # type: ignore[arg-type]
            if xlim[0] <= x <= xlim[1] and ylim[0] <= y <= ylim[1]:
                (px, py), = ax.markers([x], [y], BASELINE_MARKERS[k % 5], 5.5, BASELINE_COLOURS[k % 5], "#000", 1.0)
                pending.append((px, py, name, 6.0))
        for px, py, text, r in pending:
            ax.callout(px, py, text, colour="#000", avoid=front_px, r=r)
    c.height = c.legend(entries, 30, 20 + rows * ph - 18, WIDTH - 50, columns=leg_cols) + 10
    data = {
        "variables": [va, vb],
        "axes": {va: space.axes[0].tolist(), vb: space.axes[1].tolist()},
        "log": list(space.log),
        "fixed": dict(space.fixed),
        "influence": dict(space.influence),
        "objectives": list(space.objectives),
        "levels": levels_out,
        "constraints": {cn: {"limit": float(space.limits[k]), "boundary_points": boundary_out.get(cn, 0)} for k, cn in enumerate(cons)},
        "feasible_fraction": float(np.mean(feas)),
        "front": front.X[:, [iva, ivb]].tolist(),
        "chosen": {k: front.X[r, [iva, ivb]].tolist() for k, r in chosen.items()},
        "boxes": {k: {"low": [float(front.X[r, iva] * (1 - tolerance.get(va, 0.0))), float(front.X[r, ivb] * (1 - tolerance.get(vb, 0.0)))],
                      "high": [float(front.X[r, iva] * (1 + tolerance.get(va, 0.0))), float(front.X[r, ivb] * (1 + tolerance.get(vb, 0.0)))]}
                  for k, r in chosen.items()},
        "baselines": {k: [float(v[va]), float(v[vb])] for k, v in bl.items()},  # type: ignore[arg-type]
    }
    return c.svg(), data


def _shade(ax: Axes, ga: NDArray[np.float64], gb: NDArray[np.float64], g: NDArray[np.float64], cache: dict[tuple[int, int], str],
           scale: int = 1) -> None:
    """Shade where ``g`` > 0 (bilinear interpolation of the grid values at every image pixel); the
    image is made once per panel size (``cache``)."""
    W, H = int(round(ax.w * scale)), int(round(ax.h * scale))
    if (W, H) in cache:
        ax.body.append(f'<image x="{num(ax.x)}" y="{num(ax.y)}" width="{num(ax.w)}" height="{num(ax.h)}" preserveAspectRatio="none" '
                       f'href="{cache[W, H]}"/>')
        return
    # pixel centres → grid coordinates (the grid is uniform in the plotted scale)
    u = (np.arange(W) + 0.5) / W * (len(ga) - 1)
    v = (1.0 - (np.arange(H) + 0.5) / H) * (len(gb) - 1)
    i0 = np.clip(np.floor(u).astype(int), 0, len(ga) - 2)
    j0 = np.clip(np.floor(v).astype(int), 0, len(gb) - 2)
    fu, fv = u - i0, v - j0
    gg = np.where(np.isfinite(g), g, 1.0)
    a = gg[j0][:, i0]
    b = gg[j0][:, i0 + 1]
    cc = gg[j0 + 1][:, i0]
    d = gg[j0 + 1][:, i0 + 1]
    val = (a * (1 - fu)[None, :] + b * fu[None, :]) * (1 - fv)[:, None] + (cc * (1 - fu)[None, :] + d * fu[None, :]) * fv[:, None]
    mask = val > 0
    rgba = np.zeros((H, W, 4), dtype=np.uint8)
    rgba[mask] = (150, 150, 150, 95)
    cache[W, H] = png_data_uri(rgba)
    ax.body.append(f'<image x="{num(ax.x)}" y="{num(ax.y)}" width="{num(ax.w)}" height="{num(ax.h)}" preserveAspectRatio="none" '
                   f'href="{cache[W, H]}"/>')

