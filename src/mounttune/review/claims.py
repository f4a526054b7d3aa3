"""The seed paper's claims as data, each with a check that recomputes its numbers and verdict.

Seed paper: Yu et al., "Evaluation of Influence of Motorized Wheels on Contact Force and Comfort for
Electric Vehicle" (``shared/seed``). A :class:`Claim` holds what **the paper states** (paraphrased,
with its section and figures, and the paper's own numbers where it gives any) and a ``check`` that
computes what **mounttune finds** with today's models: a :class:`Finding` with the verdict

``yes``     mounttune's model reproduces the statement;
``partly``  it reproduces part of it, or only under a reading the paper leaves open (the reason says which);
``no``      it does not (the reason says why, as far as we know),

the numbers behind it (label, value, SI unit) and how they were obtained. The rules that turn numbers
into a verdict are written in each check and quoted in its ``rule``.

Models (see docs/core.md and docs/vehicle.md): quarter cars of the presets ``seed-high`` (Table I + II)
and ``seed-low`` (Table I + III, §IV's motor), 5 mm sine road (§III.C), exact steady-state gains;
the paper's contact force is ``contact_force_total`` (Ft = k1(x1 − x0) + c1(ẋ1 − ẋ0)). Whole vehicle:
mounttune's small-EV body (the paper gives none) with ``seed-low`` corners, 20 m/s, the jump of
0.1 m with 0.05 s ramps (our reading of "steeply"), 5 mm sines (§V states no amplitude).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from ..metrics.response import FrequencyResponse, frequency_response, modes
from ..models.quarter import preset
from ..models.vehicle import vehicle_preset
from ..road.profiles import Jump, Sine
from ..simulate.engine import SimulationResult
from ..simulate.vehicle_run import simulate_vehicle

__all__ = [
    "CLAIMS", "Claim", "UNCHECKED", "FRF_METHOD", "Finding", "JUMP_RAMPS", "QUARTER_OUTPUTS", "SPEED", "VEHICLE_METHOD",
    "figure_response", "jump_run", "peak", "quarter_response", "sine_run", "vehicle_peak",
]

QUARTER_OUTPUTS = ("contact_force_total", "body_accel", "body_force")
SPEED = 20.0  # m/s, mounttune's choice (the paper states no speed for §V)
SINE_FROM = 2.0  # s: statistics of the sine runs over t ≥ 2 s (steady state)
JUMP_RAMPS = (0.01, 0.02, 0.05, 0.1, 0.2)  # s, ramp times of the jump's sensitivity study
FRF_METHOD = ("exact steady-state gain |H(j2πf)|·5 mm on 2000 log-spaced frequencies 0.5–30 Hz, peaks refined by "
              "four rounds of bracketed search (frequency ~1e-8 relative, value exact at that frequency)")
VEHICLE_METHOD = ("exact discretisation of the linear small-EV vehicle (7 DOF) for the piecewise-linear road sampled every "
                  "1 ms; peaks exact for the sampled traces (a peak between samples may be missed)")


@dataclass(frozen=True)
class Finding:
    """What mounttune finds for a claim: verdict, numbers (label, value, unit), rule and reason."""

    verdict: str
    numbers: tuple[tuple[str, float, str], ...]
    rule: str
    reason: str
    method: str


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: where (section, figures), what it says (paraphrase), and its check."""

    id: str
    section: str
    figures: str
    statement: str
    check: Callable[[], Finding]
    paper_numbers: str = ""


# ----- shared computations (cached: the report's figures and the checks use the same runs) -------------
@lru_cache(maxsize=None)
def quarter_response(car: str, motor: str) -> FrequencyResponse:
    """The 5 mm sine-road frequency response (0.5–30 Hz, 2000 points) of preset ``car`` with ``motor``."""
    return frequency_response(preset(car, motor), outputs=list(QUARTER_OUTPUTS) + ["wheel_accel"])


@lru_cache(maxsize=None)
def figure_response(car: str, motor: str, points: int = 400) -> FrequencyResponse:
    """The 5 mm sine-road frequency response of preset ``car`` with ``motor`` on ``points`` log-spaced
    frequencies 0.5–30 Hz (the paper report's figures)."""
    return frequency_response(preset(car, motor), np.geomspace(0.5, 30.0, points), outputs=list(QUARTER_OUTPUTS))


