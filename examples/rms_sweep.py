# %% [markdown]
# # Exact RMS over a grid of mount stiffness and damping
#
# The RMS of every output of the suspended-motor quarter car over an ISO 8608 road, for a whole grid
# of mount designs in one call: the car's parameters may be arrays, and `rms` returns arrays of
# their broadcast shape. Under white road velocity (ISO 8608, waviness 2, no band limits) the
# values are **exact** H2 integrals, as `method` says.

# %%
import numpy as np

from mounttune import RoadSpectrum, preset, rms

k3 = np.geomspace(1e4, 3e5, 30)  # mount stiffness (N/m)
c3 = np.geomspace(50.0, 5e3, 25)  # mount damping (N·s/m)
K3, C3 = np.meshgrid(k3, c3, indexing="ij")  # (30, 25) designs
car = preset("seed-low", "suspended", k3=K3, c3=C3)
road = RoadSpectrum.iso("C", 20.0)  # ISO class C at 20 m/s
res = rms(car, road, ["contact_force", "body_accel", "motor_rattle"])
print(res.method)
print({name: v.shape for name, v in res.values.items()})

# %% [markdown]
# The design with the lowest RMS dynamic tyre load on this grid, and the same design's body
# acceleration:

# %%
i, j = np.unravel_index(np.argmin(res.values["contact_force"]), K3.shape)
print(f"k3 = {K3[i, j]:.4g} N/m, c3 = {C3[i, j]:.4g} N·s/m: "
      f"contact force {res.values['contact_force'][i, j]:.4g} N, body acceleration {res.values['body_accel'][i, j]:.4g} m/s²")

# %% [markdown]
# A single design shows as a table in a notebook (`RmsResult._repr_html_`), with units in the
# headers and how each value was obtained in the foot:

# %%
rms(preset("seed-low", "suspended", k3=K3[i, j], c3=C3[i, j]), road)

# %% [markdown]
# The contact force over the grid, as contour lines:

# %%
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(6, 4))
cs = ax.contour(K3, C3, res.values["contact_force"], levels=12)
ax.clabel(cs, fontsize=7, fmt="%.0f")
ax.plot(K3[i, j], C3[i, j], "*", ms=12, color="C3", label="lowest contact force")
ax.set(xscale="log", yscale="log", xlabel="k3 (N/m)", ylabel="c3 (N·s/m)", title="RMS contact force (N), ISO C at 20 m/s")
ax.legend()
