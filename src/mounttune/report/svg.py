"""A small hand-written SVG plotting kit for the reports' figures (no matplotlib in the report path).

A :class:`Canvas` holds panels (:class:`Axes`: a data rectangle with linear or log scales, nice ticks,
grid, axis labels, clipped data) and free elements (legends, notes); :meth:`Canvas.svg` writes one
``<svg>`` element with a ``viewBox`` (it scales to the page width and prints sharp), ``role="img"``,
a ``<title>`` and an ``aria-label``. Every text is XML-escaped; the output is deterministic
(coordinates to 0.01 px, ids prefixed per figure so several figures share one page).

Sizes are in CSS pixels at 100 % zoom: the root carries ``width`` = its viewBox width, and the
fonts are :data:`FONT` (13 px) and :data:`SMALL` (12 px), so a figure no wider than the page shows
them at that size.

Dense point clouds can be drawn as an embedded PNG (:meth:`Axes.raster`), written with ``zlib``
from a numpy image: thousands of ``<circle>`` elements would make the page heavy.
"""

from __future__ import annotations

import base64
import math
import struct
import zlib
from dataclasses import dataclass, field
from typing import Any, Iterable, Sequence
from xml.sax.saxutils import escape as _escape

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Axes", "Canvas", "FONT", "LegendEntry", "SMALL", "Scale", "esc", "log_ticks", "nice_ticks", "num", "png_data_uri",
    "text_width", "tick_text",
]

FONT = 13.0  # px: axis labels, titles
SMALL = 12.0  # px: ticks, legend, callouts (the smallest text drawn)
FAMILY = 'system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif'
MARKER_SHAPES = ("circle", "square", "diamond", "triangle", "triangle-down", "plus", "star", "cross")


def esc(text: Any) -> str:
    """``text`` escaped for XML content and double-quoted attributes."""
    return _escape(str(text), {'"': "&quot;"})


def num(v: float) -> str:
    """A coordinate as text: 2 decimals, trailing zeros dropped (deterministic, compact)."""
    s = f"{float(v):.2f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def text_width(text: str, size: float = SMALL) -> float:
    """Estimated rendered width (px) of ``text`` in the sans-serif font at ``size`` px (0.56 em per
    character on average; used to place labels without overlap, not for exact layout)."""
    return 0.56 * size * len(text)


# ----- ticks ------------------------------------------------------------------------------------
def _nice_step(raw: float) -> float:
    exponent = math.floor(math.log10(raw))
    frac = raw / 10.0**exponent
    for nice in (1.0, 2.0, 2.5, 5.0, 10.0):
        if frac <= nice * (1 + 1e-9):
            return nice * 10.0**exponent
    return 10.0 ** (exponent + 1)  # pragma: no cover - frac ≤ 10 always


def nice_ticks(lo: float, hi: float, target: int = 5) -> list[float]:
    """Round tick values (1, 2, 2.5, 5 × 10ᵏ steps) inside [lo, hi], about ``target`` of them.

    >>> nice_ticks(0.0, 1.0)
    [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    >>> nice_ticks(741.2, 744.9)
    [742.0, 743.0, 744.0]
    """
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo] if math.isfinite(lo) else []
    step = _nice_step((hi - lo) / max(1, target))
    while math.floor(hi / step + 1e-9) - math.ceil(lo / step - 1e-9) + 1 < 3:  # at least three ticks
        smaller = _nice_step(step * 0.99 / 2.0)
        step = smaller if smaller < step else step / 2.0
    first = math.ceil(lo / step - 1e-9)
    last = math.floor(hi / step + 1e-9)
    # multiples of the step: k·step rounded to the step's decimals (no 0.30000000000000004)
    decimals = max(0, -math.floor(math.log10(step)) + 2)
    return [round(k * step, decimals) + 0.0 for k in range(first, last + 1)]


def log_ticks(lo: float, hi: float) -> tuple[list[float], list[float]]:
    """(labelled, minor) ticks of a log axis on [lo, hi] (lo > 0): decades, and 2 and 5 times
    them labelled too when fewer than three decades are spanned; the other integer multiples minor.

    >>> log_ticks(5e3, 5e5)[0]
    [5000.0, 10000.0, 20000.0, 50000.0, 100000.0, 200000.0, 500000.0]
    """
    e0, e1 = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
    few = math.log10(hi / lo) < 3.0
    major: list[float] = []
    minor: list[float] = []
    for e in range(e0, e1 + 1):
        for m in range(1, 10):
            v = float(f"{m}e{e}")
            if not lo * (1 - 1e-9) <= v <= hi * (1 + 1e-9):
                continue
            (major if m == 1 or (few and m in (2, 5)) else minor).append(v)
    if len(major) < 2:  # less than a decade: every multiple labelled
        major, minor = sorted(major + minor), []
    return major, minor


