"""Fitting a passive generalised Maxwell mount to a measured dynamic stiffness K*(f) (cvxpy).

Model (SI units; ω = 2πf, ω_i = 2πf_i the relaxation rates):

    K*(ω) = k0 + iω c0 + Σ_i g_i · (iω/ω_i) / (1 + iω/ω_i),    k_i = g_i,  c_i = g_i/ω_i,

which is :class:`~mounttune.models.mounts.GeneralisedMaxwell` (k0 ∥ dashpot c0 ∥ spring–damper pairs).
With the relaxation frequencies f_i fixed on a logarithmic grid the model is *linear* in
(k0, c0, g_i), so fitting it is a convex least-squares problem, solved with cvxpy:

    minimise  Σ_j |K*_model(f_j) − K*_j|² / w_j²  (+ λ Σ g_i)   subject to  k0, c0, g_i ≥ 0,

with w_j = |K*_j| (relative error) or the measured standard uncertainty. Non-negative
coefficients make every term's loss part non-negative at *every* frequency, so the fitted mount is
passive by construction (K''(ω) ≥ 0 for all ω ≥ 0); the fit also checks K'' ≥ 0 at the data.

Few terms: the non-negative least-squares solution on the grid (cvxpy, CLARABEL) is already
sparse; if it keeps more than ``terms`` relaxation frequencies, the one whose removal raises the
residual least is dropped, until ``terms`` remain (backward elimination; each candidate removal
is scored by an exact NNLS, scipy's Lawson–Hanson, which is ~100× faster than a cvxpy solve for
these ~20-column problems). The support kept is refitted with cvxpy, then *polished*: the
unconstrained least squares on that support replaces the solver's answer when it is
non-negative (it is then the exact optimum, free of the interior-point tolerance). Terms that
contribute less than 1e-7 of |K*| anywhere in the band are dropped as zero. Every one of these
least-squares problems is solved on the triangle R of the thin QR of the weighted data (exactly the
same minimiser: ||A y − b||² = ||R y − Qᵀb||² + const), so the cost past one QR does not grow with
the rows; a table holds at most :data:`MAX_ROWS` rows.

Grid: ``per_decade`` frequencies per decade (by default the best of 4, 6 and 8), anchored at the decades (1, 10, 100 Hz … are grid
points), from one grid step below ``fmin`` to one above ``fmax``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .mounts import GeneralisedMaxwell

__all__ = ["COLUMNS", "fit_generalised_maxwell", "MAX_ROWS", "MountData", "MountFit", "read_mount_csv", "synthetic_fractional_zener", "UNCERTAINTY_COLUMN"]

COLUMNS: tuple[str, str, str] = ("frequency_hz", "storage_n_per_m", "loss_n_per_m")
UNCERTAINTY_COLUMN = "uncertainty_n_per_m"
MAX_ROWS = 100_000  # data rows of a K*(f) table (a fit of 1e5 rows takes ~13 s and 0.5 GB)
_NEGLIGIBLE = 1e-7  # a term whose contribution stays below this fraction of |K*| over the band is zero


@dataclass(frozen=True)
class MountData:
    """A measured dynamic stiffness: frequencies (Hz, increasing), K' and K'' (N/m), shape (F,).

    ``uncertainty`` (N/m, shape (F,)) is the standard uncertainty of K' and of K'' at each frequency,
    or None (the fit then weights by |K*|: relative error).
    """

    freqs_hz: NDArray[np.float64]
    storage: NDArray[np.float64]
    loss: NDArray[np.float64]
    uncertainty: NDArray[np.float64] | None = None
    source: str = ""

    @property
    def kstar(self) -> NDArray[np.complex128]:
        return self.storage + 1j * self.loss

    @staticmethod
    def checked(
        freqs_hz: ArrayLike, storage: ArrayLike, loss: ArrayLike, uncertainty: ArrayLike | None = None, source: str = ""
    ) -> "MountData":
        """Validated data; :class:`InputError` on the first bad value (with its row, from 1)."""
        f = np.asarray(freqs_hz, dtype=float)
        kp = np.asarray(storage, dtype=float)
        kpp = np.asarray(loss, dtype=float)
        if f.ndim != 1 or f.size == 0 or kp.shape != f.shape or kpp.shape != f.shape:
            raise InputError("data", f"{f.size} rows", "have at least one row with all three columns")
        cols = [(COLUMNS[0], f, "be a finite number > 0 Hz", lambda v: v > 0),
                (COLUMNS[1], kp, "be a finite number > 0 N/m", lambda v: v > 0),
                (COLUMNS[2], kpp, "be a finite number >= 0 N/m (a passive mount dissipates)", lambda v: v >= 0)]
        u = None
        if uncertainty is not None:
            u = np.asarray(uncertainty, dtype=float)
            cols.append((UNCERTAINTY_COLUMN, u, "be a finite number > 0 N/m", lambda v: v > 0))
        for name, values, rule, ok in cols:
            bad = np.flatnonzero(~(np.isfinite(values) & ok(values)))
            if bad.size:
                raise InputError(f"{name} (row {bad[0] + 1})", float(values[bad[0]]), rule)
        steps = np.flatnonzero(np.diff(f) <= 0)
        if steps.size:
            i = int(steps[0]) + 1
            raise InputError(f"{COLUMNS[0]} (row {i + 1})", float(f[i]), f"increase strictly (no repeats), after {f[i - 1]:g} Hz")
        return MountData(f, kp, kpp, u, source)


def read_mount_csv(path: str | Path) -> MountData:
    """Read a measured K*(f) table: columns ``frequency_hz, storage_n_per_m, loss_n_per_m``
    (and optionally ``uncertainty_n_per_m``), SI units; lines starting with ``#`` are comments."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError("DATA.csv", str(p), f"be a readable file ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise InputError("DATA.csv", str(p), "be UTF-8 text") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError("DATA.csv", str(p), "have a header line and data rows (the file is empty)")
    rows = list(csv.reader(lines))
    header = [h.strip() for h in rows[0]]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError("DATA.csv columns", ",".join(header), "include " + ", ".join(COLUMNS) + f" (missing {missing[0]})")
    wanted = list(COLUMNS) + ([UNCERTAINTY_COLUMN] if UNCERTAINTY_COLUMN in header else [])
    idx = [header.index(c) for c in wanted]
    body = rows[1:]
    if not body:
        raise InputError("DATA.csv", str(p), "have data rows after the header")
    if len(body) > MAX_ROWS:  # before any parsing: memory and time grow with the rows (1e5 rows: 13 s, 0.5 GB)
        raise InputError("DATA.csv", f"{len(body)} rows", f"hold at most {MAX_ROWS} data rows (average repeated "
                         "measurements or keep fewer frequencies per decade)")
    values = np.empty((len(body), len(idx)))
    for r, row in enumerate(body):
        for j, i in enumerate(idx):
            cell = row[i].strip() if i < len(row) else ""
            try:
                values[r, j] = float(cell)
            except ValueError:
                raise InputError(f"{wanted[j]} (row {r + 1})", cell, "be a number") from None
    unc = values[:, 3] if len(idx) == 4 else None
    return MountData.checked(values[:, 0], values[:, 1], values[:, 2], unc, str(p))


