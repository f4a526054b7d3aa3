# %% [markdown]
# # A whole-vehicle study
#
# `studies/vehicle.toml` tunes the front and rear motor mounts of a small electric car with a driver
# seat: the worst wheel's RMS dynamic tyre load against the ISO 2631-1 vibration total value at the
# seat, every metric the exact whole-vehicle RMS with the wheelbase delay. Its own optimiser is
# NSGA-II with 1000 trials; here 300 trials show the workflow in a few seconds (the front is then
# coarser than the study's own).

# %%
from mounttune import load_study, optimize, plot_front
from mounttune.design.vehicle_problem import problem_for  # VehicleProblem for a vehicle study

study = load_study("studies/vehicle.toml")
print(study.model, study.vehicle.name, study.objectives)
print([f"{v.name} in [{v.low:g}, {v.high:g}]" for v in study.variables])

problem = problem_for(study)
front = optimize(problem, "optuna", {"trials": 300, "batch": 50}, seed=study.seed)  # in memory: no storage
print(f"{len(front)} front designs of {front.provenance.evaluations} evaluated in {front.provenance.wall_time:.2f} s")
front

# %%
baselines = {name: ev.F[0] for name, ev in problem.evaluate_baselines().items()}
ax = plot_front(front, baselines=baselines)
ax.set_title("vehicle study, NSGA-II, 300 trials", fontsize=9)
ax.figure.tight_layout()
