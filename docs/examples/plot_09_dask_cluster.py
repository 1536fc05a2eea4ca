"""
A sweep on a Dask cluster
=========================

With ``pip install 'flapsim[dask]'``, :func:`flapsim.sweep` runs on a ``dask.distributed``
cluster: its continuation runs are cut into segments and sent to the workers as plain data
(parameters, mesh, the last orbits as float64 arrays); each worker builds and compiles its
own functions once and sends back the points' metrics. The numbers are those of the sweep
in this process, bit for bit.

A real cluster has a scheduler on one machine and workers on many (the README shows the
commands). Here the example starts a small one of its own, two worker processes of one
thread each on this machine, sweeps the force amplitude and the frequency on it, and checks
the result against the same sweep solved here. On two cores the cluster is not faster than
the sweep's own processes: it pays with more cores or machines.
"""

import time

import numpy as np
from distributed import Client, LocalCluster

import flapsim
import flapsim.plots

axes = [flapsim.parse_axis("force_amplitude=1,1.5,2"), flapsim.parse_axis("frequency=15:35:41")]

# dask starts its workers as fresh Python processes, which import this file again: the
# guard keeps them from starting clusters of their own, as in any script that starts
# processes.
if __name__ == "__main__":
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        begin = time.perf_counter()
        ds = flapsim.sweep(axes, scheduler=client, progress=False)
        on_cluster = time.perf_counter() - begin
        workers = len(client.scheduler_info()["workers"])

    begin = time.perf_counter()
    here = flapsim.sweep(axes, progress=False)
    in_process = time.perf_counter() - begin
    points = ds["energy_input"].size
    same = all(np.array_equal(ds[name].values, here[name].values, equal_nan=True)
               for name in ("energy_input", "thorax_amplitude", "mean_rectified_aero_force"))
    print(f"{points} points on {workers} dask workers in {on_cluster:.1f} s, in this process's "
          f"own pool in {in_process:.1f} s; identical to the bit: {same}")
    assert same

# %%
# The study itself is the paper's Figure 4: a stronger muscle moves the stroke's peak to lower
# frequencies (the drag damps more at a larger stroke), and the flexible wing starts saving
# energy at a lower frequency.

if __name__ == "__main__":
    frequency = ds["frequency"].values
    peaks, onsets = [], []
    for amplitude in ds["force_amplitude"].values:
        at = ds.sel(force_amplitude=amplitude)
        stroke = at["thorax_amplitude"].sel(system="rigid").values
        ratio = (at["energy_input"].sel(system="flexible") / at["energy_input"].sel(system="rigid"))
        peaks.append(frequency[np.argmax(stroke)])
        onsets.append(frequency[ratio.values < 1].min())
        print(f"F0 = {amplitude:g} N: the RWS stroke peaks at {peaks[-1]:.1f} Hz; the FWS saves "
              f"from {onsets[-1]:.1f} Hz")
    assert np.all(np.diff(peaks) < 0) and np.all(np.diff(onsets) < 0)
    figure = flapsim.plots.sweep_figure(ds, title="force amplitude × frequency, solved on dask")
