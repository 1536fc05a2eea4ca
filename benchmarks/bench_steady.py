"""Steady state by collocation against CVODES transients to steady state, in one process.

For each system (rigid, flexible; paper formulation, hawkmoth defaults) it times:
- the transient route: CVODES from rest over 50 wingbeats (the paper's ode45 procedure), at
  tolerances that match the orbit's accuracy on the input energy;
- a cold steady state (from rest, mesh alignment included);
- a warm steady state from the converged orbit (the same parameters);
- a warm steady state from a neighbouring frequency (Δf = 0.25 Hz, one step of the paper's
  15–35 Hz sweep with 81 points), as a sweep sees it.
It prints times, the ratios to the transient, and the input energies side by side.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

import flapsim
from flapsim.steady import steady_state
from flapsim.transient import simulate

warnings.simplefilter("ignore", FutureWarning)
BEATS = 50


def best_of(fn, repeats):
    """Best wall time (s) of ``repeats`` calls, and the last result."""
    best, result = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main():
    params = flapsim.hawkmoth()
    neighbour = params.replace(frequency=params.frequency - 0.25)
    print(f"{'':10s}{'route':38s}{'time':>12s}{'speed-up':>10s}{'E_in (mJ)':>16s}"
          f"{'rel. diff':>11s}")
    for n_modes, label in ((0, "rigid"), (1, "flexible")):
        model = flapsim.model(n_modes, "paper")
        time_grid = np.linspace(0, BEATS / params.frequency, BEATS * 100 + 1)
        t_transient, run = best_of(lambda: simulate(model, params, time_grid), 3)
        reference = run.energy_per_wingbeat()
        steady_state(model, params)  # builds the collocation functions once
        t_cold, cold = best_of(lambda: steady_state(model, params), 3)
        t_warm, warm = best_of(lambda: steady_state(model, params, warm=cold), 200)
        near = steady_state(model, neighbour)
        t_near, from_near = best_of(lambda: steady_state(model, params, warm=near), 50)
        rows = [(f"CVODES transient, {BEATS} wingbeats", t_transient, reference),
                ("steady state, cold (from rest)", t_cold, cold.metrics().energy_input),
                ("steady state, warm (same parameters)", t_warm, warm.metrics().energy_input),
                ("steady state, warm from f − 0.25 Hz", t_near,
                 from_near.metrics().energy_input)]
        for name, seconds, energy in rows:
            print(f"{label:10s}{name:38s}{seconds * 1e3:9.3f} ms{t_transient / seconds:9.0f}×"
                  f"{energy * 1e3:16.10f}{energy / reference - 1:11.1e}")
        t_metrics, _ = best_of(lambda: cold.metrics(), 10)
        print(f"{label:10s}{'metrics of one orbit':38s}{t_metrics * 1e3:9.3f} ms")


if __name__ == "__main__":
    main()
