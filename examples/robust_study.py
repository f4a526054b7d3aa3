# %% [markdown]
# # A robust study
#
# `studies/robust.toml` is the default study made robust (its `[robust]` table): every design is
# evaluated at the corners and the centre of its mount's tolerance box (±15 % k3, ±20 % c3), for
# the car as it is and laden, and its objectives and constraints are the worst of those 10
# scenarios. The study also limits the motor's end-stop force in the seed's jump (an `[[events]]`
# table, simulated for every design in every scenario: the slow part); this example leaves the jump
# out so that a 30 × 30 grid takes a few seconds.

# %%
import tomllib
from pathlib import Path

from mounttune import QuarterCarProblem, optimize, parse_study, plot_front

table = tomllib.loads(Path("studies/robust.toml").read_text(encoding="utf-8"))
del table["events"], table["constraints"]["jump_end_stop"]  # no jump (see above)
study = parse_study(table, default_name="robust")
print(study.robust.mode, study.robust.tolerance, [c.name for c in study.robust.cases])
problem = QuarterCarProblem(study)
robust = optimize(problem, "grid", {"points": 30}, seed=study.seed)
print(f"robust front: {len(robust)} designs of {robust.provenance.evaluations} evaluated in {robust.provenance.wall_time:.2f} s")
robust

# %% [markdown]
# After the optimiser, each front design is checked densely: a 9 × 9 grid of its tolerance box in
# every load case (`check_points` in the study). `holds` says whether every constraint holds at
# every point of the grid, not only at the 10 scenarios the optimiser saw.

# %%
checks = problem.robust_check(robust.X)
for x, check in list(zip(robust.X, checks))[:: max(1, len(checks) // 6)]:
    margin = {c: check.worst[c] / robust.limits[robust.constraints.index(c)] for c in check.worst}
    closest = max(margin, key=margin.get)
    print(f"k3 = {x[0]:7.0f} N/m, c3 = {x[1]:5.0f} N·s/m: holds {check.holds} over {check.samples} points; "
          f"closest to its limit: {closest} at {100 * margin[closest]:.1f} % of it")
print(sum(c.holds for c in checks), "of", len(checks), "front designs hold over the dense grid")

# %% [markdown]
# The robust front against the nominal one (the same study without `[robust]`): robustness costs
# performance, and the figure shows how much. The robust front's objectives are the worst over the
# scenarios, so the two are not the same quantity; the nominal front is what the same designs
# would promise if the mount were exactly as specified and the car never laden.

# %%
del table["robust"]
nominal = optimize(QuarterCarProblem(parse_study(table, default_name="nominal")), "grid", {"points": 30}, seed=study.seed)

ax = plot_front(nominal)
ax.plot(robust.F[:, 0], robust.F[:, 1], "-s", color="C3", ms=3, label="robust front (worst of 10 scenarios)")
ax.legend(fontsize=8)
ax.set_title("nominal and robust fronts, 30 × 30 grid", fontsize=9)
ax.figure.tight_layout()