def peak(car: str, motor: str, out: str) -> tuple[float, float]:
    p = quarter_response(car, motor).peaks()[out]
    return float(p.value), float(p.frequency_hz)


@lru_cache(maxsize=None)
def sine_run(motor: str, frequency: float) -> SimulationResult:
    """The small-EV vehicle (seed-low corners) on a 5 mm sine of ``frequency`` Hz, statistics over t ≥ 2 s."""
    spec = vehicle_preset("small-ev", "seed-low", motor)
    return simulate_vehicle(spec, motor, Sine(frequency), SPEED, t_from=SINE_FROM).result


@lru_cache(maxsize=None)
def jump_run(motor: str, ramp: float = 0.05) -> SimulationResult:
    """The small-EV vehicle (seed-low corners) over the 0.1 m jump with ramps of ``ramp`` s, 10 s."""
    spec = vehicle_preset("small-ev", "seed-low", motor)
    return simulate_vehicle(spec, motor, Jump(rise=ramp, fall=ramp), SPEED).result


def vehicle_peak(result: SimulationResult, name: str) -> float:
    return float(result.peak[result.index(name)])


def _all_or_some(flags: list[bool]) -> str:
    return "yes" if all(flags) else ("no" if not any(flags) else "partly")


# ----- §III.C: Table II (high stiffness) -----------------------------------------------------------
def _c_split_less_force_high() -> Finding:
    fi, ff = peak("seed-high", "integral", "contact_force_total")
    fd, fdf = peak("seed-high", "detached", "contact_force_total")
    return Finding(
        "yes" if fd < fi else "no",
        (("peak Ft, integral", fi, "N"), ("at", ff, "Hz"), ("peak Ft, detached (split)", fd, "N"), ("at", fdf, "Hz")),
        "yes if the detached motor's peak Ft is below the integral motor's", "", FRF_METHOD)


def _c_difference_120() -> Finding:
    fi, _ = peak("seed-high", "integral", "contact_force_total")
    fd, _ = peak("seed-high", "detached", "contact_force_total")
    d = fi - fd
    ok = abs(d - 120.0) <= 0.25 * 120.0
    return Finding(
        "yes" if ok else "no",
        (("difference of the peaks", d, "N"), ("paper's value", 120.0, "N"), ("ratio", d / 120.0, "–")),
        "yes if the difference of the peak Ft values is within ±25 % of the paper's ~120 N",
        "The model and input the paper states (Tables I–II, 5 mm sine) give a difference 11× larger. The ratio "
        "of the two stiffness sets' differences matches the paper's (see the ~40 N claim), so the model agrees and "
        "only the scale differs: the plotted values correspond to an input of about 0.45 mm, or to a scaling the "
        "text does not let us recover.", FRF_METHOD)


def _c_accel_high() -> Finding:
    ai, fai = peak("seed-high", "integral", "body_accel")
    ad, fad = peak("seed-high", "detached", "body_accel")
    fr_i, fr_d = quarter_response("seed-high", "integral"), quarter_response("seed-high", "detached")
    f = fr_i.freqs_hz
    above = f > fad
    lower_above = bool(np.all(fr_i.amplitude["body_accel"][above] < fr_d.amplitude["body_accel"][above]))
    flags = [ai > ad, 10.0 <= fai <= 15.0, fai < fad, lower_above]
    return Finding(
        _all_or_some(flags),
        (("peak body acceleration, integral", ai, "m/s²"), ("at", fai, "Hz"),
         ("peak body acceleration, detached", ad, "m/s²"), ("at", fad, "Hz")),
        "yes if the integral motor's body-acceleration peak is higher, lies in 10–15 Hz and below the detached "
        "motor's, and the integral motor is lower at every frequency above the detached motor's peak", "", FRF_METHOD)


