"""The paper's Section 3.4 parameter study: sweep against CVODES transients, in one process.

4 parameters × 3 values × 2 systems × 81 frequencies (15–35 Hz) = 1,944 steady states,
paper formulation, hawkmoth defaults otherwise.  It times:
- the sweep engine, after a warm-up that builds and compiles the functions (start-up is not
  counted; best of 2): the four sweeps one by one (``sweep``: each sweep's runs of a system
  in lockstep) and together (``sweeps``: the runs of a system from all four sweeps in
  lockstep, 12 at a time), each in this process and over a pool of 2 processes;
- the transient route, the paper's procedure: CVODES from rest over 50 wingbeats per point,
  at the tolerances that match the orbits' input energy to ~1e-7.  Running all 1,944 takes
  minutes, so it is timed on every ``--stride``-th frequency of every run (all of them with
  ``--stride 1``), and the per-orbit time is scaled to the study.
It prints wall times, the time per orbit, the ratio, and how far the two routes' input
energies are apart on the sampled points.

Then a single study as a user runs it from the command line (issue 12): ``flapsim sweep
--vary frequency=15:35:81 --vary force_amplitude=1,1.5,2 --both --out b.csv`` (486 orbits)
and the same with 21 and 161 frequencies (126 and 966 orbits), each a whole process: the
slope of wall time against orbits is the cost of one orbit at the margin, start-up excluded,
set against CVODES transients timed in the same round (the median of :data:`CLI_REPEATS`
rounds).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import flapsim
from flapsim.studies import Axis, sweep, sweeps
from flapsim.transient import simulate

warnings.simplefilter("ignore", FutureWarning)
BEATS = 50
FREQUENCIES = tuple(np.linspace(15.0, 35.0, 81))
STUDIES = (("force_amplitude", (1.0, 1.5, 2.0)),
           ("transmission_ratio", (0.6e-3, 0.8e-3, 1.0e-3)),
           ("thorax_stiffness", (2280.0, 2850.0, 3420.0)),
           ("wing_mass", (35e-6, 50e-6, 65e-6)))
SYSTEMS = ("rigid", "flexible")
CLI_REPEATS = 7
CLI_SIZES = (21, 81, 161)  # frequencies: 126, 486 (the command) and 966 orbits


def run_study(route):
    """The four sweeps by one route; (wall time in s, datasets)."""
    definitions = [dict(axes=[Axis(name, values), Axis("frequency", FREQUENCIES)],
                        systems=SYSTEMS) for name, values in STUDIES]
    together, workers = route
    start = time.perf_counter()
    if together:
        datasets = sweeps(definitions, workers=workers, progress=False)
    else:
        datasets = [sweep(**d, workers=workers, progress=False) for d in definitions]
    return time.perf_counter() - start, datasets


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stride", type=int, default=10,
                        help="time CVODES on every STRIDE-th frequency (default 10)")
    args = parser.parse_args()
    n_orbits = len(STUDIES) * 3 * len(SYSTEMS) * len(FREQUENCIES)

    # warm-up: build and compile every model and function once (start-up, not counted)
    sweep([Axis("frequency", FREQUENCIES[:3])], systems=SYSTEMS, workers=1, progress=False)

    routes = {(False, 1): "sweep() one by one, 1 process",
              (False, 2): "sweep() one by one, 2 processes (runs split)",
              (True, 1): "sweeps() together, 1 process",
              (True, 2): "sweeps() together, 2 processes"}
    results = {route: min((run_study(route) for _ in range(2)), key=lambda r: r[0])
               for route in routes}
    datasets = results[False, 1][1]
    for route in routes:  # every route gives the same numbers
        for a, b in zip(datasets, results[route][1]):
            np.testing.assert_allclose(a["energy_input"].values, b["energy_input"].values,
                                       rtol=1e-9)
    failed = sum(int((ds["failure"] != "").sum()) for ds in datasets)

    transient_times, differences, jobs = [], [], []
    base = flapsim.hawkmoth()
    for (name, values), ds in zip(STUDIES, datasets):
        for value in values:
            for system in SYSTEMS:
                model = flapsim.model(0 if system == "rigid" else 1)
                for frequency in FREQUENCIES[::args.stride]:
                    at = {name: value, "frequency": frequency, "system": system}
                    # the sweep's own E at the point (a wing sweep holds the material)
                    modulus = ds["youngs_modulus"].sel(at).item() if system == "flexible" \
                        else None
                    params = base.replace(**{name: value, "frequency": frequency,
                                             "youngs_modulus": modulus})
                    grid = np.linspace(0, BEATS / frequency, BEATS * 100 + 1)
                    jobs.append((model, params, grid))
                    start = time.perf_counter()
                    run = simulate(model, params, grid)
                    energy = run.energy_per_wingbeat()
                    transient_times.append(time.perf_counter() - start)
                    orbit_energy = float(ds["energy_input"].sel(at))
                    differences.append(abs(energy / orbit_energy - 1))
    per_transient = float(np.mean(transient_times))

    print(f"Section 3.4 study: {n_orbits} steady states "
          f"(4 parameters × 3 values × 2 systems × {len(FREQUENCIES)} frequencies), "
          f"{failed} failed")
    print(f"{'route':54s}{'wall':>10s}{'per orbit':>12s}{'speed-up':>10s}")
    for route, label in routes.items():
        wall = results[route][0]
        print(f"{label:54s}{wall:9.2f} s{wall / n_orbits * 1e3:9.3f} ms"
              f"{per_transient / (wall / n_orbits):9.0f}×")
    print(f"{f'CVODES, {BEATS} wingbeats per point ({len(transient_times)} timed)':54s}"
          f"{per_transient * n_orbits:9.1f} s{per_transient * 1e3:9.3f} ms{1:9.0f}×")
    print(f"input energy, CVODES after {BEATS} beats vs orbit on the timed points: "
          f"median {np.median(differences):.1e}, max {np.max(differences):.1e} "
          f"(the transient's distance from steady state)")
    # a dozen of the timed points, both systems and the whole frequency range, timed again in
    # every CLI round; scaled by their share of the mean over all the timed points
    sample = np.linspace(0, len(jobs) - 1, 12).round().astype(int)
    cli_margin([jobs[i] for i in sample],
               per_transient / float(np.mean([transient_times[i] for i in sample])))


def cli_study(points: int, directory: Path) -> float:
    """Wall time (s) of one whole ``flapsim sweep`` process over ``points`` frequencies and
    three force amplitudes, both systems, to CSV."""
    command = [sys.executable, "-m", "flapsim.cli", "sweep", "--vary", f"frequency=15:35:{points}",
               "--vary", "force_amplitude=1,1.5,2", "--both", "--out",
               str(directory / f"b{points}.csv")]
    (directory / f"b{points}.csv").unlink(missing_ok=True)
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def cli_margin(jobs, scale: float = 1.0) -> None:
    """The command-line study's cost per orbit at the margin, against CVODES's per orbit.

    In each of :data:`CLI_REPEATS` rounds: the slope of wall time against orbits over
    :data:`CLI_SIZES`, and the mean time of the CVODES transients ``jobs`` (model, params,
    times) times ``scale`` (their mean over the study's, from the main measurement), run one
    after the other, so that the ratio compares the two at one machine speed (over minutes
    this machine's drifts by ±30 %, and a whole process varies by ±0.3 s, as much as 486
    orbits' difference from 126); then the medians."""
    orbits = np.array([6 * points for points in CLI_SIZES])
    rounds, slopes, ratios, transients = [], [], [], []
    with tempfile.TemporaryDirectory() as work:
        for _ in range(CLI_REPEATS):
            start = time.perf_counter()
            for model, params, grid in jobs:
                simulate(model, params, grid).energy_per_wingbeat()
            per_transient = scale * (time.perf_counter() - start) / len(jobs)
            times = [cli_study(points, Path(work)) for points in CLI_SIZES]
            slope = float(np.polyfit(orbits, times, 1)[0])
            rounds.append(times)
            slopes.append(slope)
            transients.append(per_transient)
            ratios.append(per_transient / slope)
    walls = np.median(rounds, axis=0)
    ratio = float(np.median(ratios))
    print("flapsim sweep (one study, CLI): "
          + ", ".join(f"{n} orbits {t:.2f} s" for n, t in zip(orbits, walls))
          + f" (medians of {CLI_REPEATS} rounds); at the margin "
          f"{np.median(slopes) * 1e3:.3f} ms "
          f"per orbit, {ratio:.0f}× CVODES's {np.median(transients) * 1e3:.1f} ms ({len(jobs)} "
          f"transients timed in each round; "
          f"rounds {min(ratios):.0f}–{max(ratios):.0f}×; target ≥ 100×: "
          f"{'met' if ratio >= 100 else 'missed'})")


if __name__ == "__main__":
    main()
