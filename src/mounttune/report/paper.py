"""The seed paper's analysis recomputed as a report (``mounttune paper``).

For each figure of the paper that mounttune's models cover — the quarter-car frequency responses of
Figs. 6–11 (Tables II and III), the suspended motor's Figs. 13–15 and the whole-vehicle jump and
sine traces of §V (Figs. 19–26) — the page shows mounttune's figure beside a short statement of
what the paper's figure shows, and the claims table of :mod:`mounttune.report.claims` (each claim
paraphrased with section and figure, mounttune's verdict, the numbers behind it and, where it
disagrees, the reason). What the paper states and what mounttune adds are kept in separate,
labelled blocks.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..review.methods import JUMP_RAMP, PRESET_NOTES, SINE_AMPLITUDE
from ..review.methods import VEHICLE_PRESET_NOTES as VEHICLE_NOTES
from ..review.claims import (
    CLAIMS,
    FRF_METHOD,
    JUMP_RAMPS,
    SINE_FROM,
    SPEED,
    VEHICLE_METHOD,
    figure_response,
    jump_run,
    peak,
    sine_run,
    vehicle_peak,
)
from .figures_svg import response_figure, trace_figure
from .files import atomic_write_text
from .html import _num, quantity
from .pages import render_page, reprefix
from ..review.results import __version__

__all__ = ["FIGURES", "REPORT_FILE", "build_paper_context", "render_paper", "write_paper"]

REPORT_FILE = "paper.html"
FIG_POINTS = 400
TABLE = {"seed-high": "Table II", "seed-low": "Table III"}
OUTPUT_NAMES = {"contact_force_total": "contact force Ft", "body_accel": "body acceleration", "body_force": "body force Fn"}

# (figure id, title, preset, motors, what the paper's figures show, where)
FIGURES: tuple[tuple[str, str, str, tuple[str, ...], str, str], ...] = (
    ("fig-6-8", "Figs. 6–8: integral vs split motor, high stiffness (Table II)", "seed-high", ("integral", "detached"),
     "Fig. 6 the contact-force fluctuation, Fig. 7 the body acceleration and Fig. 8 the body vertical force against the "
     "frequency of a 5 mm sine, for the split and the integral motor: the split motor has less contact-force fluctuation "
     "(the curves about 120 N apart), the integral motor a higher body-acceleration peak at 10–15 Hz and a lower resonance, "
     "and the body forces differ little", "§III.C, Tables I–II"),
    ("fig-9-11", "Figs. 9–11: integral vs split motor, low stiffness (Table III)", "seed-low", ("integral", "detached"),
     "the same three responses with Table III: every amplitude much lower than with Table II, the split motor's contact "
     "force still below the integral motor's (about 40 N apart), the body-acceleration and body-force maxima nearly equal",
     "§III.D, Tables I and III"),
    ("fig-13-15", "Figs. 13–15: suspended motor (m3 = 20 kg, k3 = 32 kN/m, c3 = 1000 N·s/m)", "seed-low", ("integral", "detached", "suspended"),
     "the suspended motor's contact force (Fig. 13), body acceleration (Fig. 14) and body force (Fig. 15) against the "
     "integral and split motors: its contact-force peak below the split motor's, its body acceleration much smaller than "
     "both, its body force decreased a lot", "§IV.B, Tables I and III"),
)
VEHICLE_FIGURES: tuple[tuple[str, str, str, str, str], ...] = (
    ("fig-19-20", "Figs. 19–20: whole vehicle over the jump", "jump",
     "the vertical acceleration of the mass centre (Fig. 19) and of the wheel centre (Fig. 20) for the split and the integral "
     "motor as the car drives over a 0.1 m jump (up at 6 s, down from 6.5 s): both larger with the split motor", "§V.C, Fig. 18"),
    ("fig-22-23", "Figs. 22–23: whole vehicle on a 15 Hz sine road", "sine15",
     "the mass-centre (Fig. 22) and wheel-centre (Fig. 23) accelerations on a 15 Hz sine road: both lower with the integral motor",
     "§V.D, Fig. 21"),
    ("fig-25-26", "Figs. 25–26: whole vehicle on a 10 Hz sine road", "sine10",
     "the mass-centre (Fig. 25) and wheel-centre (Fig. 26) accelerations on a 10 Hz sine road: both higher with the integral motor",
     "§V.E, Fig. 24"),
)
VEHICLE_OUTPUTS = ("cg_accel", "wheel_accel_fl")


def _quarter_figure(fid: str, title: str, car: str, motors: tuple[str, ...], paper: str, where: str) -> tuple[dict[str, Any], dict[str, Any]]:
    outputs = list(OUTPUT_NAMES)
    curves = []
    adds = []
    freqs = figure_response(car, motors[0], FIG_POINTS).freqs_hz
    for m in motors:
        fr = figure_response(car, m, FIG_POINTS)
        curves.append({"label": f"{m}" + (" (split)" if m == "detached" else ""), "kind": "chosen" if m == "suspended" else "baseline",
                       "amplitude": {o: np.ravel(fr.amplitude[o]) for o in outputs}})
        parts = []
        for o in outputs:
            v, f = peak(car, m, o)
            parts.append(f"{OUTPUT_NAMES[o]} {v:.4g} {quantity(o)[0]} at {f:.3g} Hz")
        adds.append(f"{m}: " + ", ".join(parts))
    labels = {o: f"{OUTPUT_NAMES[o]}: amplitude of {o} ({quantity(o)[0]})" for o in outputs}
    svg, data = response_figure(freqs, outputs, labels, curves)
    svg = reprefix(svg, "frf", fid)
    fig = {
        "id": fid, "title": title, "svg": svg, "paper": paper, "paper_where": where,
        "adds": "the peaks (value at frequency): " + "; ".join(adds) + ".",
        "caption": f"Preset {car} ({PRESET_NOTES[car]}); steady-state amplitudes for a {SINE_AMPLITUDE * 1e3:g} mm sine road "
                   "(the paper's input, §III.C), 0.5–30 Hz, log frequency axis. Ft is the total tyre force k1(x1 − x0) + c1(ẋ1 − ẋ0), "
                   "as the paper defines it.",
        "method": FRF_METHOD,
    }
    return fig, data | {"preset": car, "motors": list(motors)}


def _vehicle_figure(fid: str, title: str, road: str, paper: str, where: str) -> tuple[dict[str, Any], dict[str, Any]]:
    runs = {m: (jump_run(m) if road == "jump" else sine_run(m, 15.0 if road == "sine15" else 10.0)) for m in ("integral", "detached")}
    first = runs["integral"]
    window = (5.5, 8.5) if road == "jump" else (4.0, 4.5)
    traces = [{"label": m + (" (split)" if m == "detached" else ""), "kind": "baseline", "trace": {o: r.trace(o) for o in VEHICLE_OUTPUTS}}
              for m, r in runs.items()]
    labels = {o: f"{o} ({quantity(o)[0]})" for o in VEHICLE_OUTPUTS}
    desc = ("jump 0.1 m, up 6.00–6.05 s, down 6.50–6.55 s" if road == "jump" else f"sine {road[4:]} Hz, 5 mm") + f" at {SPEED:g} m/s"
    svg, data = trace_figure(fid, desc, first.t, window, VEHICLE_OUTPUTS, labels, traces, first.road)
    stats = "over the whole 10 s" if road == "jump" else f"over t ≥ {SINE_FROM:g} s (steady state)"
    adds = "; ".join(f"{m}: peak cg_accel {vehicle_peak(r, 'cg_accel'):.4g} m/s², peak wheel_accel_fl {vehicle_peak(r, 'wheel_accel_fl'):.4g} m/s²"
                     for m, r in runs.items())
    fig = {
        "id": fid, "title": title, "svg": svg, "paper": paper, "paper_where": where,
        "adds": f"peaks {stats}: {adds}.",
        "caption": f"mounttune's whole-vehicle model (its own: {VEHICLE_NOTES['small-ev'].split(';')[0]}; the paper gives no body "
                   f"parameters) with seed-low corners (Tables I, III), {desc}; shown {window[0]:g}–{window[1]:g} s. "
                   + ("Ramp times are our reading of 'steeply' and 'quickly' (0.05 s); see the ramp-sensitivity table."
                      if road == "jump" else "The sine amplitude is our choice (the paper's §III amplitude; §V states none)."),
        "method": VEHICLE_METHOD,
    }
    return fig, data | {"peak": {m: {o: vehicle_peak(r, o) for o in VEHICLE_OUTPUTS} for m, r in runs.items()}}


def build_paper_context() -> dict[str, Any]:
    """Everything ``paper.html.j2`` shows, as plain values."""
    figures: list[dict[str, Any]] = []
    fig_data: dict[str, Any] = {}
    for spec in FIGURES:
        fig, data = _quarter_figure(*spec)
        figures.append(fig)
        fig_data[fig["id"]] = data
    for vspec in VEHICLE_FIGURES:
        fig, data = _vehicle_figure(*vspec)
        figures.append(fig)
        fig_data[fig["id"]] = data
    claims: list[dict[str, Any]] = []
    checked: dict[str, Any] = {}
    counts = {"yes": 0, "partly": 0, "no": 0, "unchecked": 0}
    for c in CLAIMS:
        f = c.check()
        counts[f.verdict] += 1
        claims.append({
            "id": c.id, "section": c.section, "figures": c.figures, "statement": c.statement, "paper_numbers": c.paper_numbers,
            "verdict": f.verdict, "numbers": [{"label": lab, "value": _num(v), "unit": u} for lab, v, u in f.numbers],
            "rule": f.rule, "reason": f.reason, "method": f.method,
        })
        checked[c.id] = {"verdict": f.verdict, "numbers": [[lab, v, u] for lab, v, u in f.numbers]}
    fig_data["claims"] = checked
    ramps = []
    for r in JUMP_RAMPS:
        vals = [vehicle_peak(jump_run(m, r), o) for o in VEHICLE_OUTPUTS for m in ("integral", "detached")]
        ramps.append({"ramp": _num(r), "default": r == JUMP_RAMP, "cells": [_num(v) for v in vals]})
    adds = _adds()
    return {
        "version": __version__,
        "figures": figures,
        "figure_data": fig_data,
        "claims": claims,
        "counts": counts,
        "ramps": ramps,
        "adds": adds,
        "speed": SPEED,
        "presets": {k: PRESET_NOTES[k] for k in ("seed-high", "seed-low")},
    }


def _adds() -> list[str]:
    """mounttune's own results beside the paper's (numbers from today's models)."""
    ci, fi = peak("seed-high", "integral", "contact_force_total")
    cd, fd = peak("seed-high", "detached", "contact_force_total")
    li, lfi = peak("seed-low", "integral", "contact_force_total")
    ld, lfd = peak("seed-low", "detached", "contact_force_total")
    sh = [peak("seed-high", "suspended", o)[0] for o in OUTPUT_NAMES]
    hi = [peak("seed-high", m, o)[0] for m in ("integral", "detached") for o in OUTPUT_NAMES]
    return [
        f"The contact-force resonance is lower for the integral motor ({fi:.3g} vs {fd:.3g} Hz with Table II, {lfi:.3g} vs {lfd:.3g} Hz "
        "with Table III); the paper says 'lower resonant frequency' only of body acceleration and body force (Figs. 7, 8).",
        f"The suspended motor with Table II (mounttune's extension; the paper runs it with Table III only): peaks Ft {sh[0]:.4g} N, body "
        f"acceleration {sh[1]:.3g} m/s², body force {sh[2]:.4g} N, below both 2-DOF structures' (integral {hi[0]:.4g} N, {hi[1]:.3g} m/s², "
        f"{hi[2]:.4g} N; split {hi[3]:.4g} N, {hi[4]:.3g} m/s², {hi[5]:.4g} N).",
        "The whole-vehicle model, its body parameters, the speed (20 m/s), the sine amplitude (5 mm), the jump's ramp times and the "
        "simulation method are mounttune's: the paper states a 6-DOF body (its ref. 11) without parameters and simulates in Simulink.",
        "Everything under a random road (ISO 8608 RMS values, ISO 2631-1 comfort, lift-off probability, the tuned mounts of "
        "mounttune pareto) is mounttune's addition; the paper uses sine and jump inputs only.",
        "Our reading of the paper's §IV car: m1 = 30 kg (the wheel), m2 = 330 kg (the paper does not state it), m3 = 20 kg as stated "
        "although Table I implies a 30 kg motor.",
        f"The paper's ~120 N and ~40 N contact-force differences are {ci - cd:.4g} N and {li - ld:.4g} N with the model and 5 mm input it "
        "states (claims III.C-2 and III.D-2).",
    ]


def render_paper() -> str:
    """The paper report's HTML."""
    return render_page("paper.html.j2", build_paper_context())


def write_paper(out_dir: str | Path) -> Path:
    """Render the paper report and write ``out_dir/paper.html`` atomically."""
    return atomic_write_text(Path(out_dir) / REPORT_FILE, render_paper())