def _c_below_resonance() -> Finding:
    fr_i, fr_d = quarter_response("seed-high", "integral"), quarter_response("seed-high", "detached")
    f = fr_i.freqs_hz
    _, fai = peak("seed-high", "integral", "body_accel")
    below = f < fai
    better = fr_d.amplitude["body_accel"] < fr_i.amplitude["body_accel"]
    worse_f = f[below & ~better]
    share = float(np.mean(better[below]))
    numbers: tuple[tuple[str, float, str], ...] = (
        ("share of 0.5 Hz – integral peak where detached is lower", share, "–"),
        ("integral body-acceleration peak", fai, "Hz"))
    if worse_f.size:
        i = int(np.argmax(np.where(below & ~better, fr_d.amplitude["body_accel"] / fr_i.amplitude["body_accel"], 0.0)))
        numbers += (("detached higher up to", float(worse_f.max()), "Hz"),
                    ("largest excess of detached there", float(fr_d.amplitude["body_accel"][i] / fr_i.amplitude["body_accel"][i] - 1.0), "–"))
    verdict = "yes" if share == 1.0 else ("no" if share < 0.5 else "partly")
    return Finding(verdict, numbers,
                   "yes if the detached motor's body acceleration is lower at every frequency below the integral motor's "
                   "resonance (Table II); partly if at most of them",
                   "Around and below the body resonance (≈ 1.5 Hz) the detached car, whose body carries the motor, "
                   "accelerates slightly more; the paper's statement holds between the body and wheel resonances." if worse_f.size else "",
                   FRF_METHOD)


def _c_body_force_high() -> Finding:
    ni, fni = peak("seed-high", "integral", "body_force")
    nd, fnd = peak("seed-high", "detached", "body_force")
    rel = abs(ni - nd) / max(ni, nd)
    return Finding(
        "yes" if rel <= 0.10 and fni < fnd else ("partly" if rel <= 0.10 or fni < fnd else "no"),
        (("peak Fn, integral", ni, "N"), ("at", fni, "Hz"), ("peak Fn, detached", nd, "N"), ("at", fnd, "Hz"),
         ("relative difference", rel, "–")),
        "yes if the peaks differ by at most 10 % (our reading of 'only small differences') and the integral "
        "motor's resonance is lower", "", FRF_METHOD)


# ----- §III.D: Table III (low stiffness) -----------------------------------------------------------
def _c_low_force() -> Finding:
    vals = {(c, m): peak(c, m, "contact_force_total")[0] for c in ("seed-high", "seed-low") for m in ("integral", "detached")}
    flags = [vals["seed-low", m] < vals["seed-high", m] for m in ("integral", "detached")] + [vals["seed-low", "detached"] < vals["seed-low", "integral"]]
    return Finding(
        _all_or_some(flags),
        tuple((f"peak Ft, {m}, {'Table III' if c == 'seed-low' else 'Table II'}", v, "N") for (c, m), v in vals.items()),
        "yes if both structures' peak Ft is lower with Table III than with Table II and the detached motor stays below the integral one",
        "", FRF_METHOD)


def _c_difference_40() -> Finding:
    d_low = peak("seed-low", "integral", "contact_force_total")[0] - peak("seed-low", "detached", "contact_force_total")[0]
    d_high = peak("seed-high", "integral", "contact_force_total")[0] - peak("seed-high", "detached", "contact_force_total")[0]
    ok = abs(d_low - 40.0) <= 0.25 * 40.0
    return Finding(
        "yes" if ok else "no",
        (("difference of the peaks", d_low, "N"), ("paper's value", 40.0, "N"), ("ratio", d_low / 40.0, "–"),
         ("Table II / Table III difference, mounttune", d_high / d_low, "–"), ("the same, paper (120 / 40)", 3.0, "–")),
        "yes if the difference of the peak Ft values is within ±25 % of the paper's ~40 N",
        "11× the quoted value, as for the ~120 N claim; the ratio between the stiffness sets agrees with the paper's "
        "(≈ 3), so the disagreement is one of scale (input amplitude or plotting), not of the model.", FRF_METHOD)


