"""Write rubber-mount.csv: a synthetic rubber mount from the fractional-derivative Zener model.

    K*(ω) = (k0 + k∞ (iωτ)^α) / (1 + (iωτ)^α)

(the four-parameter fractional derivative model of rubber-like solids: R. L. Bagley and
P. J. Torvik, J. Rheol. 27 (1983) 201–210; T. Pritz, J. Sound Vib. 195 (1996) 103–115).
Run it as a script (``python studies/data/make_rubber_mount.py`` from the repository root, or from a
copy); it writes the CSV beside itself. numpy only.
"""

from pathlib import Path

import numpy as np

K0, K_INF, F_TRANSITION, ALPHA = 32000.0, 96000.0, 50.0, 0.45  # N/m, N/m, Hz, –
TAU = 1.0 / (2.0 * np.pi * F_TRANSITION)  # s


def main() -> None:
    f = np.geomspace(0.5, 500.0, 61)  # 20 points per decade, a rig's 0.5–500 Hz sweep
    x = (1j * 2.0 * np.pi * f * TAU) ** ALPHA
    k = (K0 + K_INF * x) / (1.0 + x)
    lines = [
        "# synthetic rubber mount: fractional-derivative Zener model K* = (k0 + kinf (i w tau)^a)/(1 + (i w tau)^a)",
        "# (Bagley & Torvik, J. Rheol. 27 (1983) 201-210; Pritz, J. Sound Vib. 195 (1996) 103-115), no noise",
        f"# k0 = {K0:g} N/m, kinf = {K_INF:g} N/m, tau = 1/(2 pi {F_TRANSITION:g} Hz) = {TAU:.6g} s, alpha = {ALPHA:g}",
        "# written by studies/data/make_rubber_mount.py; SI units",
        "frequency_hz,storage_n_per_m,loss_n_per_m",
    ]
    lines += [f"{fi:.10g},{ki.real:.10g},{ki.imag:.10g}" for fi, ki in zip(f, k)]
    Path(__file__).with_name("rubber-mount.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