def tick_text(v: float, step: float | None = None) -> str:
    """A tick label: as many decimals as the tick ``step`` needs (the fewest that show ``v`` exactly
    without one), thousands grouped with a thin space (``20 000``), ``m×10ⁿ`` outside 1e-4 … 1e7; the
    minus sign is U+2212.

    >>> tick_text(20000.0), tick_text(0.25, 0.05), tick_text(-1.5, 0.5), tick_text(2e-6)
    ('20\u2009000', '0.25', '−1.5', '2×10⁻⁶')
    """
    if v == 0:
        return "0"
    a = abs(v)
    if a < 1e-4 or a >= 1e7:
        m, e = f"{a:.2e}".split("e")
        text = f"{m.rstrip('0').rstrip('.')}×10{_superscript(int(e))}"
    else:
        if step is not None and step > 0:
            decimals = max(0, -math.floor(math.log10(step) + 1e-9))
            if abs(round(step, decimals) - step) > 1e-9 * step:
                decimals += 1
        else:
            decimals = next(d for d in range(10) if d == 9 or abs(round(a, d) - a) <= 1e-9 * a)
        text = f"{a:,.{decimals}f}".replace(",", "\u2009")
    return ("−" if v < 0 else "") + text


def _superscript(e: int) -> str:
    return str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))


# ----- scales -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scale:
    """Data interval [lo, hi] mapped onto pixels [p0, p1] (p1 < p0 for a y axis), linear or log."""

    lo: float
    hi: float
    p0: float
    p1: float
    log: bool = False

    def __call__(self, v: ArrayLike) -> NDArray[np.float64]:
        v = np.asarray(v, dtype=float)
        if self.log:
            with np.errstate(divide="ignore", invalid="ignore"):
                u = (np.log10(v) - math.log10(self.lo)) / (math.log10(self.hi) - math.log10(self.lo))
        else:
            u = (v - self.lo) / (self.hi - self.lo)
        return np.asarray(self.p0 + u * (self.p1 - self.p0), dtype=float)

    def ticks(self, target: int = 5) -> tuple[list[float], list[float], float | None]:
        """(labelled ticks, minor ticks, linear step or None)."""
        if self.log:
            major, minor = log_ticks(self.lo, self.hi)
            return major, minor, None
        t = nice_ticks(self.lo, self.hi, target)
        return t, [], (t[1] - t[0]) if len(t) > 1 else None


def padded(lo: float, hi: float, log: bool = False, pad: float = 0.06, min_rel: float = 1e-6) -> tuple[float, float]:
    """[lo, hi] widened by ``pad`` of its span on each side (in log10 for a log axis); an interval
    of zero width is opened to ±max(|lo|·min_rel·…, 5 %) so that a single point still has axes."""
    if log:
        a, b = math.log10(lo), math.log10(hi)
        if b - a < 1e-9:
            a, b = a - 0.05, b + 0.05
        d = (b - a) * pad
        return 10.0 ** (a - d), 10.0 ** (b + d)
    if hi - lo <= max(abs(lo), abs(hi)) * min_rel:
        half = max(abs(lo) * 0.05, 1e-12)
        lo, hi = lo - half, hi + half
    d = (hi - lo) * pad
    return lo - d, hi + d


# ----- elements ---------------------------------------------------------------------------------
def _points(xs: Iterable[float], ys: Iterable[float]) -> str:
    """``x,y x,y …`` to 0.1 px (one C-level format call: figures draw thousands of points; 0.1 px of a
    960-px-wide figure is 0.03 mm on an A4 page)."""
    xy = np.column_stack([np.asarray(list(xs) if not isinstance(xs, np.ndarray) else xs, dtype=float),
                          np.asarray(list(ys) if not isinstance(ys, np.ndarray) else ys, dtype=float)])
    if not len(xy):
        return ""
    return ("%.1f,%.1f " * len(xy) % tuple(xy.ravel().tolist()))[:-1]


