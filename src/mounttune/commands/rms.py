"""``mounttune rms``: RMS responses over an ISO 8608 road, comfort (ISO 2631 Wk) and road holding."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..metrics.comfort import WK_OUTPUT
from ..metrics.exact import EXACT
from ..metrics.rms import RmsResult, rms
from ..report.tables import format_table, print_json
from ..road.spectrum import ISO_CLASSES, RoadSpectrum
from ..units import describe
from ._car import add_car_arguments, car_from_args, finite_float, motors_from_args

if TYPE_CHECKING:
    from ..metrics.validity import ValidityWarning

__all__ = ["add_arguments", "run", "spectrum_from_args"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_car_arguments(p, multiple_motors=True, mount=True)
    p.add_argument("--road-class", default="C", help="ISO 8608 class A-H at its geometric mean (default C)")
    p.add_argument("--road-level", default="mean", help="mean, lower or upper bound of the class (default mean)")
    p.add_argument("--gd-n0", type=finite_float, help="explicit Gd(n0) in m³ (overrides --road-class)")
    p.add_argument("--speed", type=finite_float, default=20.0, help="speed, m/s (default 20)")
    p.add_argument("--waviness", type=finite_float, default=2.0, help="ISO 8608 waviness w (default 2)")
    p.add_argument("--band", type=finite_float, nargs=2, metavar=("NMIN", "NMAX"), help="spatial band, cycles/m")
    p.add_argument("--iso-band", action="store_true", help="use ISO 8608's 0.011-2.83 cycles/m band")
    p.add_argument("--json", action="store_true", help="print {output: RMS} as JSON")
    p.add_argument("--detail", action="store_true", help="with --json: methods, error bounds, road holding, comfort")
    # whole vehicle (see _run_vehicle)
    p.add_argument(
        "--vehicle", help="whole vehicle: body preset (small-ev, decoupled) or a vehicle TOML file; "
        "exact RMS with the wheelbase delay (white road velocity only)",
    )
    p.add_argument(
        "--tracks", default=None,
        help="with --vehicle: left and right tracks independent (default), correlated (one signal) — both exact — "
        "or coherent (coherence exp(−rho·n·track), by quadrature with an error bound)",
    )
    p.add_argument(
        "--coherence-rho", type=finite_float, default=None,
        help="with --tracks coherent: rho of the coherence exp(−rho·n·track) (default 1, our choice)",
    )
    p.add_argument(
        "--seat", help="with --vehicle: a seat and occupant on the body, 'driver' (preset of our choice) or 'none'; "
        "default: the vehicle file's [seat] table, else none. Adds ISO 2631-1 comfort at the seat (Wk, We, a_v)",
    )


def spectrum_from_args(args: argparse.Namespace) -> RoadSpectrum:
    if args.road_class not in ISO_CLASSES:
        raise InputError("--road-class", args.road_class, "be one of " + ", ".join(ISO_CLASSES))
    if args.band and args.iso_band:
        raise InputError("--band", args.band, "not be combined with --iso-band")
    band = tuple(args.band) if args.band else ((0.011, 2.83) if args.iso_band else None)
    if args.gd_n0 is not None:
        return RoadSpectrum(args.gd_n0, args.speed, args.waviness, band, "custom")  # type: ignore[arg-type]
    return RoadSpectrum.iso(args.road_class, args.speed, args.waviness, band, args.road_level)  # type: ignore[arg-type]


def validity(res: RmsResult) -> list[ValidityWarning]:
    """The linear model's validity warnings for a quarter-car RMS result (:mod:`mounttune.metrics.validity`)."""
    from ..metrics.validity import spectral_warnings  # the table's and --detail's, not --json's (start-up)

    return spectral_warnings(res.values, res.static_load)


def vehicle_validity(res: Any) -> list[ValidityWarning]:
    """The same per wheel of a whole-vehicle RMS result (outputs ``<name>_<corner>``)."""
    from ..metrics.validity import vehicle_spectral_warnings

    return vehicle_spectral_warnings(res)


def _print_validity(warnings: dict[str, list[ValidityWarning]]) -> None:
    """One line per warning after the table, or one line saying the linear model holds."""
    from ..metrics.validity import LIFT_OFF_LIMIT

    for m, ws in warnings.items():
        for w in ws:
            print(f"WARNING ({m}): {w.message}")
        if not ws:
            print(
                f"linear model ({m}): ok — Gaussian lift-off probability ≤ {LIFT_OFF_LIMIT:g}, "
                "3σ suspension travel and motor rattle within the default clearance and rattle space"
            )


