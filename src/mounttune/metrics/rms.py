"""Response metrics of quarter cars: sine-road frequency responses, peaks, RMS over a road spectrum.

Every function takes a :class:`~mounttune.models.quarter.QuarterCar` whose parameters may be arrays over a
batch of designs, and returns arrays over that batch: no Python loop per design or per frequency.

How each number is obtained, and how accurate it is:

* frequency responses: the transfer polynomials evaluated at s = j2πf (exact to rounding);
* peaks: the maximum over a log-spaced grid, refined by four rounds of bracketed grid search on
  the same exact response (frequency resolution ≈ 1e-8 relative; the value is exact to rounding
  at that frequency);
* RMS under white road velocity (ISO 8608, w = 2, no band): **exact** H2 integrals
  (:func:`mounttune.h2_integral`), agreeing with scipy's Lyapunov solution to ~1e-12;
* RMS under band-limited or w ≠ 2 spectra: **approximate**, Gauss–Legendre quadrature on
  log-frequency panels, doubled until two successive estimates agree; the stated relative error
  bound is that difference plus any power-law tail estimate beyond the integration range.

The tyre damper c1 passes road velocity straight into the total tyre force and the wheel
acceleration, so under *white* road velocity their variance is infinite. mounttune never
truncates that silently: ``contact_force`` is the tyre *spring* force k1·(x1 − x0), the dynamic tyre
load of the classic quarter-car literature (finite, exact); ``contact_force_total`` (the seed's Ft)
and ``wheel_accel`` are reported as ``inf`` under a white spectrum and are finite (quadrature)
under a band-limited one. With the seed's c1 = 50 N·s/m the damper part is ~1 % of the variance in
the ISO band at 20 m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ..display import header, html_table, shown_rows
from ..models.quarter import QuarterCar
from ..road.spectrum import RoadSpectrum
from .comfort import WK_OUTPUT, comfort_reaction
from .derived import dynamic_load_ratio, lift_off_probability
from .exact import EXACT, structure_variances
from .quadrature import QUADRATURE, quadrature_variance
from ..errors import InputError
from .selection import batch_shape, car_structure, checked_batch, design_chunks

__all__ = ["rms", "RmsResult"]


# ----- RMS over a road spectrum -----------------------------------------------------------------
@dataclass(frozen=True)
class RmsResult:
    """RMS values (SI units) of outputs over a road spectrum, with how each was obtained.

    ``method[name]`` is ``"exact H2"`` or ``"quadrature"``; ``rel_error[name]`` bounds the relative
    error of quadrature values (0 for exact ones, which are accurate to ~1e-12).

    Built by :func:`rms`.

    Attributes
    ----------
    values : dict of str to array (...)
        RMS of each output in ``units[name]`` over the car's batch shape (a 0-d NumPy float for a
        single design); ``inf`` for an unstable design or an output with infinite variance under the
        spectrum, NaN for a design that cannot be computed.
    units : dict of str to str
        Display unit of each output (SI: N, m, m/s²).
    method : dict of str to str
        ``"exact H2"`` (white road velocity) or ``"quadrature"`` (band-limited or w ≠ 2).
    rel_error : dict of str to float
        Relative error bound of each output's quadrature values, the largest over the stable
        designs of the batch (0.0 for exact values).
    spectrum : RoadSpectrum
        The road spectrum the values are for.
    static_load : array (...) or float
        Static wheel load of each design (N), for :meth:`road_holding`.

    Examples
    --------
    >>> from mounttune import ISO_BAND, RoadSpectrum, preset, rms
    >>> res = rms(preset("seed-low", "suspended"), RoadSpectrum.iso("C", 20.0, band=ISO_BAND),
    ...           ["contact_force", "body_accel_wk"])
    >>> res.method["contact_force"], res.rel_error["contact_force"] < 1e-9
    ('quadrature', True)
    >>> round(float(res.values["contact_force"]), 2), res.units["contact_force"]
    (656.38, 'N')
    >>> round(float(res.road_holding()["dynamic_load_ratio"]), 4)
    0.1761
    >>> res.comfort()
    'fairly uncomfortable / uncomfortable'
    """

    values: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    method: dict[str, str]
    rel_error: dict[str, float]
    spectrum: RoadSpectrum
    static_load: NDArray[np.float64]

    def road_holding(self) -> dict[str, NDArray[np.float64]]:
        """RMS dynamic tyre load over the static load and the Gaussian probability of lift-off.

        Lift-off happens when the dynamic load falls below −(static load); for a zero-mean
        Gaussian dynamic load of standard deviation σ that has probability Φ(−F_static/σ).
        Uses ``contact_force`` (the tyre spring force; see the module docstring).
        """
        sigma = self.values["contact_force"]
        return {
            "dynamic_load_ratio": dynamic_load_ratio(sigma, self.static_load),
            "lift_off_probability": lift_off_probability(sigma, self.static_load),
        }

    def to_html(self, max_rows: int = 50) -> str:
        """The RMS values as an escaped HTML table (what Jupyter shows): one row per design.

        Parameters
        ----------
        max_rows : int
            At most this many designs, evenly spaced over the batch (column ``design`` is the
            design's index in the batch shape).

        Returns
        -------
        str
            A ``<table>`` with one column per output, headed by its name and unit; the foot rows
            give each output's method and relative error bound.

        Examples
        --------
        >>> from mounttune import RoadSpectrum, preset, rms
        >>> res = rms(preset("seed-low", "suspended"), RoadSpectrum.iso("C", 20.0), ["contact_force"])
        >>> print(res.to_html())  # doctest: +NORMALIZE_WHITESPACE
        <table class="mounttune"><caption>RMS over ISO C at 20 m/s</caption><thead><tr><th>design</th><th>contact_force (N)</th></tr></thead><tbody><tr><td></td><td>679.041</td></tr></tbody><tfoot><tr><td>method</td><td>exact H2</td></tr><tr><td>rel. error bound</td><td>0</td></tr></tfoot></table>
        """
        names = list(self.values)
        shape = np.shape(self.values[names[0]]) if names else ()
        index = list(np.ndindex(*shape))
        def design(i: tuple[int, ...]) -> Any:  # a single design: no index; a 1-d batch: its row; else the tuple
            return "" if not i else i[0] if len(i) == 1 else str(i)

        rows = [[design(index[i]), *(np.asarray(self.values[n])[index[i]] for n in names)] for i in shown_rows(len(index), max_rows)]
        cols = ["design", *(header(n, self.units.get(n)) for n in names)]
        label = self.spectrum.label or "road spectrum"
        caption = f"RMS over {label} at {self.spectrum.speed:g} m/s"
        if len(rows) < len(index):
            caption += f"; {len(rows)} of {len(index)} designs shown, evenly spaced"
        footer: list[list[Any]] = [["method", *(self.method[n] for n in names)], ["rel. error bound", *(self.rel_error[n] for n in names)]]
        return html_table(cols, rows, caption, footer)

    def _repr_html_(self) -> str:
        return self.to_html()

    def comfort(self) -> str | list[str]:
        """ISO 2631-1 comfort reaction for ``body_accel_wk`` (one label or one per design)."""
        aw = np.asarray(self.values[WK_OUTPUT])
        if aw.ndim == 0:
            return comfort_reaction(float(aw))
        return [comfort_reaction(float(a)) for a in aw.ravel()]


def rms(
    car: QuarterCar,
    spectrum: RoadSpectrum,
    outputs: Sequence[str] | None = None,
    chunk: int = 16384,
    rtol: float = 1e-9,
) -> RmsResult:
    """RMS of the outputs of ``car`` (any batch shape) over ``spectrum``; see the module docstring.

    ``outputs`` defaults to every output of the structure plus ``body_accel_wk``.

    Parameters
    ----------
    car : QuarterCar
        The quarter car; parameters (kg, N/m, N·s/m) scalars or arrays over a batch of designs (...).
    spectrum : RoadSpectrum
        The road spectrum (ISO 8608 type, at the car's speed).
    outputs : sequence of str, optional
        Output names (:meth:`QuarterCar.output_names`, and ``body_accel_wk``).
    chunk : int
        Designs evaluated at once (memory bound only; the values do not depend on it).
    rtol : float
        Relative tolerance of the quadrature's convergence test (band-limited or w ≠ 2 spectra only).

    Returns
    -------
    RmsResult
        ``values[name]`` of the batch shape (a 0-d NumPy float for a single design), SI units.
        Under white road velocity (w = 2, no band) the values are **exact** H2 norms
        (``method = "exact H2"``, ``rel_error = 0``); otherwise **approximate**, Gauss–Legendre
        quadrature with the relative error bound ``rel_error[name]`` (``method = "quadrature"``).
        ``inf`` per unstable design (and for ``contact_force_total`` and ``wheel_accel`` under a
        white spectrum), NaN per design that cannot be computed; the other designs are unaffected.

    Raises
    ------
    InputError
        If an output name is unknown for the car's motor position.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import RoadSpectrum, preset, rms
    >>> car = preset("seed-low", "suspended", k3=np.array([20000.0, 32000.0]))
    >>> res = rms(car, RoadSpectrum.iso("C", 20.0), ["contact_force", "motor_rattle"])
    >>> res.method["contact_force"], res.values["contact_force"].shape
    ('exact H2', (2,))
    >>> round(float(res.values["contact_force"][1]), 3), f"{res.values['motor_rattle'][1]:.4g}"
    (679.041, '0.002943')
    """
    car = checked_batch(car, outputs)
    if not isinstance(spectrum, RoadSpectrum):
        raise InputError("spectrum", type(spectrum).__name__, "be a RoadSpectrum (RoadSpectrum.iso(...))")
    names = list(outputs) if outputs is not None else car.output_names() + [WK_OUTPUT]
    structure = car_structure(car, names)
    units = structure[3] | {WK_OUTPUT: "m/s²"}
    shape = batch_shape(car)
    rel_error = {n: 0.0 for n in names}
    if spectrum.is_white_velocity:  # one call: the structure once, the designs in cache-sized chunks
        part = structure_variances(structure, spectrum, names, chunk)
        # a new array of the car's batch shape (a NumPy float for one design)
        out = {n: np.sqrt(part[n] if part[n].shape == shape else np.broadcast_to(part[n], shape)) for n in names}
    else:
        values = {n: np.empty(math.prod(shape)) for n in names}
        for sl, sub in design_chunks(car, chunk):
            part, err = quadrature_variance(sub, spectrum, names, rtol)
            for n in names:
                rel_error[n] = max(rel_error[n], err[n])
                values[n][sl] = np.sqrt(np.ravel(part[n]))
        out = {n: v.reshape(shape) if shape else v[0] for n, v in values.items()}
    method = {n: EXACT if spectrum.is_white_velocity else QUADRATURE for n in names}
    return RmsResult(out, {n: units[n] for n in names}, method, rel_error, spectrum, np.asarray(car.static_load))