def marker_path(shape: str, x: float, y: float, r: float) -> str:
    """An SVG element of marker ``shape`` (see :data:`MARKER_SHAPES`) of radius ``r`` at (x, y),
    without style attributes (the caller appends them before the closing ``/>``)."""
    if shape == "circle":
        return f'<circle cx="{num(x)}" cy="{num(y)}" r="{num(r)}"'
    if shape == "square":
        s = r * 0.9
        return f'<rect x="{num(x - s)}" y="{num(y - s)}" width="{num(2 * s)}" height="{num(2 * s)}"'
    if shape == "diamond":
        p = [(x, y - r * 1.2), (x + r, y), (x, y + r * 1.2), (x - r, y)]
    elif shape == "triangle":
        p = [(x, y - r * 1.15), (x + r, y + r * 0.8), (x - r, y + r * 0.8)]
    elif shape == "triangle-down":
        p = [(x, y + r * 1.15), (x + r, y - r * 0.8), (x - r, y - r * 0.8)]
    elif shape in ("plus", "cross"):
        w = r * 0.38
        base = [(-w, -r), (w, -r), (w, -w), (r, -w), (r, w), (w, w), (w, r), (-w, r), (-w, w), (-r, w), (-r, -w), (-w, -w)]
        if shape == "cross":
            c = math.sqrt(0.5)
            base = [((a - b) * c, (a + b) * c) for a, b in base]
        p = [(x + a, y + b) for a, b in base]
    elif shape == "star":
        p = []
        for k in range(10):
            rr = r * 1.25 if k % 2 == 0 else r * 0.52
            ang = math.pi / 2 + k * math.pi / 5
            p.append((x + rr * math.cos(ang), y - rr * math.sin(ang)))
    else:
        raise ValueError(f"unknown marker shape {shape!r}")
    return f'<polygon points="{_points([a for a, _ in p], [b for _, b in p])}"'


@dataclass
class LegendEntry:
    """One legend row: its ``label`` and a sample glyph — a line (``colour``, ``width``, ``dash``),
    a marker (``marker`` shape, ``fill``, ``stroke``) or a shaded patch (``patch`` = True)."""

    label: str
    colour: str = "#000"
    width: float = 0.0
    dash: str = ""
    marker: str = ""
    fill: str = ""
    stroke: str = "#000"
    patch: bool = False
    opacity: float = 1.0


def _style(stroke: str | None = None, width: float | None = None, fill: str | None = "none", dash: str = "",
           opacity: float = 1.0, fill_opacity: float | None = None) -> str:
    parts = []
    if stroke is not None:
        parts.append(f'stroke="{esc(stroke)}"')
    if width is not None:
        parts.append(f'stroke-width="{num(width)}"')
    if fill is not None:
        parts.append(f'fill="{esc(fill)}"')
    if dash:
        parts.append(f'stroke-dasharray="{esc(dash)}"')
    if opacity != 1.0:
        parts.append(f'opacity="{num(opacity)}"')
    if fill_opacity is not None:
        parts.append(f'fill-opacity="{fill_opacity:.3g}"')
    return " ".join(parts)


def png_data_uri(rgba: NDArray[np.uint8]) -> str:
    """A ``data:image/png;base64,…`` URI of an (h, w, 4) uint8 image (PNG written here: zlib, no
    filter; deterministic)."""
    h, w, _ = rgba.shape
    raw = b"".join(b"\x00" + rgba[row].tobytes() for row in range(h))

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _hex_rgb(colour: str) -> tuple[int, int, int]:
    c = colour.lstrip("#")
    if len(c) == 3:
        c = "".join(ch * 2 for ch in c)
    return int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)