def _road_detail(spectrum: RoadSpectrum) -> dict[str, Any]:
    """The road of a ``--detail`` report, with the PSD convention stated."""
    return {
        "gd_n0": spectrum.gd_n0,
        "speed": spectrum.speed,
        "waviness": spectrum.waviness,
        "band": spectrum.band,
        "convention": "single-sided PSD, n0 = 0.1 cycles/m",
    }


def _detail(res: RmsResult) -> dict[str, Any]:
    return {
        "rms": res.values,
        "units": res.units,
        "definitions": {n: describe(n) for n in res.values},
        "method": res.method,
        "rel_error_bound": res.rel_error,
        "road_holding": res.road_holding() | {"static_load": res.static_load},
        "comfort": res.comfort(),
        "road": _road_detail(res.spectrum),
        "validity": [w.as_dict() for w in validity(res)],
    }


def run(args: argparse.Namespace) -> int:
    if args.detail and not args.json:
        raise InputError("--detail", True, "be used with --json (the table always shows methods and road holding)")
    if getattr(args, "vehicle", None) is not None:
        return _run_vehicle(args)
    for flag, value in (("--tracks", args.tracks), ("--seat", args.seat), ("--coherence-rho", args.coherence_rho)):
        if value is not None:  # whole-vehicle options: the quarter car has one track and no seat
            raise InputError(flag, value, "be used with --vehicle (the quarter car has one track and no seat)")
    spectrum = spectrum_from_args(args)
    motors = motors_from_args(args)
    cars = {m: car_from_args(args, m) for m in motors}
    results = {m: rms(car, spectrum) for m, car in cars.items()}
    if args.json:
        if args.detail:
            payload: Any = {
                m: _detail(r) | {"params": cars[m].params()} | ({"mount": cars[m].mount_table()} if cars[m].mount is not None else {})
                for m, r in results.items()
            }
        else:
            payload = {m: r.values for m, r in results.items()}
        print_json(payload[motors[0]] if len(motors) == 1 else payload)
        return 0
    print(spectrum.describe())
    exact = spectrum.is_white_velocity
    print(
        "method: "
        + (
            f"{EXACT} (white road velocity); inf marks outputs that the tyre damper c1 makes infinite under "
            "white road velocity — use --iso-band or --band for a finite band-limited value"
            if exact
            else "quadrature (Gauss-Legendre on log-f panels), relative error bound per value"
        )
    )
    names: list[str] = []
    for r in results.values():
        names += [n for n in r.values if n not in names]
    headers = ["output", "unit"] + motors + ([] if exact else ["est. rel. error"])
    rows: list[list[Any]] = []
    for n in names:
        unit = next(r.units[n] for r in results.values() if n in r.units)
        vals = [float(results[m].values[n]) if n in results[m].values else "-" for m in motors]
        err = [] if exact else [max(r.rel_error.get(n, 0.0) for r in results.values())]
        rows.append([n, unit] + vals + err)
    for key in ("dynamic_load_ratio", "lift_off_probability"):
        rows.append([key, "-"] + [float(results[m].road_holding()[key]) for m in motors] + ([] if exact else [""]))
    print(format_table(headers, rows))
    _print_validity({m: validity(r) for m, r in results.items()})
    print("contact_force is the tyre spring force k1·(x1−x0); contact_force_total is the seed's Ft = k1·(x1−x0) + c1·(ẋ1−ẋ0)")
    for m in motors:
        aw = float(results[m].values[WK_OUTPUT])
        print(f"ISO 2631-1 comfort ({m}): a_w = {aw:.3g} m/s² -> {results[m].comfort()}")
    return 0


