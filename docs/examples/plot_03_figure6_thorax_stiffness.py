"""
The paper's Figure 6: thorax stiffness
======================================

Section 3.4.3 of the paper asks what a stiffer thorax does to both systems. The study's
values, frequency grid and mode count are data in :mod:`flapsim.paper` (the same that
``flapsim reproduce`` runs for all four studies of Section 3.4, with the report that checks
each of the paper's claims).
"""

import numpy as np

import flapsim
import flapsim.plots
from flapsim.options import SYSTEM_LABELS
from flapsim.paper import FREQUENCIES, N_MODES, STUDIES

study = next(s for s in STUDIES if s.figure == 6)
print(f"Figure {study.figure} (Section {study.section}): {study.values_text()}, "
      f"{len(FREQUENCIES)} frequencies from {min(FREQUENCIES):g} to {max(FREQUENCIES):g} Hz")

ds = flapsim.sweep([flapsim.Axis(study.parameter, study.values),
                    flapsim.Axis("frequency", FREQUENCIES)], n_modes=N_MODES, progress=False)

# %%
# The paper reads the figure thus: as the thorax stiffens, the largest stroke falls and moves
# to a higher frequency, the largest mean aerodynamic force is nearly kept, and the largest
# input energy falls, in both systems. The numbers of this run:

frequency = ds["frequency"].values
for system in ("rigid", "flexible"):
    print(f"{SYSTEM_LABELS[system]}:")
    peaks = []
    for value in study.values:
        at = ds.sel({study.parameter: value, "system": system})
        stroke = at["thorax_amplitude"].values
        peaks.append((stroke.max(), frequency[np.argmax(stroke)],
                      at["mean_rectified_aero_force"].values.max(), at["energy_input"].values.max()))
        print(f"  k = {value:6.0f} N/m: largest stroke {peaks[-1][0] * 1e6:6.1f} µm at "
              f"{peaks[-1][1]:5.2f} Hz, largest force {peaks[-1][2] * 1e3:5.2f} mN, "
              f"largest E_in {peaks[-1][3] * 1e3:5.3f} mJ")
    stroke, where, force, energy = np.array(peaks).T
    assert np.all(np.diff(stroke) < 0) and np.all(np.diff(where) > 0)
    assert np.all(np.diff(energy) < 0) and np.ptp(force) < 0.1 * force.mean()

ratio = ds["energy_input"].sel(system="flexible") / ds["energy_input"].sel(system="rigid")
middle = float(np.median(FREQUENCIES))
high = ratio.sel(frequency=slice(middle, None))
print(f"energy ratio FWS/RWS from {middle:g} Hz up: {float(high.min()):.3f}-{float(high.max()):.3f}")
assert (high < 1).all()

# %%
# Solid lines are the rigid wings, dashed the flexible; the last panel is the ratio of their
# input energies, which favours the flexible wing at mid-to-high frequencies for every
# stiffness (from the middle of the grid up, checked above).

figure = flapsim.plots.study_figure(ds, study.parameter, scale=study.scale, unit=study.unit,
                                    symbol=study.symbol, value_format=study.value_format,
                                    title=f"Figure {study.figure}: thorax stiffness")