@dataclass(frozen=True)
class MountFit:
    """A fitted mount and how well it fits. SI units; arrays of shape (F,) over the fitted band.

    ``rel_error`` is |K*_fit − K*_measured| / |K*_measured| per frequency; ``passive`` is the
    check K''_fit ≥ 0 at every measured frequency (it holds at every frequency by construction:
    all coefficients are ≥ 0, see the module docstring).
    """

    mount: GeneralisedMaxwell
    freqs_hz: NDArray[np.float64]
    measured: NDArray[np.complex128]
    fitted: NDArray[np.complex128]
    rel_error: NDArray[np.float64]
    grid_hz: NDArray[np.float64]
    relaxation_hz: tuple[float, ...]
    band_hz: tuple[float, float]
    static_measured: bool = False

    @property
    def static_note(self) -> str:
        """Where k0 = K*(0), the mount's static stiffness (what the mount sag uses), comes from."""
        if self.static_measured:
            return f"k0 = {self.mount.k0:.6g} N/m is the measured static stiffness given (--static-stiffness); the fit kept it"
        f0, k_low = float(self.freqs_hz[0]), float(self.measured[0].real)
        return (f"k0 = K*(0) = {self.mount.k0:.6g} N/m is an extrapolation below the data's lowest frequency "
                f"({f0:g} Hz, where K' = {k_low:.6g} N/m): the study's mount sag m3·g/k0 uses it, so give a measured "
                "static stiffness with --static-stiffness where one exists")

    @property
    def max_rel_error(self) -> float:
        return float(np.max(self.rel_error))

    @property
    def rms_rel_error(self) -> float:
        return float(np.sqrt(np.mean(self.rel_error**2)))

    @property
    def passive(self) -> bool:
        coefficients = [self.mount.k0, self.mount.c0] + [v for kc in self.mount.elements for v in kc]
        return bool(np.all(self.fitted.imag >= 0) and all(c >= 0 for c in coefficients))

    @property
    def terms(self) -> int:
        return len(self.mount.elements)


