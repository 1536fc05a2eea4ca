"""The periodic steady state, found directly by collocation and Newton."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from .collocation import Mesh, PeriodicCollocation
from .forcing import SineForce
from .model import Model
from .parameters import Parameters

DEFAULT_MESH = Mesh()
TOLERANCE = 1e-9  # on the scaled residual: states in units of their typical size
ALIGNMENT = 1e-3  # intervals; a mesh point this close to the reversal costs E_in ~1e-9


class SteadyStateError(RuntimeError):
    """Newton did not find the periodic orbit.

    Attributes
    ----------
    residual : float
        The largest scaled residual reached (dimensionless).
    """

    def __init__(self, message: str, residual: float):
        super().__init__(message)
        self.residual = residual


def collocation(model: Model, mesh: Mesh) -> PeriodicCollocation:
    """The (cached) collocation residual of ``model`` on ``mesh``; the offset only moves the
    times at which the force is sampled, so meshes differing in it share one residual."""
    return _collocation(model, dataclasses.replace(mesh, offset=0.0))


@functools.lru_cache(maxsize=32)
def _collocation(model, mesh):
    return PeriodicCollocation(model, mesh)


def state_scale(model: Model, params: Parameters) -> np.ndarray:
    """Typical size of each state, to scale the unknowns (SI units of the states).

    The thorax moves by about the static deflection F0/k; a wing mode by the modal coordinate
    that puts its tip as far out of plane as the rigid rotation moves it.
    """
    x = params.force_amplitude / params.thorax_stiffness
    tip = np.abs(model.tip_deflection(params))
    q = x / params.transmission_ratio * params.wing_length / np.maximum(tip, 1e-300)
    positions = np.concatenate([[x], q])
    return np.concatenate([positions, positions * 2 * np.pi * params.frequency])


@dataclass(frozen=True)
class Orbit:
    """A periodic steady state on a collocation mesh.

    Attributes
    ----------
    model : Model
    params : Parameters
    mesh : Mesh
    period : float
        1/f (s).
    points : ndarray, shape (intervals, degree + 1, n_states)
        States at the mesh points in SI (m, m kg^½, m/s, m kg^½/s).
    residual : float
        Largest scaled collocation residual at convergence (dimensionless).
    iterations : int
        Newton iterations the solve took (-1 when unknown).
    """

    model: Model
    params: Parameters
    mesh: Mesh
    period: float
    points: np.ndarray
    residual: float
    iterations: int = -1

    def evaluate(self, t) -> np.ndarray:
        """States at times ``t`` (s), from the collocation polynomials; periodic in ``t``."""
        tau = np.mod(np.atleast_1d(np.asarray(t, dtype=float)) / self.period
                     - self.mesh.offset, 1.0)
        k = self.mesh.intervals
        index = np.minimum((tau * k).astype(int), k - 1)
        local = tau * k - index
        basis = self.mesh.basis(local)
        return np.einsum("nr,nrs->ns", basis, self.points[index])

    @property
    def force(self) -> SineForce:
        return SineForce.from_parameters(self.params)

    def metrics(self):
        """The metrics of this wingbeat (:class:`flapsim.metrics.Metrics`, SI)."""
        from .metrics import metrics

        return metrics(self)

    def waveforms(self, *, samples: int = 400):
        """Time series over one period (:class:`flapsim.metrics.Waveforms`, SI)."""
        from .metrics import waveforms

        return waveforms(self, samples=samples)


def steady_state(model: Model, params: Parameters, *, mesh: Mesh = DEFAULT_MESH,
                 warm: Orbit | None = None, tolerance: float = TOLERANCE,
                 fallback: bool = True, align: bool = True) -> Orbit:
    """The periodic steady state of ``model`` forced by ``F0 sin(2π f t)``.

    Parameters
    ----------
    model : Model
        Equations of motion (see :func:`flapsim.model`).
    params : Parameters
        Parameters, SI.
    mesh : Mesh
        Collocation mesh over one period.
    warm : Orbit, optional
        A previous orbit to start Newton from (any mesh, any frequency: it is resampled in
        normalised time).  Default: start from rest.
    tolerance : float
        Largest accepted scaled residual (dimensionless).
    fallback : bool
        If Newton fails, retry by continuation in the force amplitude from a small value,
        then from a CVODES transient.
    align : bool
        Shift the mesh (``mesh.offset``) so that mesh points fall where the thorax velocity
        changes sign, and solve again: the drag is not smooth there.

    Returns
    -------
    Orbit

    Raises
    ------
    SteadyStateError
        If no attempt converges; it carries the residual.
    """
    if align and warm is not None:
        mesh = mesh.aligned(velocity_reversal(warm))
        if _same_grid(mesh, warm.mesh) and _mesh_distance(mesh, warm.mesh) < ALIGNMENT:
            mesh = warm.mesh  # already aligned: keep its force samples, Newton starts solved
    problem = collocation(model, mesh)
    p = model.parameter_vector(params)
    scale = state_scale(model, params)
    force = SineForce.from_parameters(params)
    times = mesh.times[:, 1:]

    def solve(start, amplitude):
        values = amplitude * np.sin(2 * np.pi * times)
        result = problem.solve(start[None], values[None], force.period, scale[None], p[None])
        return result.w[0], float(result.residual[0]), int(result.iterations[0])

    if warm is not None:
        start = resample(warm, mesh) / scale
    else:
        start = np.zeros(problem.shape)
    w, residual, iterations = solve(start, force.amplitude)
    attempts = [("warm start" if warm is not None else "start from rest", residual)]
    if not residual <= tolerance and fallback:
        w, residual, iterations = _continuation(solve, problem, force.amplitude)
        attempts.append(("continuation in force_amplitude", residual))
    if not residual <= tolerance and fallback:
        try:
            start = _transient_start(model, params, mesh) / scale
        except RuntimeError as error:  # CVODES gave up: report it with the other attempts
            attempts.append((f"CVODES transient failed ({str(error).splitlines()[0]})",
                             np.inf))
        else:
            w, residual, iterations = solve(start, force.amplitude)
            attempts.append(("start from a CVODES transient", residual))
    if not residual <= tolerance:
        tried = "; ".join(f"{name}: residual {r:.3g}" for name, r in attempts)
        raise SteadyStateError(
            f"no periodic orbit found for {model.formulation!r} with {model.n_modes} mode(s) at "
            f"frequency = {params.frequency} Hz, force_amplitude = {params.force_amplitude} N "
            f"({tried}; tolerance {tolerance:g}). Try a finer mesh (more intervals), a warm "
            f"start from a nearby orbit, or check the parameters", residual)
    points = w.reshape(problem.shape) * scale
    orbit = Orbit(model, params, mesh, force.period, points, residual, int(iterations))
    for _ in range(3 if align else 0):
        aligned = mesh.aligned(velocity_reversal(orbit))
        if _mesh_distance(aligned, mesh) < ALIGNMENT:
            break
        mesh = aligned
        orbit = steady_state(model, params, mesh=mesh, warm=orbit, tolerance=tolerance,
                             fallback=False, align=False)
    return orbit


def _same_grid(a: Mesh, b: Mesh) -> bool:
    return (a.intervals, a.degree, a.scheme) == (b.intervals, b.degree, b.scheme)


def _mesh_distance(a: Mesh, b: Mesh) -> float:
    """How far apart two meshes' points are, in intervals (periodic)."""
    shift = (a.offset - b.offset) * a.intervals
    return abs(shift - round(shift))


