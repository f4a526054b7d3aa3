"""``mounttune response``: sine-road frequency responses, peaks and resonances, with plots."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import InputError, check_positive
from ..metrics.response import FrequencyResponse, frequency_response, modes
from ..models.quarter import PRESET_NOTES
from ..report.files import check_output_file
from ..report.tables import format_table, print_json
from ._car import add_car_arguments, car_from_args, finite_float, motors_from_args

__all__ = ["add_arguments", "default_plot", "MAX_POINTS", "METHOD", "MIN_POINTS", "run"]

MIN_POINTS = 10
MAX_POINTS = 1_000_000

METHOD = (
    "exact steady-state amplitude |Y(j2πf)/X0(j2πf)|·amplitude from the transfer polynomials; "
    "peaks refined to ~1e-8 relative frequency"
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_car_arguments(p, multiple_motors=True, mount=True)
    p.add_argument("--fmin", type=finite_float, default=0.5, help="lowest frequency, Hz (default 0.5)")
    p.add_argument("--fmax", type=finite_float, default=30.0, help="highest frequency, Hz (default 30)")
    p.add_argument("--amplitude", type=finite_float, default=0.005, help="sine road amplitude, m (default 0.005)")
    p.add_argument("--points", type=int, default=2000, help="log-spaced frequencies (default 2000)")
    p.add_argument("--plot", type=Path, help="PNG path (default results/response-<car>.png)")
    p.add_argument("--no-plot", action="store_true", help="write no figure")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _validate(args: argparse.Namespace) -> None:
    check_positive("--fmin", args.fmin, "Hz")
    check_positive("--fmax", args.fmax, "Hz")
    if not args.fmin < args.fmax:
        raise InputError("--fmin", args.fmin, f"be < --fmax ({args.fmax} Hz)")
    check_positive("--amplitude", args.amplitude, "m")
    if not MIN_POINTS <= args.points <= MAX_POINTS:
        # each frequency costs one complex polynomial evaluation per output and motor, and the table,
        # JSON and figure hold them all: 1e6 takes seconds, 1e8 minutes and gigabytes
        raise InputError("--points", args.points, f"be an integer with {MIN_POINTS} <= points <= {MAX_POINTS}")
    if args.plot is not None:
        if args.no_plot:
            raise InputError("--plot", str(args.plot), "not be combined with --no-plot")
        check_output_file(args.plot, "--plot")
    elif not args.no_plot:
        check_output_file(default_plot(args), "plot path (default; set --plot or --no-plot)")


def default_plot(args: argparse.Namespace) -> Path:
    """Where the figure goes without ``--plot``: ``results/response-<car>.png``."""
    return Path("results") / f"response-{args.car}.png"


def _summary(fr: FrequencyResponse) -> dict[str, Any]:
    peaks = fr.peaks()
    freqs, zetas = modes(fr.car)
    return {
        "car": None,
        "motor": fr.car.motor,
        "params": fr.car.params(),
        **({"mount": fr.car.mount_table()} if fr.car.mount is not None else {}),
        "peaks": {
            name: {
                "value": pk.value,
                "frequency_hz": pk.frequency_hz,
                "unit": fr.units[name],
                "at_band_edge": pk.at_band_edge,
            }
            for name, pk in peaks.items()
        },
        "modes": [{"frequency_hz": f, "damping_ratio": z} for f, z in zip(freqs, zetas)],
    }


def run(args: argparse.Namespace) -> int:
    motors = motors_from_args(args)
    _validate(args)
    cars = {m: car_from_args(args, m) for m in motors}
    responses = {
        m: frequency_response(car, amplitude=args.amplitude, fmin=args.fmin, fmax=args.fmax, points=args.points)
        for m, car in cars.items()
    }
    summaries = {m: _summary(fr) | {"car": args.car} for m, fr in responses.items()}
    plot_path = None
    if not args.no_plot:
        from ..report.files import save_figure
        from ..report.plots_response import response_figure

        outputs = list(responses[motors[-1]].amplitude)
        ordered = [o for o in ("contact_force", "body_accel", "body_force", "suspension_travel", "wheel_accel", "motor_rattle") if any(o in fr.amplitude for fr in responses.values())]
        ordered += [o for o in outputs if o not in ordered]
        title = f"{args.car}: sine road {args.amplitude * 1000:g} mm, {args.fmin:g}-{args.fmax:g} Hz"
        plot_path = save_figure(response_figure(responses, ordered, title), args.plot or default_plot(args), field="--plot")
    common = {
        "road_amplitude": args.amplitude,
        "band_hz": [args.fmin, args.fmax],
        "method": METHOD,
        "preset_note": PRESET_NOTES[args.car],
        "plot": str(plot_path) if plot_path else None,
    }
    if args.json:
        if len(motors) == 1:
            print_json(summaries[motors[0]] | common)
        else:
            print_json({"configurations": summaries} | common)
        return 0
    print(f"{args.car}: {PRESET_NOTES[args.car]}")
    print(f"sine road {args.amplitude * 1000:g} mm, {args.fmin:g}-{args.fmax:g} Hz; {METHOD}")
    for m, s in summaries.items():
        params = ", ".join(f"{k}={v:g}" for k, v in s["params"].items() if k in cars[m].parameter_names())
        mount = cars[m].mount
        print(f"\n[{m}] {params}" + (f"; {mount.layout} mount" if mount is not None else ""))
        rows = [
            [name, float(pk["value"]), pk["unit"], float(pk["frequency_hz"]), "band edge" if pk["at_band_edge"] else ""]
            for name, pk in s["peaks"].items()
        ]
        print(format_table(["output", "peak", "unit", "at Hz", ""], rows))
        print("modes: " + ", ".join(f"{md['frequency_hz']:.3g} Hz (ζ={md['damping_ratio']:.2f})" for md in s["modes"]))
    if plot_path:
        print(f"\nplot: {plot_path}")
    return 0
