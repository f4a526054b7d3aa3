"""``mounttune compare`` and ``mounttune paper``: the design report for named designs, the seed paper recomputed.

References independent of the code under test: ``mounttune rms`` through the installed command (the
compare report's numbers), hand-assembled quarter cars and a hand-written half car (heave, pitch, two
axles: the small-EV body on a road with both tracks in phase, where roll is not excited) solved with
numpy and scipy (the paper report's claims), the paper's own numbers typed in below with their
figure numbers, and headless Chromium for what a reader sees.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar
from test_report import (
    _one_line_exit_2,
    cells,
    figure_data,
    mounttune,
    table_rows,
    three_figures,
)

ROOT = Path(__file__).resolve().parents[1]
COMPARE = ROOT / "studies" / "compare.toml"

# ----- the seed paper's numbers (Yu et al., shared/seed), typed in ----------------------------------
TABLE_I = {"integral": (60.0, 330.0), "detached": (30.0, 360.0)}  # (m1, m2) kg
C1, C2 = 50.0, 1496.0  # N·s/m, Table I
TABLE_II = (360000.0, 32000.0)  # k1, k2 N/m (Figs. 6–8)
TABLE_III = (180000.0, 16000.0)  # Figs. 9–11, 13–15
SECTION_IV = {"m3": 20.0, "k3": 32000.0, "c3": 1000.0}  # §IV.B, Figs. 13–15; m1 = 30 (wheel), m2 = 330 (our reading)
AMPLITUDE = 0.005  # m, §III.C
FIG6_DIFFERENCE = 120.0  # N, §III.C (Fig. 6): "about 120N"
FIG9_DIFFERENCE = 40.0  # N, §III.D (Fig. 9): "about 40N"
FIG7_RESONANCE_BAND = (10.0, 15.0)  # Hz, §III.C (Fig. 7)
# whole vehicle (mounttune's small-EV body, docs/vehicle.md): 4 × 330 kg, lf = lr = 1.35 m, pitch inertia 0.9·m·lf·lr
BODY, ARM, MOTOR, SPEED = 4 * 330.0, 1.35, 30.0, 20.0


# ----- compare ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def compare_html(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str, subprocess.CompletedProcess[str]]:
    out = tmp_path_factory.mktemp("compare") / "out"
    p = mounttune("compare", str(COMPARE), "--out", str(out))
    assert p.returncode == 0, p.stderr
    return out / "compare.html", (out / "compare.html").read_text(encoding="utf-8"), p


DESIGNS = {  # the example file's designs as mounttune rms flags
    "integral": ["--motor", "integral"],
    "detached": ["--motor", "detached"],
    "seed §IV mount": ["--motor", "suspended", "--k3", "32000", "--c3", "1000"],
    "tuned mount (knee)": ["--motor", "suspended", "--k3", "33966.453585033494", "--c3", "536.1956770568818"],
}


@pytest.fixture(scope="module")
def rms_reference() -> dict[str, dict]:
    out = {}
    for name, flags in DESIGNS.items():
        p = mounttune("rms", "--car", "seed-low", *flags, "--road-class", "C", "--speed", "20", "--json", "--detail")
        assert p.returncode == 0, p.stderr
        out[name] = json.loads(p.stdout)
    return out


def test_compare_prints_a_table_and_the_report_path_last(compare_html) -> None:
    path, _, p = compare_html
    lines = p.stdout.strip().splitlines()
    assert lines[-1] == f"report: {path}"
    assert all(any(line.startswith(name) for line in lines) for name in DESIGNS)


def test_compare_numbers_equal_mounttune_rms(compare_html, rms_reference) -> None:
    _, html, _ = compare_html
    rows = table_rows(html, "designs-table")
    assert set(rows) == set(DESIGNS)
    for name, ref in rms_reference.items():
        got = cells(rows[name], "metric")
        for m in ("contact_force", "body_accel", "body_accel_wk", "suspension_travel"):
            assert got[m][0] == pytest.approx(ref["rms"][m], rel=1e-12), (name, m)
            assert got[m][1] == three_figures(ref["rms"][m], 1e3 if m == "suspension_travel" else 1.0)  # m shown in mm
        if "motor_rattle" in ref["rms"]:
            assert got["motor_rattle"][0] == pytest.approx(ref["rms"]["motor_rattle"], rel=1e-12)
        else:
            assert math.isnan(got["motor_rattle"][0]) and got["motor_rattle"][1] == "n/a"
        assert got["dynamic_load_ratio"][0] == pytest.approx(ref["road_holding"]["dynamic_load_ratio"], rel=1e-12)
        q = cells(rows[name], "quantity")
        assert q["lift_off"][0] == pytest.approx(ref["road_holding"]["lift_off_probability"], rel=1e-9)
        # a_w is the body_accel_wk metric (same road): no column repeating it, its ISO 2631-1 label stays
        assert "aw" not in q
        assert f"<td>{ref['comfort']}</td>" in rows[name]


def test_compare_changes_are_percent_of_each_baseline(compare_html, rms_reference) -> None:
    _, html, _ = compare_html
    body = re.search(r'<table id="changes-table">(.*?)</table>', html, re.S).group(1)
    rows = re.findall(r'<tr data-design="([^"]+)" data-baseline="([^"]+)">(.*?)</tr>', body, re.S)
    # every design against each baseline (integral, detached) but itself
    assert {(d, b) for d, b, _ in rows} == {(d, b) for d in DESIGNS for b in ("integral", "detached") if d != b}
    for d, b, row in rows:
        for m in ("contact_force", "body_accel"):
            expected = 100.0 * (rms_reference[d]["rms"][m] - rms_reference[b]["rms"][m]) / rms_reference[b]["rms"][m]
            assert cells(row, "metric")[m][0] == pytest.approx(expected, rel=1e-9, abs=1e-9)
            assert cells(row, "metric")[m][1] == f"{expected:+.1f} %"


def test_compare_robustness_covers_the_box_corners(compare_html) -> None:
    _, html, _ = compare_html
    rows = table_rows(html, "robustness-table")
    assert set(rows) == {"seed §IV mount", "tuned mount (knee)"}  # the 2-DOF designs have no mount to vary
    corners = []
    for a in (0.85, 1.15):
        for b in (0.8, 1.2):
            p = mounttune("rms", "--car", "seed-low", "--motor", "suspended", "--k3", repr(33966.453585033494 * a),
                          "--c3", repr(536.1956770568818 * b), "--json")
            assert p.returncode == 0, p.stderr
            corners.append(json.loads(p.stdout))
    worst = dict(re.findall(r'data-metric="([^"]+)" data-worst="([^"]+)"', rows["tuned mount (knee)"]))
    for m in ("contact_force", "body_accel", "motor_rattle"):
        corner_max = max(c[m] for c in corners)
        assert float(worst[m]) >= corner_max * (1 - 1e-12)
        assert float(worst[m]) <= corner_max * 1.05


def test_compare_figures_plot_the_designs(compare_html) -> None:
    _, html, _ = compare_html
    data = figure_data(html)
    assert set(data["fig-frf"]["curves"]) == set(DESIGNS)
    assert data["fig-frf"]["curves"]["integral"]["kind"] == "baseline"
    assert data["fig-frf"]["curves"]["tuned mount (knee)"]["kind"] == "chosen"
    # the §IV mount's body acceleration at 5 mm, by hand (3-DOF equations of §IV.A)
    f = np.array(data["fig-frf"]["freqs_hz"])
    got = np.array(data["fig-frf"]["curves"]["seed §IV mount"]["amplitude"]["body_accel"])
    ref = quarter_by_hand(30.0, 330.0, *TABLE_III, f, **SECTION_IV)["body_accel"]
    np.testing.assert_allclose(got, ref, rtol=1e-8)
    for fid in ("fig-jump", "fig-sine10", "fig-sine15"):
        peaks = data[fid]["peak_in_window"]
        assert set(peaks) == set(DESIGNS) and all(v["cg_accel"] > 0 for v in peaks.values())


BAD = """\
name = "bad"
[road]
class = "C"
speed = 20.0
[[designs]]
name = "a"
motor = "integral"
[[designs]]
name = "b"
motor = "detached"
[[designs]]
name = "c"
motor = "suspended"
k3 = 32000.0
"""


@pytest.mark.parametrize(
    "text, words",
    [
        ("name = 'x'\n[[designs\n", ["DESIGNS.toml", "valid TOML"]),
        ("colour = 1\n" + BAD, ["designs file key", "'colour'"]),
        (BAD.replace("k3 = 32000.0", "k4 = 1.0"), ["designs[2] key", "'k4'"]),
        (BAD.replace("k3 = 32000.0", "k3 = -1.0"), ["designs[2].k3", "-1.0", "> 0"]),
        (BAD.replace("k3 = 32000.0", 'k3 = "stiff"'), ["designs[2].k3", "'stiff'", "number"]),
        (BAD.replace('motor = "integral"', 'motor = "integral"\nk3 = 1.0'), ["designs[0].k3", "only for a suspended motor"]),
        (BAD.replace('motor = "detached"', 'motor = "hub"'), ["designs[1].motor", "'hub'"]),
        (BAD.replace('name = "b"', 'name = "a"'), ["designs[1].name", "distinct"]),
        (BAD.replace('class = "C"', 'class = "Z"'), ["road.class", "'Z'"]),
        (BAD.replace("[road]", "[tolerance]\nk3 = 1.5\n[road]"), ["tolerance.k3", "< 1"]),
        (BAD.replace('name = "bad"', 'name = "bad"\nmetrics = ["comfort"]'), ["metrics[0]", "'comfort'"]),
        (BAD.replace('name = "bad"', 'name = "bad"\nbaselines = ["z"]'), ["baselines[0]", "'z'"]),
        ('name = "x"\n', ["designs", "non-empty list"]),
    ],
)
def test_compare_bad_input_is_one_line_and_writes_nothing(tmp_path: Path, text: str, words: list[str]) -> None:
    f = tmp_path / "d.toml"
    f.write_text(text)
    out = tmp_path / "out"
    p = mounttune("compare", str(f), "--out", str(out), cwd=tmp_path)
    _one_line_exit_2(p, *words)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["d.toml"]


def test_compare_missing_file(tmp_path: Path) -> None:
    p = mounttune("compare", str(tmp_path / "nope.toml"), cwd=tmp_path)
    _one_line_exit_2(p, "DESIGNS.toml", "nope.toml", "existing TOML file")
    assert list(tmp_path.iterdir()) == []


def test_compare_out_is_a_file(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    p = mounttune("compare", str(COMPARE), "--out", str(tmp_path / "f"))
    _one_line_exit_2(p, "--out", "folder")
    assert (tmp_path / "f").read_text() == "x"


# ----- the paper: independent references ------------------------------------------------------------
def quarter_by_hand(m1: float, m2: float, k1: float, k2: float, f: np.ndarray, m3: float | None = None,
                    k3: float = 0.0, c3: float = 0.0) -> dict[str, np.ndarray]:
    """Steady-state amplitudes (5 mm) of the seed's §III.B / §IV.A equations, written out here."""
    out: dict[str, list[float]] = {"Ft": [], "body_accel": [], "Fn": []}
    for w in 2 * np.pi * np.atleast_1d(f):
        if m3 is None:
            M = np.diag([m1, m2])
            K = np.array([[k1 + k2, -k2], [-k2, k2]])
            C = np.array([[C1 + C2, -C2], [-C2, C2]])
            b = np.array([k1 + 1j * w * C1, 0.0])
        else:
            M = np.diag([m1, m2, m3])
            K = np.array([[k1 + k2 + k3, -k2, -k3], [-k2, k2, 0.0], [-k3, 0.0, k3]])
            C = np.array([[C1 + C2 + c3, -C2, -c3], [-C2, C2, 0.0], [-c3, 0.0, c3]])
            b = np.array([k1 + 1j * w * C1, 0.0, 0.0])
        x = np.linalg.solve(-w**2 * M + 1j * w * C + K, b * AMPLITUDE)
        out["Ft"].append(abs((k1 + 1j * w * C1) * (x[0] - AMPLITUDE)))
        out["body_accel"].append(abs(w**2 * x[1]))
        out["Fn"].append(abs((k2 + 1j * w * C2) * (x[0] - x[1])))
    return {k: np.array(v) for k, v in out.items()}