def velocity_reversal(orbit: Orbit) -> float:
    """Normalised time in [0, 1) at which the thorax velocity turns from positive to
    negative (the top of the stroke), by bisection on the collocation polynomials."""
    mesh = orbit.mesh
    velocity = orbit.points[:, :, orbit.model.n_coordinates]  # (intervals, degree + 1)
    following = np.roll(velocity[:, 0], -1)
    # the interval where the velocity goes from positive to non-positive
    ends = np.concatenate([velocity, following[:, None]], axis=1)
    turning = np.nonzero(np.any((ends[:, :-1] > 0) & (ends[:, 1:] <= 0), axis=1))[0]
    if turning.size == 0:
        return mesh.offset
    i = int(turning[0])
    coeffs = mesh.polynomials.T @ velocity[i]
    slope = np.polyder(coeffs)
    # Newton on the interval's polynomial, from the linear interpolation between the samples
    s_points = np.append(mesh.points, 1.0)
    j = int(np.nonzero((ends[i, :-1] > 0) & (ends[i, 1:] <= 0))[0][0])
    lo, hi = s_points[j], s_points[j + 1]
    s = lo + (hi - lo) * ends[i, j] / (ends[i, j] - ends[i, j + 1])
    for _ in range(8):
        step = np.polyval(coeffs, s) / np.polyval(slope, s)
        s = min(max(s - step, lo), hi)
        if abs(step) < 1e-14:
            break
    return float((mesh.times[i, 0] + s / mesh.intervals) % 1.0)


def _continuation(solve, problem, amplitude, steps=(0.05, 0.2, 0.4, 0.6, 0.8, 1.0)):
    w = np.zeros(problem.shape)
    for s in steps:
        w, residual, iterations = solve(w, s * amplitude)
    return w, residual, iterations


def _transient_start(model, params, mesh, periods=30):
    from .transient import simulate

    period = 1 / params.frequency
    t = (periods + mesh.times.ravel()) * period
    run = simulate(model, params, np.concatenate([[0.0], t]), rtol=1e-8, atol=1e-12)
    return run.states[1:].reshape(mesh.intervals, mesh.degree + 1, model.n_states)


def resample(orbit: Orbit, mesh: Mesh) -> np.ndarray:
    """``orbit``'s states on ``mesh``'s points in normalised time, shape (K, d+1, n_states)."""
    if orbit.mesh == mesh:
        return orbit.points
    tau = mesh.times.ravel()
    return orbit.evaluate(tau * orbit.period).reshape(mesh.intervals, mesh.degree + 1, -1)
