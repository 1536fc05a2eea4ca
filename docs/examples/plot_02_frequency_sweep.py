"""
A frequency sweep: where flexibility pays
=========================================

The paper's Section 3.4 varies the flapping frequency over a range about the hawkmoth's
natural frequencies (its grid is data: ``flapsim.paper.FREQUENCIES``). A sweep continues the
periodic orbit from one frequency to the next, for both systems, and returns an
:class:`xarray.Dataset` of every metric over the grid (SI units, in its attributes).
"""

import numpy as np

import flapsim
import flapsim.plots
from flapsim.paper import FREQUENCIES

ds = flapsim.sweep([flapsim.Axis("frequency", FREQUENCIES)], systems=("rigid", "flexible"),
                   progress=False)
frequency = ds["frequency"].values
energy = ds["energy_input"]

# %%
# The drag is quadratic in the wing's velocity, so the damping grows with the stroke. Driven
# this hard, each system's stroke peaks well below its linear natural frequency about rest (the
# metric ``natural_frequency_1``), and the mean aerodynamic force, which follows the thorax
# velocity rather than its displacement, peaks higher than the stroke (the paper's Section
# 3.4.1 says the same).

for system in ("rigid", "flexible"):
    at = ds.sel(system=system)
    stroke = frequency[int(np.nanargmax(at["thorax_amplitude"].values))]
    force = frequency[int(np.nanargmax(at["mean_rectified_aero_force"].values))]
    most = frequency[int(np.nanargmax(at["energy_input"].values))]
    natural = float(at["natural_frequency_1"].isel(frequency=0))
    print(f"{system:8s}: linear natural frequency {natural:.2f} Hz; the peaks of the stroke at "
          f"{stroke:.2f} Hz, of the input energy at {most:.2f} Hz, of the force at {force:.2f} Hz")
    assert stroke < natural and stroke < force

ratio = (energy.sel(system="flexible") / energy.sel(system="rigid")).values
onset = frequency[ratio < 1].min()
assert (ratio[frequency >= onset] < 1).all()  # the FWS saves everywhere above the onset
best = frequency[int(np.nanargmin(ratio))]
print(f"the FWS needs less input energy than the RWS from {onset:.2f} Hz up; its lowest "
      f"ratio on the grid is {np.nanmin(ratio):.3f}, at {best:.2f} Hz")

# %%
# The four panels are those of the paper's Figures 4-7 for one curve per system: the stroke,
# the mean rectified aerodynamic force, the input energy, and the ratio of the two systems'
# input energies (below 1 where the flexible wing saves).

figure = flapsim.plots.sweep_figure(ds, title="the hawkmoth over the frequency: both systems")
