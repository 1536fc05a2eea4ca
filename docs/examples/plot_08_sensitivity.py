"""
What governs the flexible wing's saving: a global sensitivity study
===================================================================

A one-at-a-time study moves each parameter alone; Sobol' indices ask how much of the variance
of a metric each parameter explains when all of them move at once (first-order :math:`S_1`:
alone; total :math:`S_T`: with its interactions). :func:`flapsim.studies.sensitivity` draws
the points with SALib, solves every point's steady state for both systems with the sweep
engine, and estimates the indices with 95 % bootstrap intervals.

Here five of Table 1's parameters vary by ±30 % around the hawkmoth, at its flapping
frequency, and the metric is the energy ratio FWS/RWS. The base sample count is kept small so that the example
runs while the documentation builds: its intervals are wide. The README's study of all eleven
physical parameters over the same ±30 % box used many more points; it gives their number, its
indices with their intervals, and how many points intervals of 0.05 would take.
"""

import numpy as np

import flapsim
from flapsim.plots.sensitivity import sensitivity_figure
from flapsim.studies import Range, sensitivity

base = flapsim.hawkmoth()
names = ("wing_length", "transmission_ratio", "wing_frequency", "thorax_stiffness",
         "drag_coefficient")
ranges = [Range(name, 0.7 * getattr(base, name), 1.3 * getattr(base, name)) for name in names]
ds = sensitivity(ranges, metrics=("energy_ratio",), samples=128, seed=1, progress=False)
print(f"N = {ds.attrs['samples']} base samples, {ds.attrs['points']} points per system, "
      f"{ds.attrs['failed']} failed")
ratio = ds["value"].sel(metric="energy_ratio").values
print(f"energy ratio over the box: mean {np.nanmean(ratio):.3f}, 5-95 %: "
      f"{np.nanpercentile(ratio, 5):.3f}-{np.nanpercentile(ratio, 95):.3f}, "
      f"the FWS saves at {np.mean(ratio < 1):.0%} of the points")

# %%
# The indices, largest total first. What places the drive's frequency against the two systems'
# natural frequencies (the wing's length and natural frequency, the transmission ratio, the
# thorax's stiffness) governs the saving; the drag coefficient, which scales both systems'
# losses alike, hardly moves the ratio.

at = ds.sel(metric="energy_ratio")
for name in sorted(names, key=lambda n: -float(at["total"].sel(parameter=n))):
    p = at.sel(parameter=name)
    print(f"{name:20s}: S1 = {float(p['first_order']):6.3f} ± {float(p['first_order_conf']):.3f}"
          f", ST = {float(p['total']):6.3f} ± {float(p['total_conf']):.3f}")
assert min(names, key=lambda n: float(at["total"].sel(parameter=n))) == "drag_coefficient"
figure = sensitivity_figure(ds)