def _car(name: str) -> dict:
    m1, m2 = {"integral": (60.0, 330.0), "detached": (30.0, 360.0), "suspended": (30.0, 330.0)}[name]
    return {"m1": m1, "m2": m2, **({"m3": 20.0, "k3": 32000.0, "c3": 1000.0} if name == "suspended" else {})}


def hand_peak(motor: str, stiffness: tuple[float, float], out: str) -> tuple[float, float]:
    """Peak value and frequency in 0.5–30 Hz: a 4001-point log grid, then a bounded scalar search."""
    car = _car(motor)
    f = np.geomspace(0.5, 30.0, 4001)
    a = quarter_by_hand(car["m1"], car["m2"], *stiffness, f, car.get("m3"), car.get("k3", 0.0), car.get("c3", 0.0))[out]
    i = int(np.argmax(a))
    g = lambda lf: -float(quarter_by_hand(car["m1"], car["m2"], *stiffness, np.array([math.exp(lf)]), car.get("m3"),
                                          car.get("k3", 0.0), car.get("c3", 0.0))[out][0])
    r = minimize_scalar(g, bounds=(math.log(f[max(i - 1, 0)]), math.log(f[min(i + 1, f.size - 1)])), method="bounded",
                        options={"xatol": 1e-10})
    return -float(r.fun), math.exp(r.x)


