"""The report's figures: hand-written SVG (report/figures_svg.py today) against the matplotlib
renderer it replaced (the same module at git revision ``--baseline-rev``), on the same inputs.

The inputs are recorded from one ``build_context`` of a default-study results folder (written here
by ``mounttune pareto --no-report``); each figure function is then timed on them, best of
``--repeat``, both renderers in the same run (ratios, not absolute times, are the result). The
design-space map is new (no baseline): its grid evaluation and drawing are timed alone.

    python benchmarks/bench_figures.py [--json] [--baseline-rev 747b44a] [--repeat 3]
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from _harness import emit, timed

ROOT = Path(__file__).resolve().parents[1]
COMPARED = ("pareto_figure", "response_figure", "trace_figure")
NEW_ONLY = ("design_space", "design_space_figure")


def _baseline_module(rev: str, where: Path) -> Any:
    """The matplotlib figures module of revision ``rev``, imported inside the mounttune.report package."""
    text = subprocess.run(["git", "show", f"{rev}:src/mounttune/report/figures_svg.py"], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout
    path = where / "_figures_mpl.py"
    path.write_text(text, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("mounttune.report._figures_mpl", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--baseline-rev", default="747b44a")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    import mounttune.report.html as H

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        subprocess.run([sys.executable, "-m", "mounttune", "pareto", str(ROOT / "studies" / "default.toml"), "--out", str(out),
                        "--no-report", "--no-plot"], check=True, capture_output=True)
        calls: dict[str, list[tuple[tuple[Any, ...], dict[str, Any]]]] = {n: [] for n in COMPARED + NEW_ONLY}
        originals = {n: getattr(H, n) for n in calls}

        def recorder(name: str) -> Any:
            def record(*a: Any, **k: Any) -> Any:
                calls[name].append((a, k))
                return originals[name](*a, **k)
            return record

        for n in calls:
            setattr(H, n, recorder(n))
        H.build_context(H.load_results(out))
        for n, f in originals.items():
            setattr(H, n, f)
        old = _baseline_module(args.baseline_rev, Path(tmp))

        def run_all(mod: Any, name: str) -> None:
            for a, k in calls[name]:
                if mod is not new:  # the old renderer had no overlay (None on the default study)
                    k = {key: v for key, v in k.items() if key != "overlay"}
                getattr(mod, name)(*a, **k)

        import mounttune.report.figures_svg as new
        from mounttune.review import design_space as ds

        result: dict[str, Any] = {"baseline_rev": args.baseline_rev, "repeat": args.repeat}
        total_new = total_old = 0.0
        for name in COMPARED:
            t_new, _ = timed(run_all, new, name, repeat=args.repeat)
            t_old, _ = timed(run_all, old, name, repeat=args.repeat)
            total_new += t_new
            total_old += t_old
            result[f"{name}_calls"] = len(calls[name])
            result[f"{name}_svg_s"] = round(t_new, 4)
            result[f"{name}_matplotlib_s"] = round(t_old, 4)
            result[f"{name}_speedup"] = round(t_old / t_new, 1)
        result["compared_svg_s"] = round(total_new, 4)
        result["compared_matplotlib_s"] = round(total_old, 4)
        result["compared_speedup"] = round(total_old / total_new, 1)
        t_grid, _ = timed(run_all, ds, "design_space", repeat=args.repeat)
        t_map, _ = timed(run_all, new, "design_space_figure", repeat=args.repeat)
        result["design_space_grid_s"] = round(t_grid, 4)
        result["design_space_figure_s"] = round(t_map, 4)
        result["all_figures_svg_s"] = round(total_new + t_grid + t_map, 4)
    emit(result, args.json)


if __name__ == "__main__":
    main()
