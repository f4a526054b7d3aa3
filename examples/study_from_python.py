# %% [markdown]
# # A study loaded, changed and optimised from Python
#
# A study file is a TOML table: read it, change what you want as a dict, and `parse_study`
# validates it exactly as `mounttune pareto` would (a bad value raises `InputError` naming the key).
# Here the default study is driven faster (ISO class C at 30 m/s instead of 20 m/s) with ±20 mm of
# motor rattle space instead of ±15 mm, and optimised over a 60 × 60 grid of k3, c3.

# %%
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt

from mounttune import QuarterCarProblem, load_study, optimize, parse_study, plot_front

path = Path("studies/default.toml")
default = load_study(path)
print(default.description)

table = tomllib.loads(path.read_text(encoding="utf-8"))
table["road"] = {"class": "C", "speed": 30.0}
table["constraints"]["rattle_space"]["max"] = 0.02  # m: 3σ motor travel within ±20 mm
table["description"] = "The default study on ISO C at 30 m/s with ±20 mm of rattle space"
study = parse_study(table, default_name="faster")
print(study.road, [c.limit for c in study.constraints])

# %% [markdown]
# `optimize` runs any registered optimiser on the study's problem; the settings are validated as
# the study file's `[optimizer.grid]` table would be.

# %%
problem = QuarterCarProblem(study)
front = optimize(problem, "grid", {"points": 60}, seed=study.seed)
print(f"{len(front)} designs on the front of {front.provenance.evaluations} evaluated in {front.provenance.wall_time:.2f} s")

# %% [markdown]
# In a notebook the front shows as a table (`Front._repr_html_`: every variable, objective and
# constraint with its unit, each constraint's limit in the foot; long fronts evenly thinned):

# %%
front

# %% [markdown]
# One call plots it, here with the study's baselines (the integral and detached motors, the
# seed's mount) beside the same front on the default study's road:

# %%
baselines = {name: ev.F[0] for name, ev in problem.evaluate_baselines().items()}
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
plot_front(front, ax=ax1, baselines=baselines)
ax1.set_title("ISO C at 30 m/s, ±20 mm rattle space", fontsize=9)
default_problem = QuarterCarProblem(default)
plot_front(optimize(default_problem, "grid", {"points": 60}, seed=default.seed), ax=ax2,
           baselines={name: ev.F[0] for name, ev in default_problem.evaluate_baselines().items()})
ax2.set_title("the default study: ISO C at 20 m/s, ±15 mm", fontsize=9)
fig.tight_layout()