def _c_low_accel() -> Finding:
    ai, ad = peak("seed-low", "integral", "body_accel")[0], peak("seed-low", "detached", "body_accel")[0]
    hi, hd = peak("seed-high", "integral", "body_accel")[0], peak("seed-high", "detached", "body_accel")[0]
    rel = abs(ai - ad) / max(ai, ad)
    flags = [ai < 0.75 * hi, ad < 0.75 * hd, rel <= 0.10]
    return Finding(
        _all_or_some(flags),
        (("peak body acceleration, integral, Table III", ai, "m/s²"), ("Table II", hi, "m/s²"),
         ("peak body acceleration, detached, Table III", ad, "m/s²"), ("Table II", hd, "m/s²"), ("relative difference, Table III", rel, "–")),
        "yes if each peak falls by more than 25 % from Table II ('dramatically') and the two Table III maxima differ by at "
        "most 10 % (our reading of 'subequal')", "", FRF_METHOD)


def _c_low_body_force() -> Finding:
    ni, nd = peak("seed-low", "integral", "body_force")[0], peak("seed-low", "detached", "body_force")[0]
    rel = abs(ni - nd) / max(ni, nd)
    return Finding("yes" if rel <= 0.10 else "no",
                   (("peak Fn, integral", ni, "N"), ("peak Fn, detached", nd, "N"), ("relative difference", rel, "–")),
                   "yes if the peaks differ by at most 10 %", "", FRF_METHOD)


def _c_low_less_influence() -> Finding:
    nums = []
    flags = []
    for out, unit in (("contact_force_total", "N"), ("body_accel", "m/s²")):
        dh = peak("seed-high", "integral", out)[0] - peak("seed-high", "detached", out)[0]
        dl = peak("seed-low", "integral", out)[0] - peak("seed-low", "detached", out)[0]
        nums += [(f"integral − detached peak {out}, Table II", dh, unit), ("the same, Table III", dl, unit)]
        flags.append(abs(dl) < abs(dh))
    return Finding(_all_or_some(flags), tuple(nums),
                   "yes if the integral − detached difference of the peak Ft and body acceleration is smaller with Table III", "", FRF_METHOD)


# ----- §IV.B: suspended motor (Tables I + III, m3 = 20 kg, k3 = 32 kN/m, c3 = 1000 N·s/m) -------------
def _c_susp(out: str, unit: str, rule: str, factor: float) -> Callable[[], Finding]:
    def check() -> Finding:
        s, i, d = (peak("seed-low", m, out)[0] for m in ("suspended", "integral", "detached"))
        flags = [s < factor * d, s < factor * i]
        return Finding(_all_or_some(flags), ((f"peak {out}, suspended", s, unit), ("detached", d, unit), ("integral", i, unit)),
                       rule, "", FRF_METHOD)

    return check


# ----- §V: whole vehicle ------------------------------------------------------------------------------
def _c_sine(freq: float, out: str, integral_lower: bool) -> Callable[[], Finding]:
    def check() -> Finding:
        pi, pd = vehicle_peak(sine_run("integral", freq), out), vehicle_peak(sine_run("detached", freq), out)
        ok = pi < pd if integral_lower else pi > pd
        return Finding("yes" if ok else "no", ((f"peak {out}, integral", pi, "m/s²"), ("detached (split)", pd, "m/s²")),
                       f"yes if the integral motor's steady-state peak (t ≥ {SINE_FROM:g} s) is {'below' if integral_lower else 'above'} the split motor's",
                       "", VEHICLE_METHOD)

    return check


def _c_jump(out: str) -> Callable[[], Finding]:
    def check() -> Finding:
        nums = []
        flags = []
        for r in JUMP_RAMPS:
            pi, pd = vehicle_peak(jump_run("integral", r), out), vehicle_peak(jump_run("detached", r), out)
            nums += [(f"ramp {r:g} s: integral", pi, "m/s²"), (f"ramp {r:g} s: split", pd, "m/s²")]
            flags.append(pd > pi)
        verdict = _all_or_some(flags)
        held = [f"{r:g}" for r, f in zip(JUMP_RAMPS, flags) if f]
        reason = "" if verdict == "yes" else (
            f"The paper gives no ramp time ('steeply', 'quickly'). The split motor's peak is higher only for ramps of {', '.join(held) or 'none'} s; "
            "a near-step has most of its energy above both wheel-hop frequencies, where the heavier integral wheel isolates better, while "
            "ramps of 0.05 s and longer put the energy near 10 Hz, where the integral car resonates more. mounttune's default "
            "ramp (0.05 s, chosen before these results were seen) does not reproduce the figure.")
        return Finding(verdict, tuple(nums), "yes if the split motor's peak is higher for every ramp time tried "
                       f"({', '.join(f'{r:g}' for r in JUMP_RAMPS)} s); partly if for some", reason, VEHICLE_METHOD)

    return check