def _grid(fmin: float, fmax: float, per_decade: int) -> NDArray[np.float64]:
    lo = math.floor(math.log10(fmin) * per_decade) - 1
    hi = math.ceil(math.log10(fmax) * per_decade) + 1
    return np.asarray(10.0 ** (np.arange(lo, hi + 1) / per_decade), dtype=np.float64)


def fit_generalised_maxwell(
    data: MountData,
    terms: int = 6,
    fmin: float | None = None,
    fmax: float | None = None,
    per_decade: int | None = None,
    parallel_damper: bool = True,
    l1: float = 0.0,
    static_stiffness: float | None = None,
) -> MountFit:
    """Fit a passive generalised Maxwell mount with at most ``terms`` elements to ``data``.

    Parameters
    ----------
    data : the measured K*(f).
    terms : the most Maxwell elements kept (>= 0).
    fmin, fmax : the band fitted (Hz); default the whole data.
    per_decade : relaxation frequencies per decade on the grid; None tries 4, 6 and 8 and keeps the
        fit with the smallest maximum relative error.
    parallel_damper : fit the dashpot c0 (else c0 = 0, the classical generalised Maxwell model).
    l1 : weight of an L1 term λ·Σ g_i/|K*|_median on the element stiffnesses (0: none), for extra sparsity.
    static_stiffness : a measured static stiffness K*(0) (N/m, > 0): k0 is held at it and the other
        coefficients fitted (None: k0 is fitted too, an extrapolation below the data's lowest frequency).

    Returns
    -------
    MountFit
        The mount (k0, c0, elements (k_i N/m, c_i N·s/m)) and its per-frequency error.
    """
    import cvxpy as cp
    import scipy.optimize  # with cvxpy, on first use: `mounttune fit-mount --help` needs neither

    if per_decade is None:
        fits = [fit_generalised_maxwell(data, terms, fmin, fmax, pd, parallel_damper, l1, static_stiffness) for pd in (4, 6, 8)]
        return min(fits, key=lambda fit: fit.max_rel_error)
    if isinstance(terms, bool) or not isinstance(terms, (int, np.integer)) or terms < 0:
        raise InputError("--terms", terms, "be a whole number >= 0")
    if static_stiffness is not None and not (math.isfinite(static_stiffness) and static_stiffness > 0):
        raise InputError("--static-stiffness", static_stiffness, "be a finite number > 0 N/m")
    f_all = data.freqs_hz
    lo = float(f_all[0]) if fmin is None else float(fmin)
    hi = float(f_all[-1]) if fmax is None else float(fmax)
    if not (math.isfinite(lo) and lo > 0):
        raise InputError("--fmin", fmin, "be a finite number > 0 Hz")
    if not (math.isfinite(hi) and hi > lo):
        raise InputError("--fmax", fmax, f"be a finite number > fmin ({lo:g} Hz)")
    sel = (f_all >= lo) & (f_all <= hi)
    unknowns = terms + (2 if parallel_damper else 1)
    if int(sel.sum()) < unknowns:
        raise InputError(
            "data", f"{int(sel.sum())} points in {lo:g}-{hi:g} Hz",
            f"have at least {unknowns} points for {terms} terms (k0{', c0' if parallel_damper else ''} and one stiffness per term)",
        )
    f = f_all[sel]
    kstar = data.kstar[sel]
    weight = np.abs(kstar) if data.uncertainty is None else data.uncertainty[sel]
    w = 2 * np.pi * f
    grid = _grid(float(f[0]), float(f[-1]), per_decade)
    x = 1j * w[:, None] / (2 * np.pi * grid[None, :])
    phi = x / (1 + x)  # (F, G): each element's K* per unit stiffness
    scale = float(np.median(np.abs(kstar)))  # unknowns in units of the typical stiffness
    cols = [np.ones_like(w) + 0j] + ([1j * w / (2 * np.pi * f[0])] if parallel_damper else []) + list(phi.T)
    basis = np.stack(cols, axis=1) * scale  # (F, P): unknowns y ≥ 0, K* = basis @ y
    a_mat = np.concatenate([(basis.real / weight[:, None]), (basis.imag / weight[:, None])])
    b_vec = np.concatenate([kstar.real / weight, kstar.imag / weight])
    held = None if static_stiffness is None else float(static_stiffness) / scale  # k0 in the unknowns' scale
    if held is not None:
        b_vec = b_vec - a_mat[:, 0] * held  # fit what the held k0 leaves; its column stays out of every support
    # every fit below is a least squares ||A_S y − b||² over a subset S of A's columns: with A = QR (thin
    # QR) it equals ||R_S y − Qᵀb||² + (||b||² − ||Qᵀb||²), exactly, so each solve works on the P×P
    # triangle instead of the 2F×P data (10 000 rows: 38 s → under 2 s; the constant cancels in every comparison)
    # (the triangle of [A | b]: its first P rows hold R and Qᵀb, without forming Q)
    npar = basis.shape[1]
    triangle: NDArray[np.float64] = np.asarray(np.linalg.qr(np.column_stack([a_mat, b_vec]), mode="r"))
    a_mat, b_vec = triangle[:npar, :npar], triangle[:npar, npar]
    nfix = 2 if parallel_damper else 1
    contribution = np.max(np.abs(basis) / np.abs(kstar)[:, None], axis=0)  # per unit y

    def screen(active: NDArray[np.bool_]) -> tuple[NDArray[np.float64], float]:
        """Exact NNLS on the support ``active`` (Lawson–Hanson, scipy): the elimination's inner loop."""
        sol = np.zeros(npar)
        try:  # Lawson–Hanson ends in finitely many steps; scipy's default cap of 3n is too few over many decades
            sol[active], rnorm = scipy.optimize.nnls(a_mat[:, active], b_vec, maxiter=50 * npar)
        except RuntimeError:
            raise InputError("fit", f"{int(active.sum())} unknowns over {f[0]:g}-{f[-1]:g} Hz",
                             f"converge (the non-negative least squares stopped after {50 * npar} iterations; fit a narrower band with --fmin/--fmax)") from None
        return sol, float(rnorm) ** 2

    def polish(sol: NDArray[np.float64], active: NDArray[np.bool_]) -> NDArray[np.float64]:
        """The unconstrained least squares on the support, if it is >= 0 (then it is the optimum)."""
        exact = np.zeros(npar)
        exact[active] = np.linalg.lstsq(a_mat[:, active], b_vec, rcond=None)[0]
        return exact if np.all(exact >= 0) else sol

    y = cp.Variable(npar, nonneg=True)
    mask = cp.Parameter(npar, nonneg=True)  # 1: free, 0: removed
    objective = cp.sum_squares(a_mat @ y - b_vec)
    if l1 > 0:
        objective = objective + l1 * cp.sum(y[nfix:])
    problem = cp.Problem(cp.Minimize(objective), [cp.multiply(1 - mask, y) == 0])

    def solve(active: NDArray[np.bool_]) -> NDArray[np.float64]:
        mask.value = active.astype(float)
        try:
            problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError as exc:
            raise InputError("fit", " ".join(str(exc).split())[:200], "converge (the least-squares problem failed)") from None
        if y.value is None or problem.status not in ("optimal", "optimal_inaccurate"):
            raise InputError("fit", problem.status, "converge (the least-squares problem failed)")
        return np.where(active, np.maximum(np.asarray(y.value, dtype=float), 0.0), 0.0)

    def residual(sol: NDArray[np.float64]) -> float:
        return float(np.sum((a_mat @ sol - b_vec) ** 2))

    active = np.ones(npar, dtype=bool)
    active[0] = held is None
    sol = solve(active)  # the convex fit on the whole grid (with the L1 term if asked)
    active[nfix:] = sol[nfix:] * contribution[nfix:] > _NEGLIGIBLE
    exact, _ = screen(active)  # the exact zeros of that support (no interior-point residue)
    active[nfix:] &= exact[nfix:] * contribution[nfix:] > _NEGLIGIBLE
    while int(active[nfix:].sum()) > terms:  # backward elimination, each candidate an exact NNLS
        scores = []
        for i in np.flatnonzero(active[nfix:]) + nfix:
            trial = active.copy()
            trial[i] = False
            scores.append((screen(trial)[1], int(i)))
        active[min(scores)[1]] = False
    sol = polish(solve(active), active)  # the final convex refit on the support kept
    exact, _ = screen(active)
    if residual(exact) < residual(sol):
        sol = exact
    keep = active.copy()
    keep[nfix:] &= sol[nfix:] * contribution[nfix:] > _NEGLIGIBLE
    if not np.array_equal(keep, active):
        sol = polish(screen(keep)[0], keep)
    if held is not None:
        sol = sol.copy()
        sol[0] = held
    y_si = sol * scale
    k0 = float(y_si[0]) if held is None else float(static_stiffness)  # type: ignore[arg-type]
    c0 = float(y_si[1] / (2 * np.pi * f[0])) if parallel_damper else 0.0
    rel = [float(g) for g in grid[keep[nfix:]]]
    elements = tuple((float(g), float(g / (2 * np.pi * fr))) for g, fr in zip(y_si[nfix:][keep[nfix:]], rel))
    mount = GeneralisedMaxwell(k0, elements, c0)
    fitted = basis @ sol
    return MountFit(
        mount=mount,
        freqs_hz=f,
        measured=kstar,
        fitted=np.asarray(fitted, dtype=np.complex128),
        rel_error=np.asarray(np.abs(fitted - kstar) / np.abs(kstar), dtype=np.float64),
        grid_hz=grid,
        relaxation_hz=tuple(rel),
        band_hz=(float(f[0]), float(f[-1])),
        static_measured=held is not None,
    )


def synthetic_fractional_zener(
    freqs_hz: Sequence[float] | NDArray[np.float64], k0: float, k_inf: float, tau: float, alpha: float
) -> NDArray[np.complex128]:
    """Fractional-derivative Zener dynamic stiffness ``(k0 + k∞(iωτ)^α)/(1 + (iωτ)^α)`` (N/m).

    The four-parameter fractional derivative model of rubber-like materials (Pritz, J. Sound Vib.
    195 (1996) 103–115; Bagley & Torvik, J. Rheol. 27 (1983) 201–210): static stiffness k0, high-
    frequency stiffness k∞, relaxation time τ (s), fractional order 0 < α < 1.
    """
    x = (1j * 2 * np.pi * np.asarray(freqs_hz, dtype=float) * tau) ** alpha
    return np.asarray((k0 + k_inf * x) / (1 + x), dtype=np.complex128)
