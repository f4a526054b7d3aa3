"""``mounttune fit-mount``: fit a passive generalised Maxwell mount to a measured K*(f) table (cvxpy)."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..models.mount_fit import (
    COLUMNS,
    UNCERTAINTY_COLUMN,
    MountFit,
    fit_generalised_maxwell,
    read_mount_csv,
)
from ..models.mounts import mount_to_toml
from ..report.files import atomic_write_text, check_output_file, save_figure
from ..report.tables import format_table, print_json
from ._car import finite_float

__all__ = ["add_arguments", "run"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", metavar="DATA.csv", help=f"columns {', '.join(COLUMNS)} (SI), optionally {UNCERTAINTY_COLUMN}; '#' comments")
    p.add_argument("--terms", type=int, default=6, help="at most this many Maxwell elements (default 6)")
    p.add_argument("--fmin", type=finite_float, help="lowest frequency fitted, Hz (default: the data's)")
    p.add_argument("--fmax", type=finite_float, help="highest frequency fitted, Hz (default: the data's)")
    p.add_argument("--tolerance", type=finite_float, default=0.02,
                   help="required max relative error |K*fit − K*|/|K*| over the band (default 0.02); no file is written above it")
    p.add_argument("--no-dashpot", action="store_true", help="fit without the parallel dashpot c0 (classical generalised Maxwell)")
    p.add_argument("--static-stiffness", type=finite_float, metavar="N/m",
                   help="measured static stiffness K*(0): k0 is held at it (default: fitted, an extrapolation below the data)")
    p.add_argument("--out", metavar="MOUNT.toml", help="write the mount file that studies read")
    p.add_argument("--plot", metavar="PATH", help="figure of measured and fitted K', K'' and the relative error")
    p.add_argument("--json", action="store_true", help="print the fit as JSON (SI units)")


def _check_output(path: str | None, flag: str) -> Path | None:
    if path is None:
        return None
    p = Path(path)
    if p.is_dir():
        raise InputError(flag, path, "be a file path, not a directory")
    parent = p.parent if str(p.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise InputError(flag, path, "be in a directory")
    return p


def _payload(fit: MountFit, seconds: float) -> dict[str, Any]:
    m = fit.mount
    return {
        "k0": m.k0,
        "c0": m.c0,
        "elements": [{"k": k, "c": c, "relaxation_hz": fr} for (k, c), fr in zip(m.elements, fit.relaxation_hz)],
        "max_rel_error": fit.max_rel_error,
        "rms_rel_error": fit.rms_rel_error,
        "passive": fit.passive,
        "terms": fit.terms,
        "band_hz": list(fit.band_hz),
        "static_stiffness": {"measured": fit.static_measured, "note": fit.static_note},
        "per_frequency": {
            "frequency_hz": fit.freqs_hz,
            "storage_fit_n_per_m": fit.fitted.real,
            "loss_fit_n_per_m": fit.fitted.imag,
            "rel_error": fit.rel_error,
        },
        "car": {"k3": m.k0, "c3": m.low_frequency_damping},
        "fit_seconds": seconds,
    }


def _plot(fit: MountFit, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    f = fit.freqs_hz
    ax1.loglog(f, fit.measured.real, "o", ms=3, color="C0", label="K' measured")
    ax1.loglog(f, fit.measured.imag, "s", ms=3, color="C1", label="K'' measured")
    ax1.loglog(f, fit.fitted.real, "-", color="C0", label="K' fit")
    ax1.loglog(f, fit.fitted.imag, "-", color="C1", label="K'' fit")
    ax1.set_ylabel("dynamic stiffness (N/m)")
    ax1.legend()
    ax1.set_title(f"generalised Maxwell, {fit.terms} terms: max error {100 * fit.max_rel_error:.2f} %")
    ax2.semilogx(f, 100 * fit.rel_error, "-", color="C2")
    ax2.set_ylabel("|ΔK*|/|K*| (%)")
    ax2.set_xlabel("frequency (Hz)")
    fig.tight_layout()
    try:
        save_figure(fig, path)
    finally:
        plt.close(fig)


def run(args: argparse.Namespace) -> int:
    out = _check_output(args.out, "--out")
    plot = _check_output(args.plot, "--plot")
    data_path = Path(args.data).resolve()
    for flag, path in (("--out", out), ("--plot", plot)):
        if path is not None and path.resolve() == data_path:
            raise InputError(flag, str(path), "not be the measured data file (it would be overwritten)")
    if plot is not None:
        check_output_file(plot, "--plot")  # a figure suffix matplotlib writes, before any work
    if out is not None:
        check_output_file(out, "--out", ())  # a writable place, before any work
    if not (args.tolerance > 0):
        raise InputError("--tolerance", args.tolerance, "be a number > 0 (a relative error)")
    data = read_mount_csv(args.data)
    import cvxpy  # noqa: F401  (imported before the clock starts: ~1.5 s on its own)

    start = time.perf_counter()
    fit = fit_generalised_maxwell(data, args.terms, args.fmin, args.fmax, parallel_damper=not args.no_dashpot,
                                  static_stiffness=args.static_stiffness)
    seconds = time.perf_counter() - start
    if not fit.max_rel_error <= args.tolerance:
        worst = float(fit.freqs_hz[int(np.argmax(fit.rel_error))])
        raise InputError(
            "fit", f"{100 * fit.max_rel_error:.3g} % at {worst:g} Hz",
            f"reach a max relative error <= {100 * args.tolerance:g} % with at most {args.terms} terms "
            f"over {fit.band_hz[0]:g}-{fit.band_hz[1]:g} Hz (try more --terms or a larger --tolerance; no file written)",
        )
    if not fit.passive:  # cannot happen with non-negative coefficients; refuse rather than write
        raise InputError("fit", "K'' < 0", "be passive")
    if out is not None:
        header = [
            f"mounttune mount: generalised Maxwell fitted by `mounttune fit-mount` from {data.source}",
            "K*(s) = k0 + c0 s + sum k c s/(k + c s); SI units (N/m, N·s/m)",
            f"in a study car: k3 = k0 = {fit.mount.k0:.6g} N/m and c3 = c0 + sum c = {fit.mount.low_frequency_damping:.6g} N·s/m reproduce it",
        ]
        info = {
            "source": data.source,
            "band_hz": list(fit.band_hz),
            "max_rel_error": fit.max_rel_error,
            "rms_rel_error": fit.rms_rel_error,
            "passive": fit.passive,
            "relaxation_hz": list(fit.relaxation_hz),
            "static_stiffness": "measured (given)" if fit.static_measured else "extrapolated below the data's band",
        }
        text = mount_to_toml(fit.mount, header, info)
    if plot is not None:
        _plot(fit, plot)
    if out is not None:
        atomic_write_text(out, text, "--out")
    if args.json:
        print_json(_payload(fit, seconds))
        return 0
    m = fit.mount
    rows = [["k0 (parallel spring)", f"{m.k0:.6g} N/m", "", ""], ["c0 (parallel dashpot)", f"{m.c0:.6g} N·s/m", "", ""]]
    for i, ((k, c), fr) in enumerate(zip(m.elements, fit.relaxation_hz), start=1):
        rows.append([f"element {i}", f"k = {k:.6g} N/m", f"c = {c:.6g} N·s/m", f"relaxation {fr:.4g} Hz"])
    print(format_table(["term", "value", "", ""], rows))
    print()
    per = [[f"{f:.4g}", f"{km.real:.6g}", f"{km.imag:.6g}", f"{kf.real:.6g}", f"{kf.imag:.6g}", f"{100 * e:.3f}"]
           for f, km, kf, e in zip(fit.freqs_hz, fit.measured, fit.fitted, fit.rel_error)]
    print(format_table(["f (Hz)", "K' meas (N/m)", "K'' meas", "K' fit", "K'' fit", "error (%)"], per))
    print()
    print(f"max relative error {100 * fit.max_rel_error:.3f} % (rms {100 * fit.rms_rel_error:.3f} %) over "
          f"{fit.band_hz[0]:g}-{fit.band_hz[1]:g} Hz with {fit.terms} terms; passive: K'' >= 0 at every frequency "
          f"(non-negative coefficients) and checked at the data: {'yes' if fit.passive else 'no'}")
    print(f"note: {fit.static_note}")
    if out is not None:
        print(f"wrote {out}")
    if plot is not None:
        print(f"wrote {plot}")
    if not math.isfinite(seconds):  # pragma: no cover
        return 1
    return 0