@dataclass
class Axes:
    """A panel: the data rectangle (``x``, ``y``, ``w``, ``h`` in px of the canvas) and its scales.

    Data elements are clipped to the rectangle; :meth:`frame` draws grid, ticks and labels (called
    by :meth:`Canvas.svg`). Methods take data coordinates.
    """

    canvas: "Canvas"
    index: int
    x: float
    y: float
    w: float
    h: float
    xlim: tuple[float, float]
    ylim: tuple[float, float]
    xlog: bool = False
    ylog: bool = False
    xlabel: str = ""
    ylabel: str = ""
    title: str = ""
    xticks_labels: bool = True
    body: list[str] = field(default_factory=list)  # clipped data elements
    over: list[str] = field(default_factory=list)  # unclipped overlays (callouts, notes)
    occupied: list[tuple[float, float, float, float]] = field(default_factory=list)  # px boxes labels avoid

    @property
    def sx(self) -> Scale:
        return Scale(self.xlim[0], self.xlim[1], self.x, self.x + self.w, self.xlog)

    @property
    def sy(self) -> Scale:
        return Scale(self.ylim[0], self.ylim[1], self.y + self.h, self.y, self.ylog)

    @property
    def clip_id(self) -> str:
        return f"{self.canvas.prefix}-clip{self.index}"

    def contains(self, px: float, py: float, margin: float = 0.0) -> bool:
        return self.x - margin <= px <= self.x + self.w + margin and self.y - margin <= py <= self.y + self.h + margin

    # -- data
    def line(self, xs: ArrayLike, ys: ArrayLike, colour: str = "#000", width: float = 1.5, dash: str = "",
             opacity: float = 1.0, title: str = "") -> None:
        """A polyline through the finite points (broken at NaN/inf)."""
        X, Y = self.sx(xs), self.sy(ys)
        ok = np.isfinite(X) & np.isfinite(Y)
        # runs of finite points: split where the flag changes
        edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
        runs = [np.arange(a, b) for a, b in zip(edges[::2], edges[1::2])]
        tip = f"<title>{esc(title)}</title>" if title else ""
        for run in runs:
            if len(run) < 2:
                continue
            pts = _points(X[run], Y[run])
            self.body.append(f'<polyline points="{pts}" {_style(colour, width, "none", dash, opacity)} '
                             f'stroke-linejoin="round">{tip}</polyline>' if tip else
                             f'<polyline points="{pts}" {_style(colour, width, "none", dash, opacity)} stroke-linejoin="round"/>')

    def markers(self, xs: ArrayLike, ys: ArrayLike, shape: str = "circle", r: float = 3.0, fill: str = "#000",
                stroke: str = "#000", width: float = 1.0, opacity: float = 1.0, titles: Sequence[str] | None = None,
                clip: bool = True) -> list[tuple[float, float]]:
        """Markers at the finite points; returns their pixel positions (for callouts)."""
        X, Y = self.sx(xs), self.sy(ys)
        if shape == "circle" and titles is None and len(X) > 20:  # many plain dots: one format call
            ok = np.isfinite(X) & np.isfinite(Y)
            X, Y = X[ok], Y[ok]
            style = _style(stroke, width, fill, "", opacity)
            text = ('<circle cx="%.1f" cy="%.1f" r="' + num(r) + '" ' + style.replace("%", "%%") + "/>") * len(X)
            (self.body if clip else self.over).append(text % tuple(np.column_stack([X, Y]).ravel().tolist()))
            inside = (X >= self.x) & (X <= self.x + self.w) & (Y >= self.y) & (Y <= self.y + self.h)
            self.occupied.extend(zip((X[inside] - r - 1).tolist(), (Y[inside] - r - 1).tolist(), (X[inside] + r + 1).tolist(),
                                     (Y[inside] + r + 1).tolist()))
            return list(zip(X.tolist(), Y.tolist()))
        out = []
        for k, (px, py) in enumerate(zip(X, Y)):
            if not (np.isfinite(px) and np.isfinite(py)):
                continue
            el = marker_path(shape, px, py, r) + f" {_style(stroke, width, fill, '', opacity)}"
            tip = titles[k] if titles is not None else ""
            (self.body if clip else self.over).append(f"{el}><title>{esc(tip)}</title></{el.split()[0][1:]}>" if tip else el + "/>")
            out.append((float(px), float(py)))
            if self.contains(px, py):
                self.occupied.append((px - r - 1, py - r - 1, px + r + 1, py + r + 1))
        return out

    def error_bars(self, xs: ArrayLike, ys: ArrayLike, xerr: ArrayLike, yerr: ArrayLike, colour: str = "#000",
                   width: float = 1.2, cap: float = 3.0) -> NDArray[np.float64]:
        """±error bars (data units) with caps; returns each point's longest half-bar in px (to tell
        whether the bars show beside a marker)."""
        xs, ys = np.asarray(xs, float), np.asarray(ys, float)
        xe, ye = np.asarray(xerr, float), np.asarray(yerr, float)
        X, Y = self.sx(xs), self.sy(ys)
        X0, X1 = self.sx(xs - xe), self.sx(xs + xe)
        Y0, Y1 = self.sy(ys - ye), self.sy(ys + ye)
        parts = []
        for k in range(len(xs)):
            if not np.all(np.isfinite([X[k], Y[k], X0[k], X1[k], Y0[k], Y1[k]])):
                continue
            parts.append(f"M{num(X0[k])} {num(Y[k])}H{num(X1[k])}M{num(X[k])} {num(Y0[k])}V{num(Y1[k])}"
                         f"M{num(X0[k])} {num(Y[k] - cap)}v{num(2 * cap)}M{num(X1[k])} {num(Y[k] - cap)}v{num(2 * cap)}"
                         f"M{num(X[k] - cap)} {num(Y0[k])}h{num(2 * cap)}M{num(X[k] - cap)} {num(Y1[k])}h{num(2 * cap)}")
        if parts:
            self.body.append(f'<path d="{"".join(parts)}" {_style(colour, width, "none")}/>')
        with np.errstate(invalid="ignore"):
            return np.asarray(np.fmax(np.abs(X1 - X0), np.abs(Y1 - Y0)) / 2.0, dtype=float)

    def band(self, xs: ArrayLike, lo: ArrayLike, hi: ArrayLike, colour: str, opacity: float = 0.22) -> None:
        """The region between ``lo`` and ``hi`` over ``xs``, shaded."""
        X, L, H = self.sx(xs), self.sy(lo), self.sy(hi)
        ok = np.isfinite(X) & np.isfinite(L) & np.isfinite(H)
        X, L, H = X[ok], L[ok], H[ok]
        if X.size < 2:
            return
        pts = _points(np.concatenate([X, X[::-1]]), np.concatenate([L, H[::-1]]))
        self.body.append(f'<polygon points="{pts}" fill="{esc(colour)}" fill-opacity="{opacity:.3g}" stroke="none"/>')

    def rect(self, x0: float, y0: float, x1: float, y1: float, colour: str, opacity: float = 0.2, stroke: str | None = None,
             width: float = 1.0, dash: str = "", title: str = "") -> None:
        """A rectangle between two data corners (shaded, with an optional outline)."""
        X = self.sx([x0, x1])
        Y = self.sy([y0, y1])
        if not np.all(np.isfinite(np.concatenate([X, Y]))):
            return
        a, b = float(min(X)), float(min(Y))
        w, h = max(float(abs(X[1] - X[0])), 1.0), max(float(abs(Y[1] - Y[0])), 1.0)
        st = _style(stroke, width if stroke else None, colour, dash, 1.0, opacity)
        tip = f"<title>{esc(title)}</title></rect>" if title else "/>"
        self.body.append(f'<rect x="{num(a)}" y="{num(b)}" width="{num(w)}" height="{num(h)}" {st}' + (">" + tip if title else tip))

    def path(self, d: str, colour: str, width: float = 1.2, dash: str = "", fill: str = "none", opacity: float = 1.0) -> None:
        """A raw path in pixel coordinates (e.g. contours already mapped by :meth:`px`)."""
        self.body.append(f'<path d="{d}" {_style(colour, width, fill, dash, opacity)}/>')

    def px(self, xs: ArrayLike, ys: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Data → pixel coordinates."""
        return self.sx(xs), self.sy(ys)

    def raster(self, layers: Sequence[tuple[ArrayLike, ArrayLike, str, float]], scale: int = 2) -> None:
        """Point clouds drawn as one embedded PNG over the data rectangle (``scale`` × its pixels):
        each layer ``(xs, ys, colour, alpha)`` is a 2-D histogram, a pixel of k points gets the
        opacity 1 − (1 − alpha)ᵏ; layers are composited in order (the last on top)."""
        W, H = max(1, int(round(self.w * scale))), max(1, int(round(self.h * scale)))
        img = np.zeros((H, W, 4), dtype=float)
        for xs, ys, colour, alpha in layers:
            X = (self.sx(xs) - self.x) * scale
            Y = (self.sy(ys) - self.y) * scale
            ok = np.isfinite(X) & np.isfinite(Y) & (X >= 0) & (X < W) & (Y >= 0) & (Y < H)
            if not np.any(ok):
                continue
            counts = np.bincount(Y[ok].astype(int) * W + X[ok].astype(int), minlength=H * W).reshape(H, W).astype(float)
            # each point a 2×2 dot at scale 2 (about a 1-px dot on the page)
            counts = counts + np.roll(counts, 1, 0) + np.roll(counts, 1, 1) + np.roll(np.roll(counts, 1, 0), 1, 1)
            a = 1.0 - (1.0 - alpha) ** counts
            rgb = np.array(_hex_rgb(colour), dtype=float) / 255.0
            # "over" compositing in premultiplied alpha (the colour channels hold colour × alpha)
            img[..., :3] = a[..., None] * rgb + (1.0 - a[..., None]) * img[..., :3]
            img[..., 3] = a + (1.0 - a) * img[..., 3]
        with np.errstate(invalid="ignore", divide="ignore"):
            img[..., :3] = np.where(img[..., 3:4] > 0, img[..., :3] / img[..., 3:4], 0.0)
        rgba = np.clip(np.round(img * 255.0), 0, 255).astype(np.uint8)
        self.body.append(f'<image x="{num(self.x)}" y="{num(self.y)}" width="{num(self.w)}" height="{num(self.h)}" '
                         f'preserveAspectRatio="none" href="{png_data_uri(rgba)}"/>')

    # -- annotations
    def text(self, px: float, py: float, text: str, size: float = SMALL, anchor: str = "start", colour: str = "#222",
             weight: str = "normal", halo: bool = True) -> None:
        """Text at pixel position (baseline at ``py``), with a white halo so it reads over lines."""
        halo_attr = ' paint-order="stroke" stroke="#fff" stroke-width="3" stroke-linejoin="round"' if halo else ""
        self.over.append(f'<text x="{num(px)}" y="{num(py)}" font-size="{num(size)}" text-anchor="{anchor}" fill="{esc(colour)}"'
                         f'{" font-weight=" + chr(34) + weight + chr(34) if weight != "normal" else ""}{halo_attr}>{esc(text)}</text>')
        w = text_width(text, size)
        x0 = px - (w if anchor == "end" else w / 2 if anchor == "middle" else 0.0)
        self.occupied.append((x0, py - size, x0 + w, py + 3))

    def callout(self, px: float, py: float, text: str, colour: str = "#222", avoid: Sequence[tuple[float, float]] = (),
                size: float = SMALL, r: float = 6.0) -> tuple[float, float]:
        """``text`` placed near the pixel point (px, py), off the point and the labels already placed,
        inside the panel where possible, joined to the point by a leader line; returns the label's
        anchor position. Deterministic: the first free place of a fixed list of offsets."""
        w = text_width(text, size)
        occ = np.array(self.occupied, dtype=float).reshape(-1, 4)
        av = np.array(avoid, dtype=float).reshape(-1, 2)
        best: tuple[float, float, float, str] | None = None
        for dist in (22.0, 40.0, 62.0, 90.0, 125.0):
            for ang in (45, 135, 315, 225, 0, 180, 90, 270, 20, 160, 340, 200, 65, 115, 295, 245):
                dx, dy = dist * math.cos(math.radians(ang)), -dist * math.sin(math.radians(ang))
                anchor = "start" if dx > 1 else "end" if dx < -1 else "middle"
                tx, ty = px + dx, py + dy + (size * 0.35 if abs(dy) < 1 else (size * 0.8 if dy > 0 else 0.0))
                x0 = tx - (w if anchor == "end" else w / 2 if anchor == "middle" else 0.0)
                box = (x0 - 2, ty - size - 1, x0 + w + 2, ty + 4)
                inside = box[0] >= self.x and box[2] <= self.x + self.w and box[1] >= self.y and box[3] <= self.y + self.h
                hits = int(np.count_nonzero((occ[:, 2] >= box[0]) & (occ[:, 0] <= box[2]) & (occ[:, 3] >= box[1]) & (occ[:, 1] <= box[3])))
                hits += int(np.count_nonzero((av[:, 0] >= box[0] - r) & (av[:, 0] <= box[2] + r) & (av[:, 1] >= box[1] - r) & (av[:, 1] <= box[3] + r)))
                cost = hits * 1000.0 + (0.0 if inside else 500.0) + dist
                if best is None or cost < best[0]:
                    best = (cost, tx, ty, anchor)
            if best is not None and best[0] < 1000.0 and best[0] - dist < 1.0:
                break
        assert best is not None
        _, tx, ty, anchor = best
        # leader from the point's rim to the label's nearest edge
        x0 = tx - (w if anchor == "end" else w / 2 if anchor == "middle" else 0.0)
        lx = min(max(px, x0), x0 + w)
        ly = min(max(py, ty - size * 0.7), ty)
        d = math.hypot(lx - px, ly - py)
        if d > r + 2:
            sx_, sy_ = px + (lx - px) * r / d, py + (ly - py) * r / d
            self.over.append(f'<line x1="{num(sx_)}" y1="{num(sy_)}" x2="{num(lx)}" y2="{num(ly)}" stroke="{esc(colour)}" stroke-width="1"/>')
        self.text(tx, ty, text, size=size, anchor=anchor, colour=colour)
        return tx, ty

    def note(self, text: str, corner: str = "top-right", size: float = SMALL) -> None:
        """A short note inside a corner of the panel."""
        pad = 6.0
        if corner.endswith("right"):
            px, anchor = self.x + self.w - pad, "end"
        else:
            px, anchor = self.x + pad, "start"
        py = self.y + pad + size if corner.startswith("top") else self.y + self.h - pad
        self.text(px, py, text, size=size, anchor=anchor, colour="#444")

    # -- frame
    def frame(self) -> str:
        """Grid, ticks, tick labels, axis labels and title of the panel, then its clipped data."""
        out: list[str] = []
        sx, sy = self.sx, self.sy
        xt, xminor, xstep = sx.ticks(max(3, int(self.w / 90)))
        yt, yminor, ystep = sy.ticks(max(3, int(self.h / 60)))
        grid = []
        for v in xt:
            p = float(sx(v))
            grid.append(f"M{num(p)} {num(self.y)}V{num(self.y + self.h)}")
        for v in yt:
            p = float(sy(v))
            grid.append(f"M{num(self.x)} {num(p)}H{num(self.x + self.w)}")
        out.append(f'<rect x="{num(self.x)}" y="{num(self.y)}" width="{num(self.w)}" height="{num(self.h)}" fill="#fff" stroke="none"/>')
        if grid:
            out.append(f'<path d="{"".join(grid)}" stroke="#e3e3e3" stroke-width="1" fill="none"/>')
        out.append(f'<g clip-path="url(#{self.clip_id})">{"".join(self.body)}</g>')
        out.append(f'<rect x="{num(self.x)}" y="{num(self.y)}" width="{num(self.w)}" height="{num(self.h)}" fill="none" stroke="#444" stroke-width="1"/>')
        ticks = []
        labels = []
        for v in xt:
            p = float(sx(v))
            ticks.append(f"M{num(p)} {num(self.y + self.h)}v5")
            if self.xticks_labels:
                labels.append(f'<text x="{num(p)}" y="{num(self.y + self.h + 7 + SMALL)}" text-anchor="middle">{esc(tick_text(v, xstep))}</text>')
        for v in yt:
            p = float(sy(v))
            ticks.append(f"M{num(self.x)} {num(p)}h-5")
            labels.append(f'<text x="{num(self.x - 8)}" y="{num(p + SMALL * 0.35)}" text-anchor="end">{esc(tick_text(v, ystep))}</text>')
        for v in xminor:
            ticks.append(f"M{num(float(sx(v)))} {num(self.y + self.h)}v3")
        for v in yminor:
            ticks.append(f"M{num(self.x)} {num(float(sy(v)))}h-3")
        out.append(f'<path d="{"".join(ticks)}" stroke="#444" stroke-width="1" fill="none"/>')
        out.append(f'<g font-size="{num(SMALL)}" fill="#222">{"".join(labels)}</g>')
        if self.xlabel:
            out.append(f'<text x="{num(self.x + self.w / 2)}" y="{num(self.y + self.h + 14 + 2 * SMALL)}" text-anchor="middle" '
                       f'font-size="{num(FONT)}">{esc(self.xlabel)}</text>')
        if self.ylabel:
            width = max((text_width(tick_text(v, ystep)) for v in yt), default=20.0)
            cx, cy = self.x - 16 - width, self.y + self.h / 2
            out.append(f'<text transform="translate({num(cx)},{num(cy)}) rotate(-90)" text-anchor="middle" '
                       f'font-size="{num(FONT)}">{esc(self.ylabel)}</text>')
        if self.title:
            out.append(f'<text x="{num(self.x)}" y="{num(self.y - 7)}" font-size="{num(FONT)}" font-weight="600">{esc(self.title)}</text>')
        out.extend(self.over)
        return "".join(out)


@dataclass
class Canvas:
    """A figure of ``width`` × ``height`` px: panels, legends and free text; :meth:`svg` writes it.

    ``prefix`` makes the element ids unique on the page; ``title`` is the figure's accessible name
    (``<title>`` and ``aria-label``), ``desc`` a longer description (``<desc>``).
    """

    width: float
    height: float
    prefix: str
    title: str
    desc: str = ""
    panels: list[Axes] = field(default_factory=list)
    extra: list[str] = field(default_factory=list)

    def axes(self, x: float, y: float, w: float, h: float, xlim: tuple[float, float], ylim: tuple[float, float],
             xlog: bool = False, ylog: bool = False, xlabel: str = "", ylabel: str = "", title: str = "",
             xticks_labels: bool = True) -> Axes:
        ax = Axes(self, len(self.panels), x, y, w, h, (float(xlim[0]), float(xlim[1])), (float(ylim[0]), float(ylim[1])),
                  xlog, ylog, xlabel, ylabel, title, xticks_labels)
        self.panels.append(ax)
        return ax

    def text(self, px: float, py: float, text: str, size: float = SMALL, anchor: str = "start", colour: str = "#222",
             weight: str = "normal") -> None:
        wt = f' font-weight="{weight}"' if weight != "normal" else ""
        self.extra.append(f'<text x="{num(px)}" y="{num(py)}" font-size="{num(size)}" text-anchor="{anchor}" '
                          f'fill="{esc(colour)}"{wt}>{esc(text)}</text>')

    def legend(self, entries: Sequence[LegendEntry], x: float, y: float, width: float, columns: int = 1,
               title: str = "", size: float = SMALL) -> float:
        """Legend rows from (x, y) (top left) in ``columns`` columns of ``width``/columns px each
        (long labels wrap onto a second line); returns the y below the legend."""
        line_h = size * 1.45
        col_w = width / columns
        parts = [f'<g font-size="{num(size)}" fill="#222">']
        cy = y
        if title:
            parts.append(f'<text x="{num(x)}" y="{num(cy + size)}" font-weight="600">{esc(title)}</text>')
            cy += line_h
        rows_y = cy
        col_heights = [rows_y] * columns
        per_col = -(-len(entries) // columns) if entries else 0
        for k, e in enumerate(entries):
            col = k // per_col if per_col else 0
            ex = x + col * col_w
            ey = col_heights[col]
            gy = ey + size * 0.65  # glyph centre
            gx = ex + 12
            if e.patch:
                parts.append(f'<rect x="{num(ex + 2)}" y="{num(gy - 6)}" width="20" height="12" fill="{esc(e.colour)}" '
                             f'fill-opacity="{e.opacity:.3g}" stroke="{esc(e.stroke) if e.stroke else "none"}" stroke-width="1"/>')
            if e.width > 0:
                parts.append(f'<line x1="{num(ex)}" y1="{num(gy)}" x2="{num(ex + 24)}" y2="{num(gy)}" '
                             f'{_style(e.colour, e.width, None, e.dash, e.opacity)}/>')
            if e.marker:
                parts.append(marker_path(e.marker, gx, gy, 5.0 if e.marker != "star" else 6.5)
                             + f' {_style(e.stroke, 1.0, e.fill or e.colour)}/>')
            # wrap long labels at a space so the text stays in its column
            room = col_w - 32
            lines = _wrap(e.label, room, size)
            for j, ln in enumerate(lines):
                parts.append(f'<text x="{num(ex + 30)}" y="{num(ey + size * 0.95 + j * size * 1.2)}">{esc(ln)}</text>')
            col_heights[col] = ey + line_h + (len(lines) - 1) * size * 1.2
        parts.append("</g>")
        self.extra.append("".join(parts))
        return max(col_heights) if entries else cy

    def svg(self) -> str:
        """The figure as one ``<svg>`` element (no XML prologue)."""
        tid, did = f"{self.prefix}-title", f"{self.prefix}-desc"
        defs = "".join(f'<clipPath id="{ax.clip_id}"><rect x="{num(ax.x)}" y="{num(ax.y)}" width="{num(ax.w)}" '
                       f'height="{num(ax.h)}"/></clipPath>' for ax in self.panels)
        head = (f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {num(self.width)} {num(self.height)}" '
                f'width="{num(self.width)}" height="{num(self.height)}" role="img" aria-label="{esc(self.title)}" '
                f'aria-labelledby="{tid}"{" aria-describedby=" + chr(34) + did + chr(34) if self.desc else ""} '
                f'font-family="{esc(FAMILY)}" font-size="{num(SMALL)}">')
        body = [head, f'<title id="{tid}">{esc(self.title)}</title>']
        if self.desc:
            body.append(f'<desc id="{did}">{esc(self.desc)}</desc>')
        body.append(f"<defs>{defs}</defs>")
        body.append(f'<rect width="{num(self.width)}" height="{num(self.height)}" fill="#fff"/>')
        body.extend(ax.frame() for ax in self.panels)
        body.extend(self.extra)
        body.append("</svg>")
        return "".join(body)


def _wrap(text: str, room: float, size: float) -> list[str]:
    """``text`` broken at spaces into lines of at most ``room`` px (estimated); a word longer than
    the room stays whole."""
    words = text.split(" ")
    lines: list[str] = []
    cur = ""
    for wd in words:
        cand = f"{cur} {wd}" if cur else wd
        if cur and text_width(cand, size) > room:
            lines.append(cur)
            cur = wd
        else:
            cur = cand
    if cur:
        lines.append(cur)
    return lines or [""]