def hop_frequency(motor: str, stiffness: tuple[float, float]) -> float:
    car = _car(motor)
    k1, k2 = stiffness
    M = np.diag([car["m1"], car["m2"]])
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    C = np.array([[C1 + C2, -C2], [-C2, C2]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    return float(np.max(np.abs(np.linalg.eigvals(A)))) / (2 * np.pi)


def half_car(motor: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Heave z, pitch θ (nose down), front and rear wheel of the small-EV car with Table III corners.

    Both tracks see the same road, so left and right wheels move together: the body gets twice each
    axle's suspension force. Returns M, C, K and the road's stiffness/damping input columns (front, rear).
    """
    k1, k2 = TABLE_III
    m_body = BODY + (4 * MOTOR if motor == "detached" else 0.0)
    iy = 0.9 * BODY * ARM * ARM + (4 * MOTOR * ARM**2 if motor == "detached" else 0.0)
    mw = 30.0 + (MOTOR if motor == "integral" else 0.0)
    M = np.diag([m_body, iy, mw, mw])
    # corner displacement: front z − ARM·θ, rear z + ARM·θ
    G = np.array([[1.0, -ARM], [1.0, ARM]])  # rows: front, rear corner; columns: z, θ

    def assemble(ks: float, kt: float) -> np.ndarray:
        Kb = 2 * ks * G.T @ G
        K = np.zeros((4, 4))
        K[:2, :2] = Kb
        for j in range(2):
            K[:2, 2 + j] = -2 * ks * G[j]
            K[2 + j, :2] = -ks * G[j]
            K[2 + j, 2 + j] = ks + kt
        return K

    K, C = assemble(k2, k1), assemble(C2, C1)
    Bk = np.zeros((4, 2))
    Bk[2, 0] = Bk[3, 1] = k1
    Bc = np.zeros((4, 2))
    Bc[2, 0] = Bc[3, 1] = C1
    return M, C, K, Bk, Bc


def half_car_sine(motor: str, freq: float) -> tuple[float, float]:
    """Steady-state amplitudes of the mass-centre and front-wheel accelerations on a 5 mm sine (rear delayed)."""
    M, C, K, Bk, Bc = half_car(motor)
    w = 2 * np.pi * freq
    road = np.array([1.0, np.exp(-1j * w * 2 * ARM / SPEED)]) * AMPLITUDE
    q = np.linalg.solve(-w**2 * M + 1j * w * C + K, (Bk + 1j * w * Bc) @ road)
    return abs(w**2 * q[0]), abs(w**2 * q[2])


def half_car_jump(motor: str, ramp: float) -> tuple[float, float]:
    """Peaks of the mass-centre and front-wheel accelerations over the 0.1 m jump (RK45, restarted at the kinks)."""
    M, C, K, Bk, Bc = half_car(motor)
    Minv = np.linalg.inv(M)
    delay = 2 * ARM / SPEED
    knots = np.array([6.0, 6.0 + ramp, 6.5, 6.5 + ramp])

    def road(t: float) -> tuple[np.ndarray, np.ndarray]:
        h = np.array([np.interp(t - d, knots, [0, 0.1, 0.1, 0]) for d in (0.0, delay)])
        v = np.array([(0.1 / ramp if knots[0] <= t - d < knots[1] else -0.1 / ramp if knots[2] <= t - d < knots[3] else 0.0)
                      for d in (0.0, delay)])
        return h, v

    def accel(t: float, y: np.ndarray) -> np.ndarray:
        h, v = road(t)
        return Minv @ (Bk @ h + Bc @ v - K @ y[:4] - C @ y[4:])

    breaks = np.unique(np.concatenate([[0.0, 10.0], knots, knots + delay]))
    y = np.zeros(8)
    cg = wheel = 0.0
    for a, b in zip(breaks[:-1], breaks[1:]):  # restarted at every kink of the road
        t_eval = np.arange(math.ceil(a * 1000 - 1e-6), math.floor(b * 1000 + 1e-6) + 1) / 1000.0
        t_eval = np.unique(np.clip(np.append(t_eval, [a, b]), a, b))
        sol = solve_ivp(lambda t, s: np.concatenate([s[4:], accel(t, s)]), (a, b), y, rtol=1e-9, atol=1e-12,
                        t_eval=t_eval, max_step=2e-3)
        for t, s in zip(sol.t[:-1], sol.y.T[:-1]):  # the right limit of the road velocity at each sample
            acc = accel(t, s)
            cg, wheel = max(cg, abs(acc[0])), max(wheel, abs(acc[2]))
        y = sol.y[:, -1]
    return cg, wheel


def _verdict(flags: list[bool]) -> str:
    return "yes" if all(flags) else ("no" if not any(flags) else "partly")


def expected_verdicts() -> dict[str, str]:
    """Each claim's verdict from the references above and the rule its row states."""
    H, L = TABLE_II, TABLE_III
    pk = {(s, m, o): hand_peak(m, st, o) for s, st in (("H", H), ("L", L)) for m in ("integral", "detached") for o in ("Ft", "body_accel", "Fn")}
    pk |= {("L", "suspended", o): hand_peak("suspended", L, o) for o in ("Ft", "body_accel", "Fn")}
    v = lambda s, m, o: pk[s, m, o][0]
    fq = lambda s, m, o: pk[s, m, o][1]
    e: dict[str, str] = {}
    e["III.C-1"] = _verdict([v("H", "detached", "Ft") < v("H", "integral", "Ft")])
    e["III.C-2"] = _verdict([abs(v("H", "integral", "Ft") - v("H", "detached", "Ft") - FIG6_DIFFERENCE) <= 0.25 * FIG6_DIFFERENCE])
    f = np.geomspace(fq("H", "detached", "body_accel"), 30.0, 400)[1:]
    ai, ad = (quarter_by_hand(*TABLE_I[m], *H, f)["body_accel"] for m in ("integral", "detached"))
    e["III.C-3"] = _verdict([v("H", "integral", "body_accel") > v("H", "detached", "body_accel"),
                             FIG7_RESONANCE_BAND[0] <= fq("H", "integral", "body_accel") <= FIG7_RESONANCE_BAND[1],
                             fq("H", "integral", "body_accel") < fq("H", "detached", "body_accel"), bool(np.all(ai < ad))])
    f = np.geomspace(0.5, fq("H", "integral", "body_accel"), 400)[:-1]
    ai, ad = (quarter_by_hand(*TABLE_I[m], *H, f)["body_accel"] for m in ("integral", "detached"))
    share = float(np.mean(ad < ai))
    e["III.C-4"] = "yes" if share == 1.0 else ("no" if share < 0.5 else "partly")
    rel = abs(v("H", "integral", "Fn") - v("H", "detached", "Fn")) / max(v("H", "integral", "Fn"), v("H", "detached", "Fn"))
    assert rel <= 0.10 and fq("H", "integral", "Fn") < fq("H", "detached", "Fn")
    e["III.C-5"] = "yes"
    e["III.D-1"] = _verdict([v("L", m, "Ft") < v("H", m, "Ft") for m in ("integral", "detached")] + [v("L", "detached", "Ft") < v("L", "integral", "Ft")])
    e["III.D-2"] = _verdict([abs(v("L", "integral", "Ft") - v("L", "detached", "Ft") - FIG9_DIFFERENCE) <= 0.25 * FIG9_DIFFERENCE])
    rel = abs(v("L", "integral", "body_accel") - v("L", "detached", "body_accel")) / max(v("L", "integral", "body_accel"), v("L", "detached", "body_accel"))
    e["III.D-3"] = _verdict([v("L", m, "body_accel") < 0.75 * v("H", m, "body_accel") for m in ("integral", "detached")] + [rel <= 0.10])
    rel = abs(v("L", "integral", "Fn") - v("L", "detached", "Fn")) / max(v("L", "integral", "Fn"), v("L", "detached", "Fn"))
    e["III.D-4"] = _verdict([rel <= 0.10])
    e["III.D-5"] = _verdict([abs(v("L", "integral", o) - v("L", "detached", o)) < abs(v("H", "integral", o) - v("H", "detached", o)) for o in ("Ft", "body_accel")])
    for cid, o, factor in (("IV.B-1", "Ft", 1.0), ("IV.B-2", "body_accel", 0.8), ("IV.B-3", "Fn", 0.8)):
        e[cid] = _verdict([v("L", "suspended", o) < factor * v("L", m, o) for m in ("detached", "integral")])
    jumps = {(m, r): half_car_jump(m, r) for m in ("integral", "detached") for r in (0.01, 0.05)}
    e["V.C-1"] = _verdict([jumps["detached", r][0] > jumps["integral", r][0] for r in (0.01, 0.05)])  # rows try more ramps
    e["V.C-2"] = _verdict([jumps["detached", r][1] > jumps["integral", r][1] for r in (0.01, 0.05)])
    sines = {(m, fr): half_car_sine(m, fr) for m in ("integral", "detached") for fr in (10.0, 15.0)}
    e["V.D-1"] = _verdict([sines["integral", 15.0][0] < sines["detached", 15.0][0]])
    e["V.D-2"] = _verdict([sines["integral", 15.0][1] < sines["detached", 15.0][1]])
    hops = {(s, m): hop_frequency(m, st) for s, st in (("H", H), ("L", L)) for m in ("integral", "detached")}
    low_ok = all(hops["L", m] < 15.0 for m in ("integral", "detached"))
    high_ok = all(hops["H", m] < 15.0 for m in ("integral", "detached"))
    e["V.D-3"] = "yes" if low_ok and high_ok else ("partly" if low_ok or high_ok else "no")
    q = {(m, fr): quarter_by_hand(*TABLE_I[m], *H, np.array([fr]))["body_accel"][0] for m in ("integral", "detached") for fr in (10.0, 15.0)}
    e["V.D-4"] = _verdict([q["integral", 15.0] < q["detached", 15.0]])
    e["V.E-1"] = _verdict([sines["integral", 10.0][0] > sines["detached", 10.0][0]])
    e["V.E-2"] = _verdict([sines["integral", 10.0][1] > sines["detached", 10.0][1]])
    e["V.E-3"] = _verdict([q["integral", 10.0] > q["detached", 10.0]])
    e["V.E-4"] = _verdict([sines[m, 15.0][k] > sines[m, 10.0][k] for m in ("integral", "detached") for k in (0, 1)])
    # outside the models (lateral tyre force and handling; an undefined 'match'; cost): stated, not checked
    e["III.C-6"] = e["IV.B-4"] = e["VI-1"] = "unchecked"
    return e


# ----- the paper report ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def paper_html(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str, subprocess.CompletedProcess[str]]:
    out = tmp_path_factory.mktemp("paper") / "out"
    p = mounttune("paper", "--out", str(out))
    assert p.returncode == 0, p.stderr
    return out / "paper.html", (out / "paper.html").read_text(encoding="utf-8"), p


def claim_rows(html: str) -> dict[str, tuple[str, str]]:
    body = re.search(r'<table id="claims-table">(.*?)</table>', html, re.S)
    assert body
    return {c: (v, row) for c, v, row in re.findall(r'<tr data-claim="([^"]+)" data-verdict="([^"]+)">(.*?)</tr>', body.group(1), re.S)}


def numbers(row: str) -> list[tuple[str, float]]:
    return [(lab, float(v) if v else math.nan) for lab, v in re.findall(r'data-label="([^"]*)" data-value="([^"]*)"', row)]


def test_paper_claims_verdicts_match_an_independent_recomputation(paper_html) -> None:
    _, html, p = paper_html
    rows = claim_rows(html)
    expected = expected_verdicts()
    assert set(rows) == set(expected)  # a claim added without a reference here fails
    got = {c: v for c, (v, _) in rows.items()}
    assert got == expected
    # the disagreements are where docs/core.md and docs/vehicle.md say they are, each with its reason
    assert {c for c, v in got.items() if v == "no"} == {"III.C-2", "III.D-2"}
    assert got["V.C-1"] == "partly"
    for c, (v, row) in rows.items():
        if v != "yes":
            assert "<strong>Why:</strong>" in row, c
    lines = p.stdout.strip().splitlines()
    assert lines[-1] == f"report: {paper_html[0]}" and f"{len(expected)} claims" in lines[-2]


def test_paper_claim_numbers_equal_the_references(paper_html) -> None:
    _, html, _ = paper_html
    rows = claim_rows(html)
    n = dict(numbers(rows["III.C-1"][1]))
    assert n["peak Ft, integral"] == pytest.approx(hand_peak("integral", TABLE_II, "Ft")[0], rel=1e-9)
    assert n["peak Ft, detached (split)"] == pytest.approx(hand_peak("detached", TABLE_II, "Ft")[0], rel=1e-9)
    diff = dict(numbers(rows["III.C-2"][1]))["difference of the peaks"]
    assert diff == pytest.approx(hand_peak("integral", TABLE_II, "Ft")[0] - hand_peak("detached", TABLE_II, "Ft")[0], rel=1e-8)
    assert 10.5 < diff / FIG6_DIFFERENCE < 11.5  # docs/core.md: 11.0 times the paper's value
    s = dict(numbers(rows["IV.B-2"][1]))
    assert s["peak body_accel, suspended"] == pytest.approx(hand_peak("suspended", TABLE_III, "body_accel")[0], rel=1e-9)
    # whole vehicle: the simulated steady-state peaks (t ≥ 2 s) against the half car's exact amplitudes
    for cid, freq in (("V.D-1", 15.0), ("V.E-1", 10.0)):
        n = numbers(rows[cid][1])
        assert n[0][1] == pytest.approx(half_car_sine("integral", freq)[0], rel=0.03)
        assert n[1][1] == pytest.approx(half_car_sine("detached", freq)[0], rel=0.03)
    # the unchecked claims' numbers: the seed §IV.B mount (m3 = 20 kg, k3 = 32 kN/m) on Table III's
    # k1 = 180 kN/m, k2 = 16 kN/m with m1 = 30 kg: √(32000/20)/2π and √(196000/50)/2π by hand
    m = dict(numbers(rows["IV.B-4"][1]))
    assert m["motor on its mount √(k3/m3)/2π, §IV.B mount"] == pytest.approx(math.sqrt(32000.0 / 20.0) / (2 * math.pi), rel=1e-12)
    assert m["wheel hop √((k1 + k2)/(m1 + m3))/2π"] == pytest.approx(math.sqrt(196000.0 / 50.0) / (2 * math.pi), rel=1e-12)
    st = dict(numbers(rows["III.C-6"][1]))
    ti, td = hand_peak("integral", TABLE_II, "Ft")[0], hand_peak("detached", TABLE_II, "Ft")[0]
    assert st["integral above detached"] == pytest.approx(100.0 * (ti - td) / td, rel=1e-8)
    jump = dict(numbers(rows["V.C-1"][1]))
    cg_i, _ = half_car_jump("integral", 0.05)
    assert jump["ramp 0.05 s: integral"] == pytest.approx(cg_i, rel=0.02)


def test_paper_figures_and_blocks(paper_html) -> None:
    _, html, _ = paper_html
    data = figure_data(html)
    quarter = {"fig-6-8", "fig-9-11", "fig-13-15"}
    vehicle = {"fig-19-20", "fig-22-23", "fig-25-26"}
    assert quarter | vehicle <= set(data)
    f = np.array(data["fig-6-8"]["freqs_hz"])
    np.testing.assert_allclose(data["fig-6-8"]["curves"]["integral"]["amplitude"]["contact_force_total"],
                               quarter_by_hand(60.0, 330.0, *TABLE_II, f)["Ft"], rtol=1e-8)
    np.testing.assert_allclose(data["fig-13-15"]["curves"]["suspended"]["amplitude"]["body_force"],
                               quarter_by_hand(30.0, 330.0, *TABLE_III, f, **SECTION_IV)["Fn"], rtol=1e-8)
    for fid in quarter | vehicle:
        sec = re.search(rf'<section id="{fid}">(.*?)</section>', html, re.S).group(1)
        assert '<p class="paper"><span class="tag">The paper states</span>' in sec  # what the paper's figure shows
        assert '<p class="adds"><span class="tag">mounttune computes</span>' in sec  # kept apart
        assert f'<figure data-figure="{fid}">' in sec and "<svg" in sec
    # one SVG id namespace per figure: no id defined twice on the page
    ids = re.findall(r'\bid="([^"]+)"', html)
    assert len(ids) == len(set(ids))


# ----- in the browser -----------------------------------------------------------------------------
def browse(path: Path, shot: Path, exe: str) -> dict:
    from playwright.sync_api import sync_playwright

    url = path.resolve().as_uri()
    seen: dict = {"blocked": [], "failed": [], "errors": []}

    def route(r) -> None:
        u = r.request.url
        if u == url or u.startswith(("data:", "about:")):
            r.continue_()
        else:
            seen["blocked"].append(u)
            r.abort()

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.route("**/*", route)
            page.on("requestfailed", lambda req: seen["failed"].append(req.url))
            page.on("console", lambda m: seen["errors"].append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: seen["errors"].append(str(e)))
            page.goto(url, wait_until="load")
            seen["figures"] = page.eval_on_selector_all(
                "figure[data-figure] svg",
                "els => els.map(e => [e.closest('figure').dataset.figure, e.getBoundingClientRect().width, e.getBoundingClientRect().height])")
            links = page.eval_on_selector_all("a[href]", "els => els.map(e => e.getAttribute('href'))")
            seen["links"] = links
            seen["missing"] = [h for h in links if not h.startswith("#") or page.query_selector(h) is None]
            seen["rows"] = page.eval_on_selector_all("#designs-table tr[data-design], #claims-table tr[data-claim]",
                                                     "els => els.map(e => e.dataset.design || e.dataset.claim)")
            page.screenshot(path=str(shot), full_page=True)
        finally:
            browser.close()
    print(f"screenshot: {shot}")
    return seen


@pytest.mark.parametrize("kind", ["compare", "paper"])
def test_reports_in_headless_chromium(kind: str, request, chromium: str, tmp_path: Path) -> None:
    path, html, _ = request.getfixturevalue(f"{kind}_html")
    seen = browse(path, tmp_path / f"{kind}.png", chromium)
    assert seen["blocked"] == [] and seen["failed"] == [] and seen["errors"] == []
    expected = ({"fig-frf", "fig-jump", "fig-sine10", "fig-sine15"} if kind == "compare"
                else {"fig-6-8", "fig-9-11", "fig-13-15", "fig-19-20", "fig-22-23", "fig-25-26"})
    assert {f[0] for f in seen["figures"]} == expected
    assert all(w > 100 and h > 100 for _, w, h in seen["figures"]), seen["figures"]
    assert len(seen["rows"]) == (len(DESIGNS) if kind == "compare" else len(claim_rows(html)))
    assert len(seen["links"]) >= 8 and seen["missing"] == []
    assert (tmp_path / f"{kind}.png").stat().st_size > 10_000
    urls = re.findall(r'(?:href|src)="([^"#][^"]*)"', html)
    assert all(u.startswith("data:") for u in urls) and "<link" not in html and "url(http" not in html