# ----- whole vehicle ------------------------------------------------------------------------------
def _run_vehicle(args: argparse.Namespace) -> int:
    """``mounttune rms --vehicle NAME``: the exact whole-vehicle table (same conventions as above)."""
    from ..metrics.vehicle_coherent import COHERENT_QUADRATURE
    from ..metrics.vehicle_exact import EXACT_DELAY
    from ..metrics.vehicle_rms import (
        COMFORT_OUTPUT,
        VEHICLE_TRACKS,
        VehicleRmsResult,
        vehicle_rms,
    )
    from ..road.coherence import DEFAULT_RHO, TrackCoherence
    from .simulate import vehicle_from_args

    if args.tracks is None:
        args.tracks = "independent"
    if args.tracks not in VEHICLE_TRACKS:
        raise InputError("--tracks", args.tracks, "be one of " + ", ".join(VEHICLE_TRACKS))
    coherent = args.tracks == "coherent"
    rho = getattr(args, "coherence_rho", None)
    if rho is not None and not coherent:
        raise InputError("--coherence-rho", rho, "be used with --tracks coherent")
    if rho is not None and not rho > 0:
        raise InputError("--coherence-rho", rho, "be > 0")
    spectrum = spectrum_from_args(args)
    if not spectrum.is_white_velocity:
        raise InputError(
            "--vehicle", args.vehicle,
            "be used with white road velocity (w = 2, no --band/--iso-band): the whole-vehicle RMS is exact only there",
        )
    motors = motors_from_args(args)
    results: dict[str, VehicleRmsResult] = {}
    specs = {}
    for m in motors:
        specs[m] = vehicle_from_args(args, m)  # with --seat
        coherence = TrackCoherence.exponential(specs[m].track, DEFAULT_RHO if rho is None else rho) if coherent else None
        results[m] = vehicle_rms(specs[m], m, spectrum, tracks=args.tracks, coherence=coherence)
    if args.json:
        if args.detail:
            payload: Any = {m: _vehicle_detail(r) | {"vehicle": specs[m].name, "vehicle_source": specs[m].source} for m, r in results.items()}
        else:
            payload = {m: r.values for m, r in results.items()}
        print_json(payload[motors[0]] if len(motors) == 1 else payload)
        return 0
    first = results[motors[0]]
    print(f"vehicle: {specs[motors[0]].name} — {specs[motors[0]].source}")
    print(spectrum.describe())
    if coherent:
        assert first.coherence is not None
        print(
            f"method: {COHERENT_QUADRATURE}: rear wheels {first.delay:.4g} s behind the front, left/right "
            f"{first.coherence.describe()}; error bound per value (relative, of the RMS); inf marks outputs that "
            "are infinite under white road velocity (tyre damper c1 feedthrough; roll angle, whose static part "
            "follows the height difference of the tracks)"
        )
    else:
        print(
            f"method: {EXACT_DELAY}: rear wheels {first.delay:.4g} s behind the front (wheelbase/speed), "
            f"{args.tracks} left and right tracks; inf marks outputs that are infinite under white road velocity "
            "(tyre damper c1 feedthrough; roll angle on independent tracks)"
        )
    names: list[str] = []
    for r in results.values():
        names += [n for n in r.values if n not in names]
    rows: list[list[Any]] = []
    for n in names:
        unit = next(r.units[n] for r in results.values() if n in r.units)
        vals = [float(results[m].values[n]) if n in results[m].values else "-" for m in motors]
        err = [max(0.5 * float(r.rel_error[n]) for r in results.values() if n in r.rel_error)] if coherent else []
        rows.append([n, unit] + vals + err)
    holding = {m: r.road_holding() for m, r in results.items()}
    for key in holding[motors[0]]:
        rows.append([key, "-"] + [float(holding[m][key]) for m in motors] + ([""] if coherent else []))
    print(format_table(["output", "unit"] + motors + (["rel. error bound"] if coherent else []), rows))
    _print_validity({m: vehicle_validity(r) for m, r in results.items()})
    print("contact_force_<c> is the tyre spring force k1·(x1−x0); dynamic_load_ratio and lift_off_probability without a corner are the worst wheel's")
    for m in motors:
        seat = specs[m].seat
        if seat is not None and COMFORT_OUTPUT in results[m].values:
            print(
                f"ISO 2631-1 comfort at the seat ({m}; {seat.name}): a_v = {float(results[m].values[COMFORT_OUTPUT]):.3g} m/s² "
                f"-> {results[m].comfort()} (axes z, rx, ry of the standard's twelve: a lower bound of its a_v)"
            )
    return 0


def _vehicle_detail(res: Any) -> dict[str, Any]:
    from ..metrics.vehicle_rms import COMFORT_OUTPUT

    return {
        "rms": res.values,
        "units": res.units,
        "definitions": {n: describe(n) for n in res.values},
        "method": res.method,
        "rel_error_estimate": res.rel_error,
        "variance_parts": {"direct": res.direct, "cross": res.cross},
        "road_holding": res.road_holding() | {"static_load": res.static_load},
        "tracks": res.tracks,
        "coherence": res.coherence.describe() if res.coherence is not None else None,
        "comfort": res.comfort() if COMFORT_OUTPUT in res.values else None,
        "validity": [w.as_dict() for w in vehicle_validity(res)],
        "delay_s": res.delay,
        "road": _road_detail(res.spectrum),
    }