def _c_resonance_reasoning() -> Finding:
    hop = {(c, m): float(modes(preset(c, m))[0][-1]) for c in ("seed-high", "seed-low") for m in ("integral", "detached")}
    low_ok = all(v < 15.0 for (c, _), v in hop.items() if c == "seed-low")
    high_ok = all(v < 15.0 for (c, _), v in hop.items() if c == "seed-high")
    return Finding(
        "yes" if low_ok and high_ok else ("partly" if low_ok or high_ok else "no"),
        tuple((f"wheel-hop frequency, {m}, {'Table II' if c == 'seed-high' else 'Table III'}", v, "Hz") for (c, m), v in hop.items()),
        "yes if 15 Hz lies above the wheel-hop frequency of both structures for both stiffness sets",
        "15 Hz is above both wheel-hop frequencies with Table III (the corners mounttune's §V uses), but the paper cites "
        "Figs. 6–7, computed with Table II, where the split motor's wheel hops at 18 Hz, above 15 Hz.",
        "natural frequencies |λ|/2π of the eigenvalues of the quarter car's state matrix (exact to rounding); the highest mode is the wheel hop")


def _c_quarter_at(freq: float, integral_lower: bool) -> Callable[[], Finding]:
    def check() -> Finding:
        ai = float(np.ravel(quarter_response("seed-high", "integral").gain("body_accel", [freq]))[0])
        ad = float(np.ravel(quarter_response("seed-high", "detached").gain("body_accel", [freq]))[0])
        ok = ai < ad if integral_lower else ai > ad
        return Finding("yes" if ok else "no",
                       ((f"body acceleration at {freq:g} Hz, integral", ai, "m/s²"), ("detached", ad, "m/s²"), ("relative difference", ai / ad - 1.0, "–")),
                       f"yes if the quarter car's (Table II, Fig. 7) integral body acceleration at {freq:g} Hz is {'below' if integral_lower else 'above'} the split motor's",
                       "Holds by under 1 %: at 15 Hz the two Table II curves nearly cross." if integral_lower and ok and abs(ai / ad - 1) < 0.01 else "",
                       FRF_METHOD)

    return check


def _c_high_vs_low() -> Finding:
    nums = []
    flags = []
    for m in ("integral", "detached"):
        for out in ("cg_accel", "wheel_accel_fl"):
            p15, p10 = vehicle_peak(sine_run(m, 15.0), out), vehicle_peak(sine_run(m, 10.0), out)
            nums += [(f"{out}, {m}, 15 Hz", p15, "m/s²"), ("10 Hz", p10, "m/s²")]
            flags.append(p15 > p10)
    verdict = _all_or_some(flags)
    return Finding(verdict, tuple(nums),
                   "yes if every peak (mass centre, wheel centre; both motors) is larger on the 15 Hz sine than on the 10 Hz sine",
                   "" if verdict == "yes" else "True for the split motor; for the integral motor the 10 Hz peaks are the larger ones "
                   "(10 Hz is near its wheel hop). The statement is vague in the paper; this is our reading of it.", VEHICLE_METHOD)



# ----- claims outside mounttune's models (verdict "unchecked": the numbers show what can be said) -------
UNCHECKED = "unchecked"


