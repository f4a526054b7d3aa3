"""``mounttune simulate``: drive the whole vehicle over a road and report peak and RMS responses."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, check_positive
from ..models.nonsmooth import NonSmooth
from ..models.quarter import MOTOR_POSITIONS
from ..models.vehicle import (
    PRESET_NOTES,
    SEAT_PRESETS,
    VehicleSpec,
    load_vehicle,
    vehicle_preset,
)
from ..report.files import check_output_dir, check_output_file, write_set
from ..report.tables import format_table, jsonable, print_json
from ..road.profiles import ROAD_CHOICES, MeasuredRoad, RandomRoad, RoadProfile, parse_road
from ..simulate.vehicle_run import (
    GROUPED,
    SEAT,
    SEAT_WEIGHTED,
    SINGLE,
    VehicleRun,
    simulate_vehicle,
    summary,
)
from ._car import add_car_arguments, as_flag_error, finite_float, motors_from_args

__all__ = [
    "add_arguments", "add_nonsmooth_arguments", "check_out_dir", "CORNER_OVERRIDES", "MAX_NONSMOOTH_STEPS", "MAX_STEPS",
    "MAX_TRACE_STEPS", "METHOD",
    "nonsmooth_from_args", "NONSMOOTH_METHOD", "print_validity", "run", "simulate_with_validity",
    "traces_csv", "vehicle_from_args", "write_out_dir",
]

METHOD = "exact discretisation (first-order hold on the sampled road); statistics exact for the sampled traces"
NONSMOOTH_METHOD = (
    "exact piecewise-linear simulation (first-order hold on the sampled road, exact discretisation within each "
    "contact/stop mode, switching times by bisection on the exact solution); statistics exact for the sampled traces"
)
CORNER_OVERRIDES = ("k1", "c1", "k2", "c2", "k3", "c3")
MAX_STEPS = 5_000_000  # a linear run (simulate_vehicle's own cap): 2e5 steps take ~1 s
MAX_NONSMOOTH_STEPS = 200_000  # a non-smooth run: ~0.3 ms per step (50 s at the cap, 200 s of road at dt 1 ms)
MAX_TRACE_STEPS = 200_000  # --out: 2e5 steps write ~135 MB of CSV per configuration in ~30 s


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = (
        "--m1, --m2 and --m3 are refused here: the quarter car's m1 and m2 mean different bodies for each motor "
        "position (m1 holds the motor when it is integral, m2 when it is detached), so the vehicle's masses are "
        "set by name in a --vehicle TOML file (m_wheel, m_motor, sprung_mass, inertias); the stiffness and "
        "damping flags apply to all four corners."
    )
    add_car_arguments(parser, multiple_motors=True)
    parser.add_argument(
        "--vehicle", default="small-ev",
        help=f"body preset ({', '.join(PRESET_NOTES)}) or a vehicle TOML file (default small-ev)",
    )
    parser.add_argument(
        "--seat", help="a seat and occupant on the body, 'driver' (preset of our choice) or 'none'; default: the "
        "vehicle file's [seat] table, else none. Adds the seat's acceleration and cushion travel, their ISO 2631-1 "
        "weighted accelerations (Wk, We) and a_v",
    )
    parser.add_argument("--road", default="jump", help=f"road: {ROAD_CHOICES} (default jump)")
    parser.add_argument("--speed", type=finite_float, default=20.0, help="speed (m/s, default 20)")
    parser.add_argument("--duration", type=finite_float, help="simulated time (s; default per road: jump 10, sine 5, iso 20)")
    parser.add_argument("--dt", type=finite_float, default=1e-3, help="sample step (s, default 0.001)")
    parser.add_argument("--from", dest="t_from", type=finite_float, default=0.0, help="start of the statistics window (s)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--plot", metavar="PATH", help="write a time-trace figure (PNG/PDF/SVG)")
    add_nonsmooth_arguments(parser)


def vehicle_from_args(args: argparse.Namespace, motor: str) -> VehicleSpec:
    """The validated vehicle for ``motor`` with the corner overrides and the ``--seat`` of the command
    line (``simulate`` and ``rms --vehicle``: a preset replaces a vehicle file's ``[seat]``, ``none``
    removes it; without the flag the vehicle's own seat, if any, stays)."""
    seat_choice = getattr(args, "seat", None)
    if seat_choice is not None and seat_choice not in ("none", *SEAT_PRESETS):
        raise InputError("--seat", seat_choice, "be one of none, " + ", ".join(SEAT_PRESETS))
    for name in ("m1", "m2", "m3"):
        if getattr(args, name, None) is not None:
            raise InputError(f"--{name}", getattr(args, name), "not be given to simulate; set masses in a --vehicle file")
    for name in ("mount", "b3"):  # rms --vehicle has these flags; the vehicle's mounts are Kelvin–Voigt k3/c3
        if getattr(args, name, None) is not None:
            raise InputError(f"--{name}", getattr(args, name), "not be used with --vehicle (the whole-vehicle model has Kelvin–Voigt k3/c3 mounts only)")
    overrides: dict[str, float] = {}
    for name in CORNER_OVERRIDES:
        value = getattr(args, name, None)
        if value is not None:
            if math.isnan(value):
                raise InputError(f"--{name}", value, "be a number, not NaN")
            overrides[name] = value
    from_file = args.vehicle.lower().endswith(".toml")
    try:  # the body and corners: a bad value is named where it was written (the file, or a flag)
        if from_file:
            spec = load_vehicle(args.vehicle, motor)
        else:
            spec = vehicle_preset(args.vehicle, args.car, motor)
    except InputError as exc:
        raise as_flag_error(exc, args, source=args.vehicle if from_file else None) from None
    try:  # the corner flags on top
        spec = spec.with_(**overrides) if overrides else spec
    except InputError as exc:
        raise as_flag_error(exc, args) from None
    if seat_choice is not None:
        spec = spec.with_(seat=None if seat_choice == "none" else SEAT_PRESETS[seat_choice])
    return spec


def _modes(spec: VehicleSpec, motor: str) -> list[dict[str, Any]]:
    return [
        {"mode": m.label, "frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio}
        for m in spec.modes(motor)
    ]


def _check_window(args: argparse.Namespace, road: RoadProfile, spec: VehicleSpec, speed: float, nonlinear: bool = False) -> None:
    """The time window, checked with the user's flags before anything is simulated.

    Without ``--duration`` a measured profile sets it: the profile must then be longer than the
    wheelbase (both axles start on it) by at least two steps; with it, the front wheels must not
    run past the profile's end. The steps are capped before any work: :data:`MAX_STEPS` for a
    linear run, :data:`MAX_NONSMOOTH_STEPS` for a non-smooth one, :data:`MAX_TRACE_STEPS` with
    ``--out`` (the traces are written in full).
    """
    if args.duration is None and isinstance(road, MeasuredRoad):
        length = float(road.distance[-1] - road.distance[0])
        need = spec.wheelbase + 2 * args.dt * speed
        if length < need:
            raise InputError(
                f"profile length of --road {args.road}", length,
                f"be at least the wheelbase {spec.wheelbase:g} m plus two steps ({need:g} m), or give --duration",
            )
    if args.duration is not None and isinstance(road, MeasuredRoad):
        end = road.default_duration(speed, spec.wheelbase)
        if args.duration > end + 0.5 * args.dt:  # past the profile the height would be held: not measured road
            raise InputError("--duration", args.duration, f"be at most {end:g} s, when the front wheels reach the end of --road "
                             f"{args.road} at {speed:g} m/s (both axles start on the profile; it holds no road beyond)")
    duration = args.duration if args.duration is not None else road.default_duration(speed, spec.wheelbase)
    if args.t_from > duration:
        raise InputError("--from", args.t_from, f"be at most the simulated time {duration:g} s (--duration)")
    steps = int(round(duration / args.dt))
    if steps < 2:
        raise InputError("--duration" if args.duration is not None else f"the default duration of --road {args.road}", duration,
                         f"be at least 2 steps of --dt {args.dt:g} s ({2 * args.dt:g} s)")
    caps = [(MAX_STEPS, "a linear run's cap")]
    if nonlinear:
        caps.append((MAX_NONSMOOTH_STEPS, "with --nonlinear or a [nonlinear] table: a non-smooth run costs ~0.3 ms per step"))
    if args.out:
        caps.append((MAX_TRACE_STEPS, "with --out: every sample of every output is written, ~0.7 kB per step"))
    cap, why = min(caps)
    if steps > cap:
        field = "--duration" if args.duration is not None else f"the default duration of --road {args.road}"
        raise InputError(field, duration, f"be at most {cap * args.dt:g} s, {cap} steps of --dt {args.dt:g} s ({why})")


def run(args: argparse.Namespace) -> int:
    motors = motors_from_args(args, default="suspended")
    speed = check_positive("--speed", args.speed, "m/s")
    check_positive("--dt", args.dt, "s")
    if args.duration is not None:
        check_positive("--duration", args.duration, "s")
    if not (math.isfinite(args.t_from) and args.t_from >= 0):
        raise InputError("--from", args.t_from, "be a finite number >= 0 s")
    if args.plot is not None:
        check_output_file(args.plot, "--plot")
    road = parse_road(args.road)
    out_dir = check_out_dir(args)
    ns = nonsmooth_from_args(args)
    specs = {motor: vehicle_from_args(args, motor) for motor in motors}
    for spec in specs.values():
        _check_window(args, road, spec, speed, nonlinear=ns is not None)
    runs: list[VehicleRun] = []
    extras: dict[str, dict[str, Any]] = {}
    for motor, spec in specs.items():
        run_, extras[motor] = simulate_with_validity(spec, motor, road, speed, args, ns)
        runs.append(run_)
    reports = {run_.motor: {**_report(run_), **extras[run_.motor]} for run_ in runs}
    if args.plot:
        from ..report.plots_vehicle import save, trace_figure

        outs = ["cg_accel", "wheel_accel_fl", "contact_force_total_fl"]
        if any(r.motor == "suspended" for r in runs):
            outs.append("motor_rattle_fl")
        save(trace_figure(runs, outs), args.plot)  # the path was checked before the runs
    from ..review.results import __version__

    common = {
        "mounttune_version": __version__,  # in summary.json: which mounttune wrote the folder
        "road": road.description,
        "speed_m_s": speed,
        "duration_s": float(runs[0].result.t[-1]),
        "dt_s": args.dt,
        "statistics_from_s": args.t_from,
        "method": METHOD if ns is None else NONSMOOTH_METHOD,
    }
    band_note = random_road_note(road, speed)
    if band_note:
        common["random_road_band"] = band_note
    document = {**common, **reports[runs[0].motor]} if len(runs) == 1 else {**common, "configurations": reports}
    if out_dir is not None:
        written = write_out_dir(out_dir, runs, document)
    if args.json:
        print_json(document)
        return 0
    _print_tables(runs, reports, road.description, speed)
    if band_note:
        print(f"\nnote: {band_note}")
    print_validity(reports)
    if out_dir is not None:
        print("written: " + ", ".join(str(p) for p in written))
    if args.plot:
        print(f"figure: {Path(args.plot)}")
    return 0


def random_road_note(road: RoadProfile, speed: float) -> str | None:
    """What an ISO random road's RMS values converge to (None for another road): the road is a sum
    of sinusoids inside its spatial band, so its long-run RMS is the band-limited spectrum's, a few
    percent below the white-velocity (unbounded band) values of ``mounttune rms``."""
    if not isinstance(road, RandomRoad):
        return None
    lo, hi = road.band
    return (f"the ISO random road is band-limited to {lo:g}–{hi:g} cycles/m ({lo * speed:.3g}–{hi * speed:.3g} Hz at "
            f"{speed:g} m/s): its RMS values converge to the band-limited spectrum's (the quarter car's: `mounttune rms "
            "--iso-band`), not to the white-velocity values of `mounttune rms` (no band) — for the seed-low suspended "
            "motor the band lowers the exact RMS contact force by 3.3 %")


def _report(run_: VehicleRun) -> dict[str, Any]:
    spec = run_.spec
    loads = spec.static_wheel_loads(run_.motor)
    return {
        "motor": run_.motor,
        "vehicle": spec.name,
        "vehicle_source": spec.source,
        "degrees_of_freedom": len(spec.network(run_.motor).coordinates),
        "static_wheel_loads_N": {c: float(np.ravel(v)[0]) for c, v in loads.items()},
        "modes": _modes(spec, run_.motor),
        **({} if spec.seat is None else {"seat": _seat(spec)}),
        **summary(run_.result),
    }


def _seat(spec: VehicleSpec) -> dict[str, Any]:
    """The seat's values (SI units) beside its simulated outputs."""
    seat = spec.seat
    assert seat is not None
    return {"name": seat.name, "k_N_m": seat.k, "c_Ns_m": seat.c, "mass_kg": seat.mass, "x_m": seat.x, "y_m": seat.y,
            "outputs": "seat_accel: the occupant's vertical acceleration (m/s², unweighted); seat_travel: the cushion's "
            "travel, occupant minus the body point under the seat (m); seat_accel_wk, pitch_accel_we, roll_accel_we (linear runs, not --nonlinear): "
            "ISO 2631-1 Wk on seat_accel and We on the body's pitch and roll acceleration (the filters of rms --vehicle "
            "--seat appended to the car's state); seat_comfort_av: the vibration total value of their RMS over the "
            "statistics window (m/s²), a lower bound of the standard's twelve-axis a_v"}


def _print_tables(runs: list[VehicleRun], reports: dict[str, dict[str, Any]], road: str, speed: float) -> None:
    spec = runs[0].spec
    print(f"vehicle: {spec.name} — {spec.source}")
    print(f"road: {road} at {speed:g} m/s; {METHOD}")
    seat = spec.seat
    if seat is not None:
        print(f"seat: {seat.name}, k = {seat.k:.6g} N/m, c = {seat.c:.6g} N·s/m, occupant {seat.mass:g} kg at "
              f"x = {seat.x:g} m, y = {seat.y:g} m from the body's mass centre (seat_accel unweighted)")
    for run_ in runs:
        rep = reports[run_.motor]
        loads = ", ".join(f"{c} {v:.0f}" for c, v in rep["static_wheel_loads_N"].items())
        print(f"\n{run_.motor} motor, {rep['degrees_of_freedom']} DOF; static wheel loads (N, exact): {loads}")
        print(format_table(["mode", "f (Hz)", "zeta"], [[m["mode"], m["frequency_hz"], m["damping_ratio"]] for m in rep["modes"]]))
    headers = ["quantity", "unit"] + [f"{r.motor} {k}" for r in runs for k in ("peak", "rms")]
    rows = []
    for name in SINGLE + SEAT + SEAT_WEIGHTED + GROUPED:
        if not any(name in reports[r.motor] for r in runs):
            continue
        unit = next(reports[r.motor][name]["unit"] for r in runs if name in reports[r.motor])
        label = f"{name} (worst wheel)" if name in GROUPED else name
        row: list[Any] = [label, unit]
        for r in runs:
            entry = reports[r.motor].get(name)
            row += [entry["peak"], entry["rms"]] if entry else ["-", "-"]
        rows.append(row)
    print()
    print(format_table(headers, rows))
    for r in runs:
        av = reports[r.motor].get("seat_comfort_av")
        if av is not None:
            print(f"ISO 2631-1 comfort at the seat ({r.motor}; simulated): a_v = {av['rms']:.3g} m/s² -> {av['comfort']} "
                  "(RMS of the Wk/We-weighted traces over the statistics window; axes z, rx, ry of the standard's twelve: "
                  "a lower bound of its a_v)")


# ----- non-smooth elements, validity flags and --out (issue 11) ----------------------------------
def add_nonsmooth_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--nonlinear", action="store_true",
        help="switch on tyre lift-off, bump/rebound stops (±0.08 m) and motor end-stops (±0.015 m), stops 10x the "
        "spring they back; a [nonlinear] table in a --vehicle file sets them (and switches them on)",
    )
    parser.add_argument("--out", metavar="DIR", help="write traces_<motor>.csv, traces.png and summary.json into DIR")


def nonsmooth_from_args(args: argparse.Namespace) -> NonSmooth | None:
    """The non-smooth elements asked for: ``--nonlinear`` and/or a ``[nonlinear]`` table; None = linear."""
    table = None
    if args.vehicle.lower().endswith(".toml"):
        import tomllib

        try:
            table = tomllib.loads(Path(args.vehicle).read_text()).get("nonlinear")
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            table = None  # load_vehicle reports the file's problem
        if table is not None and not isinstance(table, dict):
            raise InputError("vehicle file [nonlinear]", table, "be a table")
    if table is not None:
        return NonSmooth.from_table(table)
    return NonSmooth() if args.nonlinear else None


def simulate_with_validity(
    spec: VehicleSpec, motor: str, road: Any, speed: float, args: argparse.Namespace, ns: NonSmooth | None
) -> tuple[VehicleRun, dict[str, Any]]:
    """One run (linear, or non-smooth when ``ns`` is given) and its JSON fields on the model's validity."""
    from ..simulate.validity import element_summary, linear_validity

    limits = ns or NonSmooth()
    clearance = limits.bump_clearance or limits.rebound_clearance or NonSmooth().bump_clearance
    rattle = limits.rattle_space or NonSmooth().rattle_space
    loads = spec.static_wheel_loads(motor)
    if ns is None:
        run_ = simulate_vehicle(spec, motor, road, speed, args.duration, args.dt, t_from=args.t_from)
        extra: dict[str, Any] = {"model": "linear"}
    else:
        from ..simulate.nonsmooth import simulate_vehicle_nonsmooth

        run_, nres = simulate_vehicle_nonsmooth(spec, motor, road, speed, ns, args.duration, args.dt, t_from=args.t_from)
        extra = {
            "model": "non-smooth",
            "nonlinear": {**ns.describe(), "event_tolerance_s": nres.event_tolerance, "switches": int(nres.event_time.size)},
            "nonlinear_per_wheel": element_summary(nres),
        }
    extra["validity"] = {
        "note": "from the traces of this run, at the samples: tyre tension = dynamic tyre force above the static load; "
        f"travel beyond ±{clearance:g} m; rattle beyond ±{rattle:g} m"
        + ("" if ns is None else " (non-smooth run: the tyre never pulls; travel beyond the clearance = on a stop)"),
        "per_wheel": linear_validity(run_.result, loads, clearance=float(clearance or 0.08), rattle_space=float(rattle or 0.015)),
    }
    extra["validity"]["linear_model_holds"] = not any(
        v["violated"] for w in extra["validity"]["per_wheel"].values() for v in w.values() if isinstance(v, dict)
    )
    return run_, extra


def print_validity(reports: dict[str, dict[str, Any]]) -> None:
    """One line per configuration and violated assumption (tables output)."""
    for motor, rep in reports.items():
        per = rep["validity"]["per_wheel"]
        lines = []
        for what in ("tyre_tension", "travel", "rattle"):
            wheels = [f"{w} from {e[what]['first_s']:.3f} s" for w, e in per.items() if what in e and e[what]["violated"]]
            if wheels:
                lines.append(f"  {what.replace('_', ' ')}: " + ", ".join(wheels))
        label = f"{motor} ({rep['model']})"
        print(f"\nvalidity, {label}: " + ("linear model holds" if not lines else "assumptions violated"))
        for line in lines:
            print(line)
        for wheel, entry in rep.get("nonlinear_per_wheel", {}).items():
            stops = {k: v["peak_force_N"] for k, v in entry.items() if isinstance(v, dict) and v["contacts"]}
            stop_text = ", ".join(f"{k} {v:.0f} N" for k, v in stops.items()) or "no stop contact"
            print(f"  {wheel}: airborne {entry.get('time_airborne_s', 0.0):.4f} s in {entry.get('liftoffs', 0)} lift-off(s); {stop_text}")


def check_out_dir(args: argparse.Namespace) -> Path | None:
    """The ``--out`` directory, checked before any work (nothing is created until the set is written)."""
    if not args.out:
        return None
    files = [f"traces_{m}.csv" for m in MOTOR_POSITIONS] + ["traces.png", "summary.json"]
    return check_output_dir(args.out, "--out", files)


def traces_csv(run_: VehicleRun) -> str:
    """Time (s), road height per wheel (m) and every output, one row per sample; units in the header."""
    import io

    res = run_.result
    if res.traces is None:
        raise ValueError("traces were not kept")
    header = ["t [s]"] + [f"{name} [m]" for name in res.inputs] + [f"{n} [{u}]" for n, u in zip(res.names, res.units)]
    data = np.column_stack([res.t, res.road.T, res.traces.T])
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt="%.17g")
    return buf.getvalue()


def write_out_dir(out: Path, runs: list[VehicleRun], document: dict[str, Any]) -> list[Path]:
    """Write the CSV traces, the figure and the JSON summary all-or-nothing (:func:`write_set`)."""
    import json

    from ..report.plots_vehicle import trace_figure

    names = ["cg_accel", "wheel_accel_fl", "contact_force_total_fl", "suspension_travel_fl"]
    if any(r.motor == "suspended" for r in runs):
        names.append("motor_rattle_fl")
    texts = {out / f"traces_{r.motor}.csv": traces_csv(r) for r in runs}
    texts[out / "summary.json"] = json.dumps(jsonable(document), indent=2, allow_nan=False)
    def text_writer(text: str) -> Callable[[Path], object]:
        return lambda tmp: tmp.write_text(text, encoding="utf-8")

    writers: dict[Path, Callable[[Path], object]] = {path: text_writer(text) for path, text in texts.items()}
    writers[out / "traces.png"] = lambda tmp: trace_figure(runs, names).savefig(tmp, dpi=120)
    return write_set(writers, "--out")
