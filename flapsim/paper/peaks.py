"""Curves of a parameter study against the flapping frequency, and their peaks.

A study sweep is an :class:`xarray.Dataset` with dimensions (parameter, ``"frequency"``,
``"system"``).  The helpers here read one curve out of it (:func:`curve`, :func:`ratio`),
find its peak (:func:`grid_peak`, :func:`peak`) and, where the peak sits at an end of the
frequency grid, follow it beyond by extending the sweep (:func:`locate_peaks`).  Values are
SI; frequencies in Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..options import SYSTEMS
from ..studies import Axis, sweep
from .studies import N_MODES

__all__ = ["EXTENSION_LIMITS", "MEASURED_VELOCITY", "PEAK_VARIABLES", "VELOCITY", "Peak",
           "above", "crossover", "curve", "frequency_of", "grid_peak", "locate_peaks",
           "parameter_of", "peak", "per_value", "ratio"]

#: Derived sweep variable: the thorax velocity amplitude (m/s).  The sweep's own
#: ``peak_thorax_velocity`` (:data:`MEASURED_VELOCITY`) where it has one, else the
#: first-harmonic estimate 2πf·X from the displacement amplitude X.
VELOCITY = "thorax_velocity_estimate"
#: The sweep's variable of the peak thorax velocity taken from the orbit itself.
MEASURED_VELOCITY = "peak_thorax_velocity"
#: Curves whose peak frequency the claims read, and :func:`locate_peaks` follows beyond the
#: grid's edges.
PEAK_VARIABLES = ("thorax_amplitude", "energy_input", "mean_rectified_aero_force", VELOCITY)
#: How far :func:`locate_peaks` extends a sweep beyond the grid's ends (Hz).
EXTENSION_LIMITS = (8.0, 50.0)


def parameter_of(ds) -> str:
    """The swept parameter of a study sweep: its dimension other than frequency and system.

    Parameters
    ----------
    ds : xarray.Dataset
        A study sweep.

    Returns
    -------
    str
    """
    return next(d for d in ds[next(iter(ds.data_vars))].dims if d not in ("frequency", "system"))


def frequency_of(ds) -> np.ndarray:
    """The sweep's flapping frequencies (Hz).

    Parameters
    ----------
    ds : xarray.Dataset
        A study sweep.

    Returns
    -------
    ndarray
    """
    return np.asarray(ds["frequency"].values, dtype=float)


def curve(ds, variable: str, index: int, system: str) -> np.ndarray:
    """One variable against frequency, at one parameter value and system.

    Parameters
    ----------
    ds : xarray.Dataset
        A study sweep.
    variable : str
        A data variable, or :data:`VELOCITY` (derived if the sweep lacks it).
    index : int
        Position of the parameter value.
    system : {"rigid", "flexible"}
        The system.

    Returns
    -------
    ndarray
        The curve (the variable's SI unit).
    """
    parameter = parameter_of(ds)
    if variable == VELOCITY and VELOCITY not in ds:
        if MEASURED_VELOCITY in ds:
            return curve(ds, MEASURED_VELOCITY, index, system)
        return 2 * np.pi * frequency_of(ds) * curve(ds, "thorax_amplitude", index, system)
    return np.asarray(ds[variable].isel({parameter: index}).sel(system=system).values, float)


def ratio(ds, variable: str, index: int) -> np.ndarray:
    """FWS over RWS of a variable against frequency, e.g. the energy ratio.

    Parameters
    ----------
    ds : xarray.Dataset
        A study sweep.
    variable : str
        A data variable.
    index : int
        Position of the parameter value.

    Returns
    -------
    ndarray
        The ratio (dimensionless).
    """
    return curve(ds, variable, index, "flexible") / curve(ds, variable, index, "rigid")


@dataclass(frozen=True)
class Peak:
    """The largest value of a curve against frequency.

    Attributes
    ----------
    frequency : float
        Where it is (Hz): refined by the parabola through the three points around the
        largest sample.
    value : float
        The largest value over the frequency grid (the curve's unit).
    edge : int
        -1 if the largest sample is the grid's first (the peak lies there or below), +1 if
        the last (there or above), 0 inside.
    beyond : bool
        The frequency was located outside the grid, by :func:`locate_peaks`.
    """

    frequency: float
    value: float
    edge: int = 0
    beyond: bool = False

    @property
    def interval(self) -> tuple[float, float]:
        """The frequencies the peak may be at (Hz)."""
        if self.edge < 0:
            return -math.inf, self.frequency
        if self.edge > 0:
            return self.frequency, math.inf
        return self.frequency, self.frequency

    def text(self) -> str:
        """The frequency for the report (Hz, two decimals), marked ``*`` at a grid edge and
        ``†`` when located beyond the grid."""
        mark = "*" if self.edge else ("†" if self.beyond else "")
        return f"{self.frequency:.2f}{mark}"


def grid_peak(frequency: np.ndarray, values: np.ndarray) -> Peak:
    """The peak of sampled values against frequency.

    Parameters
    ----------
    frequency : ndarray
        Increasing frequencies (Hz).
    values : ndarray
        The curve there (any unit); NaN where there is no orbit.

    Returns
    -------
    Peak
        At the largest finite sample, refined by a parabola through it and its neighbours;
        at a grid end (or next to a gap), that sample with :attr:`Peak.edge` set.
    """
    finite = np.isfinite(values)
    if not finite.any():
        return Peak(math.nan, math.nan, 0)
    i = int(np.nanargmax(values))
    if i == 0 or not finite[i - 1]:
        return Peak(float(frequency[i]), float(values[i]), -1)
    if i == values.size - 1 or not finite[i + 1]:
        return Peak(float(frequency[i]), float(values[i]), +1)
    a, b, c = np.polyfit(frequency[i - 1:i + 2], values[i - 1:i + 2], 2)
    if a >= 0:
        return Peak(float(frequency[i]), float(values[i]))
    return Peak(float(-b / (2 * a)), float(max(c - b * b / (4 * a), values[i])))


def peak(ds, variable: str, index: int, system: str) -> Peak:
    """The peak of ``variable`` against frequency over the sweep's grid.

    Where :func:`locate_peaks` has followed a peak beyond the grid's edge, its frequency is
    that one (the value stays the largest over the grid, as the figure shows it).

    Parameters
    ----------
    ds : xarray.Dataset
        A study sweep.
    variable : str
        A data variable or :data:`VELOCITY`.
    index : int
        Position of the parameter value.
    system : {"rigid", "flexible"}
        The system.

    Returns
    -------
    Peak
    """
    found = grid_peak(frequency_of(ds), curve(ds, variable, index, system))
    located = f"{variable}_peak_frequency"
    if found.edge and located in ds:
        at = {parameter_of(ds): index}
        frequency = float(ds[located].isel(at).sel(system=system))
        edge = int(ds[f"{variable}_peak_edge"].isel(at).sel(system=system))
        if math.isfinite(frequency):
            return Peak(frequency, found.value, edge, beyond=True)
    return found


def per_value(ds, function) -> dict[str, list]:
    """``function(index, system)`` for every parameter value, by system.

    Parameters
    ----------
    ds : xarray.Dataset
        A study sweep.
    function : callable
        ``function(index, system)``.

    Returns
    -------
    dict of str to list
        By system, one result per parameter value.
    """
    count = ds.sizes[parameter_of(ds)]
    return {s: [function(i, s) for i in range(count)] for s in SYSTEMS}


def above(a: Peak, b: Peak) -> bool | None:
    """Is peak ``a`` at a higher frequency than ``b``?

    Parameters
    ----------
    a, b : Peak
        Two peaks.

    Returns
    -------
    bool or None
        None when the grid's edges leave it open; False if either frequency is NaN.
    """
    (a_lo, a_hi), (b_lo, b_hi) = a.interval, b.interval
    if not all(math.isfinite(p.frequency) for p in (a, b)):
        return False
    if a_lo > b_hi:
        return True
    if a_hi <= b_lo:
        return False
    return None


def crossover(frequency: np.ndarray, values: np.ndarray) -> float:
    """The frequency above which a ratio stays below 1 (linear interpolation).

    Parameters
    ----------
    frequency : ndarray
        Increasing frequencies (Hz).
    values : ndarray
        The ratio there (dimensionless), e.g. the energy ratio FWS/RWS.

    Returns
    -------
    float
        Hz: the grid's first frequency if the ratio is below 1 throughout, NaN if it ends at
        or above 1.
    """
    at_or_above = np.nonzero(~(values < 1))[0]
    if at_or_above.size == 0:
        return float(frequency[0])
    j = int(at_or_above[-1])
    if j == values.size - 1:
        return math.nan
    r0, r1 = values[j], values[j + 1]
    return float(frequency[j] + (frequency[j + 1] - frequency[j]) * (r0 - 1) / (r0 - r1))


def _with_velocity(ds):
    """``ds`` with :data:`VELOCITY`: the measured peak velocity, or 2πf·X."""
    if MEASURED_VELOCITY in ds:
        velocity = ds[MEASURED_VELOCITY].copy()
    else:
        velocity = (2 * np.pi * ds["frequency"] * ds["thorax_amplitude"]).transpose(
            *ds["thorax_amplitude"].dims)
        velocity.attrs = {"units": "m/s", "description": "first-harmonic estimate 2πf·X of the "
                                                         "thorax velocity amplitude"}
    return ds.assign({VELOCITY: velocity})


def _extended_peak(f, values, extension, extra, direction) -> Peak:
    """The peak of a curve over the grid ``f`` joined with its extension beyond one end."""
    order = slice(None, None, -1) if direction < 0 else slice(None)
    beyond_f, beyond_y = extension[1:][order], extra[1:][order]
    if direction < 0:
        return grid_peak(np.concatenate([beyond_f, f]), np.concatenate([beyond_y, values]))
    return grid_peak(np.concatenate([f, beyond_f]), np.concatenate([values, beyond_y]))


def locate_peaks(ds, *, base, formulation: str = "paper",
                 limits: tuple[float, float] = EXTENSION_LIMITS, progress: bool | None = None,
                 workers: int | None = None):
    """Add the derived thorax velocity and follow the peaks at the grid's ends beyond it.

    Where the largest value of a curve of :data:`PEAK_VARIABLES` is at an end of the frequency
    grid (at 15 Hz: the peak lies there or below), the sweep is continued past that end in the
    grid's step, down to ``limits[0]`` or up to ``limits[1]``, and the peak located on the
    extended curve.  The claims then read the located frequency; the values (and the figures)
    stay those over the grid.

    Parameters
    ----------
    ds : xarray.Dataset
        A study sweep with dimensions (parameter, ``"frequency"``, ``"system"``).
    base : Parameters
        The sweep's base parameters (SI).
    formulation : {"paper", "exact"}
        Equations of motion of the extension.
    limits : (float, float)
        How far to extend down and up (Hz).
    progress : bool, optional
        Passed to :func:`flapsim.sweep`: a progress bar.
    workers : int, optional
        Passed to :func:`flapsim.sweep`: processes.

    Returns
    -------
    xarray.Dataset
        ``ds`` with :data:`VELOCITY` (m/s) and, per variable of :data:`PEAK_VARIABLES`,
        ``<variable>_peak_frequency`` (Hz; NaN where the grid's peak is inside the grid) and
        ``<variable>_peak_edge`` (-1/+1 where the extended curve still peaks at its end, else
        0), with dimensions (parameter, ``"system"``).
    """
    parameter = parameter_of(ds)
    f = frequency_of(ds)
    step = float(np.min(np.diff(f)))
    ds = _with_velocity(ds)
    systems = [str(s) for s in ds["system"].values]
    count = ds.sizes[parameter]
    located = {v: np.full((count, len(systems)), np.nan) for v in PEAK_VARIABLES}
    edges = {v: np.zeros((count, len(systems)), dtype=int) for v in PEAK_VARIABLES}
    for i, value in enumerate(np.asarray(ds[parameter].values, dtype=float)):
        for direction, limit in ((-1, limits[0]), (+1, limits[1])):
            end = f[0] if direction < 0 else f[-1]
            at_edge = {s: [v for v in PEAK_VARIABLES
                           if grid_peak(f, curve(ds, v, i, s)).edge == direction]
                       for s in systems}
            todo = [s for s in systems if at_edge[s]]
            steps = int(math.floor((limit - end) * direction / step + 1e-9))
            if not todo or steps < 1:
                continue
            # starts at the grid's end itself, so continuation begins from a known orbit
            extension = end + direction * step * np.arange(steps + 1)
            extra = sweep([Axis(parameter, (float(value),)), Axis("frequency", tuple(extension))],
                          base=base, systems=tuple(todo), n_modes=N_MODES, formulation=formulation,
                          progress=progress, workers=workers)
            for s in todo:
                for v in at_edge[s]:
                    found = _extended_peak(f, curve(ds, v, i, s), extension, curve(extra, v, 0, s),
                                           direction)
                    k = systems.index(s)
                    located[v][i, k], edges[v][i, k] = found.frequency, found.edge
    dims = (parameter, "system")
    return ds.assign({
        **{f"{v}_peak_frequency": (dims, located[v], {
            "units": "Hz", "description": f"frequency of the peak of {v}, located beyond the "
                                          f"grid (NaN: the grid's peak is inside it)"})
           for v in PEAK_VARIABLES},
        **{f"{v}_peak_edge": (dims, edges[v], {
            "description": "-1/+1: the extended curve still peaks at its lower/upper end"})
           for v in PEAK_VARIABLES}})