def _c_high_speed_stability() -> Finding:
    i, _ = peak("seed-high", "integral", "contact_force_total")
    d, _ = peak("seed-high", "detached", "contact_force_total")
    return Finding(UNCHECKED, (("peak Ft, integral", i, "N"), ("detached (split)", d, "N"),
                               ("integral above detached", 100.0 * (i - d) / d, "%")),
                   "not checkable: mounttune has no lateral tyre force, steering or handling model",
                   "The premise (a larger contact-force fluctuation at the 10–15 Hz wheel hop with the integral motor) is "
                   "reproduced (claim III.C-1, numbers here); the step to lateral force and high-speed stability needs a tyre "
                   "and handling model mounttune does not have.", FRF_METHOD)


def _c_mount_should_match() -> Finding:
    car = preset("seed-low", "suspended")
    m1, m3, k1, k2, k3 = (float(getattr(car, k)) for k in ("m1", "m3", "k1", "k2", "k3"))
    f_mount = float(np.sqrt(k3 / m3) / (2 * np.pi))
    f_hop = float(np.sqrt((k1 + k2) / (m1 + m3)) / (2 * np.pi))
    return Finding(UNCHECKED, (("motor on its mount √(k3/m3)/2π, §IV.B mount", f_mount, "Hz"),
                               ("wheel hop √((k1 + k2)/(m1 + m3))/2π", f_hop, "Hz"), ("ratio", f_mount / f_hop, "–")),
                   "not checkable as stated: the paper gives no rule for 'match'",
                   "The paper names no criterion. mounttune's answer is the optimisation itself: `mounttune pareto` tunes k3 "
                   "and c3 for the objectives and limits of a study (the default study's recommended mount is in its report); "
                   "the numbers here place the paper's §IV.B mount against the wheel hop it is meant to absorb.", FRF_METHOD)


def _c_integral_cheaper() -> Finding:
    i_f, _ = peak("seed-low", "integral", "contact_force_total")
    s_f, _ = peak("seed-low", "suspended", "contact_force_total")
    i_a, _ = peak("seed-low", "integral", "body_accel")
    s_a, _ = peak("seed-low", "suspended", "body_accel")
    return Finding(UNCHECKED, (("peak Ft, integral", i_f, "N"), ("suspended (§IV.B mount)", s_f, "N"),
                               ("integral above suspended, Ft", 100.0 * (i_f - s_f) / s_f, "%"),
                               ("peak body_accel, integral", i_a, "m/s²"), ("suspended", s_a, "m/s²"),
                               ("integral above suspended, body_accel", 100.0 * (i_a - s_a) / s_a, "%")),
                   "not checkable: cost is outside mounttune's models, and 'acceptable' names no threshold",
                   "What mounttune can state is the ride price of the cheaper concept: the integral motor's peaks against the "
                   "suspended motor's (seed-low car, 5 mm sine); whether that price is acceptable for the cost saved is the "
                   "engineer's decision.", FRF_METHOD)


