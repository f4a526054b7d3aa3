# %% [markdown]
# # Reading a results folder back
#
# `mounttune pareto --out DIR` writes a results folder: `front.json`, `front.csv`, `decision.json`,
# `candidates.npz` (every evaluated design), a copy of the study and the report. `load_results`
# reads it back, checks it (the study's sha256, the mounttune version, the candidates against
# front.json) and rebuilds the front, without the original study file or a rerun.

# %%
import contextlib
import io
import tempfile

from mounttune import load_results, plot_front
from mounttune.cli import main

out = tempfile.mkdtemp(prefix="mounttune-results-")
with contextlib.redirect_stdout(io.StringIO()) as printed:  # the command's summary, shown below in part
    status = main(["pareto", "studies/default.toml", "--points", "50", "--no-report", "--out", out])
print("exit status", status)
print("\n".join(printed.getvalue().splitlines()[:2]))

# %% [markdown]
# In a notebook the results show as tables: the run, the recommended design of `decision.json`
# and the front, each column with its unit.

# %%
res = load_results(out)
res

# %% [markdown]
# The pieces are plain Python objects: the study, the front (`X`, `F`, `C` in SI units), front.json
# and decision.json as dicts.

# %%
rec = res.decision["recommended"]
print(rec["name"], {k: round(v, 1) for k, v in rec["design"].items()})
print({k: round(v, 4) for k, v in rec["objectives"].items()})
print(f"front: X {res.front.X.shape}, F {res.front.F.shape}; hypervolume {res.data['hypervolume']:.4g} N·m/s² "
      f"against the reference point ({', '.join(f'{v:.4g}' for v in res.data['reference_point'])})")

# %% [markdown]
# `plot_front` takes the results folder itself: front.json supplies the baselines and the knee.

# %%
ax = plot_front(res)
ax.set_title(f"{res.study.name}: {len(res.front)} front designs", fontsize=9)
ax.figure.tight_layout()