CLAIMS: tuple[Claim, ...] = (
    Claim("III.C-1", "§III.C", "Fig. 6 (Table II)", "With the high stiffness set the split (detached) motor has less road-holding (contact) force fluctuation than the integral motor.", _c_split_less_force_high),
    Claim("III.C-2", "§III.C", "Fig. 6 (Table II)", "The difference of the contact-force fluctuation amplitudes is about 120 N.", _c_difference_120, "≈ 120 N"),
    Claim("III.C-3", "§III.C", "Fig. 7 (Table II)", "The integral motor has higher body acceleration at the resonance (10–15 Hz), its resonant frequency is lower, and above the resonance its acceleration is lower than the split motor's.", _c_accel_high, "10–15 Hz"),
    Claim("III.C-4", "§III.C", "Figs. 7, 3 (sic)", "Below the resonant frequency the comfort of the detached motor is better than the integral motor's.", _c_below_resonance),
    Claim("III.C-5", "§III.C", "Fig. 8 (Table II)", "The body vertical force differs only a little between the two structures; the integral motor's resonance is lower.", _c_body_force_high),
    Claim("III.C-6", "§III.C", "Fig. 6 (Table II)", "High-speed stability with the integral motor is worse than with the detached motor: its larger contact-force fluctuation at 10–15 Hz lowers the lateral tyre force.", _c_high_speed_stability),
    Claim("III.D-1", "§III.D", "Fig. 9 (Table III)", "With the low stiffness set the contact-force fluctuation decreases remarkably; the split motor stays below the integral motor.", _c_low_force),
    Claim("III.D-2", "§III.D", "Fig. 9 (Table III)", "The difference between them is about 40 N.", _c_difference_40, "≈ 40 N"),
    Claim("III.D-3", "§III.D", "Fig. 10 (Table III)", "The body acceleration decreases dramatically too; the maxima of the two structures are subequal.", _c_low_accel),
    Claim("III.D-4", "§III.D", "Fig. 11 (Table III)", "The maxima of the body vertical force of the two structures differ little.", _c_low_body_force),
    Claim("III.D-5", "§III.D", "Figs. 9–11", "With low stiffness the larger unsprung mass of the integral motor has less influence on road holding and comfort.", _c_low_less_influence),
    Claim("IV.B-1", "§IV.B", "Fig. 13", "Suspending the motor improves road holding a lot: the contact-force peak is smaller than the detached motor's.",
          _c_susp("contact_force_total", "N", "yes if the suspended motor's peak Ft is below both 2-DOF structures'", 1.0)),
    Claim("IV.B-2", "§IV.B", "Fig. 14", "The body acceleration with the suspended motor is much smaller than with the integral and the detached motor.",
          _c_susp("body_accel", "m/s²", "yes if the suspended motor's peak body acceleration is at least 20 % below both 2-DOF structures' (our reading of 'much smaller')", 0.8)),
    Claim("IV.B-3", "§IV.B", "Fig. 15", "The body vertical force fluctuation is decreased a lot by suspending the motor.",
          _c_susp("body_force", "N", "yes if the suspended motor's peak Fn is at least 20 % below both 2-DOF structures' (our reading of 'a lot')", 0.8)),
    Claim("IV.B-4", "§IV.B, §VI", "—", "The stiffness and damping of the suspended motor should match those of the wheel and the suspension.", _c_mount_should_match),
    Claim("V.C-1", "§V.C", "Fig. 19", "On the jump the vertical acceleration of the vehicle's mass centre is larger with the split motor than with the integral motor.", _c_jump("cg_accel"), "0.1 m jump at 6 s, down from 6.5 s"),
    Claim("V.C-2", "§V.C", "Fig. 20", "On the jump the wheel-centre acceleration is larger with the split motor too.", _c_jump("wheel_accel_fl")),
    Claim("V.D-1", "§V.D", "Fig. 22", "On the 15 Hz sine road the mass-centre acceleration is lower with the integral motor.", _c_sine(15.0, "cg_accel", True), "15 Hz"),
    Claim("V.D-2", "§V.D", "Fig. 23", "On the 15 Hz sine road the wheel-centre acceleration is lower with the integral motor.", _c_sine(15.0, "wheel_accel_fl", True), "15 Hz"),
    Claim("V.D-3", "§V.D", "Figs. 6–7", "15 Hz is above the resonant frequency of the vehicle and wheel vibration system.", _c_resonance_reasoning),
    Claim("V.D-4", "§V.D", "Fig. 7", "At 15 Hz the quarter car too gives the integral motor a lower body acceleration than the split motor.", _c_quarter_at(15.0, True)),
    Claim("V.E-1", "§V.E", "Fig. 25", "On the 10 Hz sine road the mass-centre acceleration is higher with the integral motor.", _c_sine(10.0, "cg_accel", False), "10 Hz"),
    Claim("V.E-2", "§V.E", "Fig. 26", "On the 10 Hz sine road the wheel-centre acceleration is higher with the integral motor.", _c_sine(10.0, "wheel_accel_fl", False), "10 Hz"),
    Claim("V.E-3", "§V.E", "Fig. 7", "At 10 Hz the quarter car too gives the integral motor a higher body acceleration than the split motor.", _c_quarter_at(10.0, False)),
    Claim("V.E-4", "§V.E, abstract", "Figs. 22–26", "The fluctuation amplitude of vibration at the high excitation frequency is much bigger than at the low one.", _c_high_vs_low),
    Claim("VI-1", "§V.E, §VI, abstract", "—", "The integral motor is an acceptable concept at a lower cost than the suspended motor.", _c_integral_cheaper),
)
