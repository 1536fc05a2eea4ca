"""The periodic steady state, found directly by collocation and Newton."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from .collocation import NEWTON_ABSTOL, Mesh, PeriodicCollocation
from .forcing import SineForce
from .model import Model
from .parameters import Parameters

DEFAULT_MESH = Mesh()
TOLERANCE = 1e-9  # on the scaled residual: states in units of their typical size
ALIGNMENT = 1e-3  # intervals; a mesh point this close to the reversal costs E_in ~1e-9
# along a continuation, the secant through the last two orbits; quadratic (2) saves only 6 %
# of the Newton iterations of the Section 3.4 study and costs a third resampling
EXTRAPOLATION_ORDER = 1


class SteadyStateError(RuntimeError):
    """Newton did not find the periodic orbit.

    Parameters
    ----------
    message : str
        What failed and what to try, as shown to the user.
    residual : float
        The smallest largest-scaled-residual any attempt reached (dimensionless).

    Attributes
    ----------
    residual : float
        As given.
    """

    def __init__(self, message: str, residual: float):
        super().__init__(message)
        self.residual = residual


def collocation(model: Model, mesh: Mesh) -> PeriodicCollocation:
    """The (cached) collocation residual of ``model`` on ``mesh``.

    Parameters
    ----------
    model : Model
        Formulation and mode count.
    mesh : Mesh
        The mesh; its ``offset`` only moves the times at which the force is sampled, so
        meshes differing in it share one residual.

    Returns
    -------
    PeriodicCollocation
    """
    return _collocation(model, dataclasses.replace(mesh, offset=0.0))


@functools.lru_cache(maxsize=32)
def _collocation(model, mesh):
    return PeriodicCollocation(model, mesh)


def state_scale(model: Model, params: Parameters) -> np.ndarray:
    """Typical size of each state, to scale the unknowns.

    The thorax moves by about the static deflection F0/k; a wing mode by the modal coordinate
    that puts its tip as far out of plane as the rigid rotation moves it.

    Parameters
    ----------
    model : Model
        Gives the wingtip deflection per modal coordinate (kg^-½).
    params : Parameters
        Uses ``force_amplitude`` (N), ``thorax_stiffness`` (N/m), ``transmission_ratio``
        (m/rad), ``wing_length`` (m) and ``frequency`` (Hz).

    Returns
    -------
    ndarray, shape (n_states,)
        In the states' units: m, m kg^½, m/s, m kg^½/s.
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
        """States at times ``t``, from the collocation polynomials.

        Parameters
        ----------
        t : float or array_like
            Times (s); the orbit is periodic with :attr:`period`.

        Returns
        -------
        ndarray, shape (len(t), n_states)
            SI (m, m kg^½, m/s, m kg^½/s).
        """
        index, basis = self.mesh.locate(np.atleast_1d(np.asarray(t, dtype=float))
                                        / self.period - self.mesh.offset)
        return np.einsum("nr,nrs->ns", basis, self.points[index])

    @functools.cached_property
    def velocity_reversal(self) -> float:
        """Normalised time in [0, 1) at which the thorax velocity turns from positive to
        negative: the top of the stroke (see :func:`velocity_reversal`)."""
        return _velocity_reversal(self)

    @property
    def force(self) -> SineForce:
        """The muscle force ``F0 sin(2π f t)`` of :attr:`params` (N, with t in s)."""
        return SineForce.from_parameters(self.params)

    def metrics(self):
        """The metrics of this wingbeat (:class:`flapsim.metrics.Metrics`, SI)."""
        from .metrics import metrics

        return metrics(self)

    def waveforms(self, *, samples: int = 400):
        """Time series over one period (:class:`flapsim.metrics.Waveforms`, SI).

        Parameters
        ----------
        samples : int
            Uniform samples over one period, from t = 0.
        """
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
    if warm is not None:
        mesh, start = extrapolate([warm], params, mesh=mesh, align=align)
    else:
        start = np.zeros((mesh.intervals, mesh.degree + 1, model.n_states))
    residuals = []
    (orbit,) = solve_many(model, [params], [mesh], [start], tolerance=tolerance, align=align,
                          residuals=residuals)
    if orbit is not None:
        return orbit
    attempts = [("warm start" if warm is not None else "start from rest", residuals[0])]
    if fallback:
        orbit, residual = _continuation(model, params, mesh, tolerance, align)
        attempts.append(("continuation in force_amplitude", residual))
    if orbit is None and fallback:
        try:
            start = _transient_start(model, params, mesh)
        except RuntimeError as error:  # CVODES gave up: report it with the other attempts
            attempts.append((f"CVODES transient failed ({str(error).splitlines()[0]})",
                             np.inf))
        else:
            residuals = []
            (orbit,) = solve_many(model, [params], [mesh], [start], tolerance=tolerance,
                                  align=align, residuals=residuals)
            attempts.append(("start from a CVODES transient", residuals[0]))
    if orbit is None:
        residual = min((r for _, r in attempts if not math.isnan(r)), default=math.nan)
        tried = "; ".join(f"{name}: residual {r:.3g}" for name, r in attempts)
        raise SteadyStateError(
            f"no periodic orbit found for {model.formulation!r} with {model.n_modes} mode(s) at "
            f"frequency = {params.frequency} Hz, force_amplitude = {params.force_amplitude} N "
            f"({tried}; tolerance {tolerance:g}). Try a finer mesh (more intervals), a warm "
            f"start from a nearby orbit, or check the parameters", residual)
    return orbit


def solve_many(model: Model, params_list, meshes, starts, *, tolerance: float = TOLERANCE,
               align: bool = True, residuals: list | None = None) -> list[Orbit | None]:
    """Periodic orbits by Newton from given starts, all at once, without fallbacks.

    Parameters
    ----------
    model : Model
        Equations of motion.
    params_list : sequence of Parameters
        Parameters of each orbit (SI).
    meshes : sequence of Mesh
        Each orbit's mesh; all of one shape (intervals, degree, scheme), offsets free.
    starts : sequence of ndarray, shape (intervals, degree + 1, n_states)
        Initial states at the mesh points (SI).
    tolerance : float
        Largest accepted scaled residual (dimensionless).
    align : bool
        Re-solve each converged orbit on a mesh shifted onto its thorax velocity reversal
        until the mesh is within ``ALIGNMENT`` intervals of it (at most 3 times).
    residuals : list, optional
        If given, extended with each orbit's residual: that of the orbit returned, or the
        smallest any attempt reached (scaled, dimensionless).

    Returns
    -------
    list of Orbit or None
        None where Newton did not converge.
    """
    velocity = model.n_coordinates
    # a start that moves gets the mesh aligned in the same Newton solve (a free forcing
    # phase); from rest the phase is undefined, so align by re-solving afterwards
    free = [align and bool(np.any(np.asarray(z)[..., velocity] != 0)) for z in starts]
    orbits = [None] * len(params_list)
    best = np.full(len(params_list), np.inf)
    for phase in (True, False):
        # the fixed-phase pass also retries those the free-phase pass did not converge
        chosen = [i for i, f in enumerate(free) if orbits[i] is None and (f or not phase)]
        reached = []
        found = _newton_many(model, [params_list[i] for i in chosen],
                             [meshes[i] for i in chosen], [starts[i] for i in chosen],
                             tolerance, phase=phase, residuals=reached)
        for i, orbit, residual in zip(chosen, found, reached):
            orbits[i] = orbit
            best[i] = np.fmin(best[i], residual)
    settled = set()  # a failed re-solve keeps the converged, if less well aligned, orbit
    for _ in range(3 if align else 0):
        redo = []
        for i, orbit in enumerate(orbits):
            if orbit is None or i in settled:
                continue
            aligned = orbit.mesh.aligned(velocity_reversal(orbit))
            if _mesh_distance(aligned, orbit.mesh) >= ALIGNMENT:
                redo.append((i, aligned, resample(orbit, aligned)))
        if not redo:
            break
        again = _newton_many(model, [params_list[i] for i, _, _ in redo],
                             [m for _, m, _ in redo], [z for _, _, z in redo], tolerance)
        for (i, _, _), orbit in zip(redo, again):
            if orbit is None:
                settled.add(i)
            else:
                orbits[i] = orbit
    if residuals is not None:
        residuals.extend(float(o.residual) if o is not None else float(r)
                         for o, r in zip(orbits, best))
    return orbits


def _newton_many(model, params_list, meshes, starts, tolerance, amplitude_factor=1.0,
                 residuals=None, phase=False):
    """One batched Newton solve; Orbit or None per entry (``residuals``, if a list, gets
    each final residual).  With ``phase`` the forcing phase is free and each orbit's mesh
    is shifted onto its thorax velocity reversal (see PeriodicCollocation.solve)."""
    if not params_list:
        return []
    problem = collocation(model, meshes[0])
    if any(not _same_grid(m, meshes[0]) for m in meshes):
        raise ValueError("orbits solved together need meshes of one shape")
    scale = np.stack([state_scale(model, p) for p in params_list])
    amplitude = np.array([amplitude_factor * p.force_amplitude for p in params_list])
    times = np.stack([m.times[:, 1:] for m in meshes])
    period = np.array([1 / p.frequency for p in params_list])
    vectors = np.stack([model.parameter_vector(p) for p in params_list])
    start = np.stack(starts) / scale[:, None, None, :]
    abstol = min(NEWTON_ABSTOL, tolerance)  # a stricter tolerance needs Newton to go on
    if phase:
        pinned = [_reversal_interval(z[:, 0, model.n_coordinates]) for z in starts]
        result = problem.solve(start, amplitude, period, scale, vectors, phase_times=times,
                               phase_interval=pinned, abstol=abstol)
    else:
        force = amplitude[:, None, None] * np.sin(2 * np.pi * times)
        result = problem.solve(start, force, period, scale, vectors, abstol=abstol)
    if residuals is not None:
        residuals.extend(float(r) for r in result.residual)
    orbits = []
    for i, (params, mesh) in enumerate(zip(params_list, meshes)):
        if not (np.isfinite(result.residual[i]) and result.residual[i] <= tolerance):
            orbits.append(None)
            continue
        points = result.w[i] * scale[i]
        reversal = None
        if phase:
            reversal = mesh.offset + result.shift[i] + pinned[i] / mesh.intervals
            mesh, points = _shifted(mesh, points, result.shift[i])
        orbit = Orbit(model, params, mesh, period[i], points, float(result.residual[i]),
                      int(result.iterations[i]))
        if reversal is not None:  # the solve put the reversal on that mesh point
            orbit.__dict__["velocity_reversal"] = float(reversal % 1.0)
        orbits.append(orbit)
    return orbits


def _reversal_interval(velocity: np.ndarray) -> int:
    """The interval whose first point is nearest the top of the stroke, from the thorax
    velocity at the intervals' first points: where it turns from positive to negative."""
    before, after = np.roll(velocity, 1), np.roll(velocity, -1)
    candidates = np.nonzero((before > 0) & (after < 0))[0]
    if candidates.size == 0:
        return int(np.argmin(np.abs(velocity)))
    return int(candidates[np.argmin(np.abs(velocity[candidates]))])


def _shifted(mesh: Mesh, points: np.ndarray, shift: float) -> tuple[Mesh, np.ndarray]:
    """The mesh ``shift`` (normalised time) later, its offset back in [0, 1/intervals),
    with the intervals renumbered to match."""
    k = mesh.intervals
    start = mesh.offset + shift
    whole = int(np.floor(start * k))
    offset = start - whole / k
    if not 0.0 <= offset < 1.0 / k:  # rounding at the edge
        offset = min(max(offset, 0.0), np.nextafter(1.0 / k, 0.0))
    return dataclasses.replace(mesh, offset=float(offset)), np.roll(points, whole, axis=0)


def extrapolate(history, params: Parameters, *, mesh: Mesh = DEFAULT_MESH,
                align: bool = True) -> tuple[Mesh, np.ndarray]:
    """A Newton start for the orbit at ``params`` from orbits found before it.

    Parameters
    ----------
    history : sequence of Orbit
        Earlier orbits of a continuation in frequency, oldest first (at least one).  The
        start is the polynomial in frequency through the last ones (at most
        :data:`EXTRAPOLATION_ORDER` + 1, at distinct frequencies), states and stroke
        reversal alike: with one orbit, that orbit.
    params : Parameters
        Where the next orbit is sought (SI).
    mesh : Mesh
        The mesh shape to use (its offset is replaced when ``align``).
    align : bool
        Put a mesh point on the (extrapolated) thorax velocity reversal.

    Returns
    -------
    mesh : Mesh
    start : ndarray, shape (intervals, degree + 1, n_states)
        States at the mesh points (SI).
    """
    # Lagrange extrapolation in frequency through the last orbits (distinct frequencies):
    # the weights sum to one, so one orbit means "start from it"
    used = []
    for orbit in reversed(history):
        if len(used) == EXTRAPOLATION_ORDER + 1:
            break
        if all(orbit.params.frequency != o.params.frequency for o in used):
            used.append(orbit)
    last = used[0]
    f = [o.params.frequency for o in used]
    weights = [math.prod((params.frequency - f[j]) / (f[i] - f[j])
                         for j in range(len(f)) if j != i) for i in range(len(f))]
    if align:
        origin = velocity_reversal(last)
        drifts = [velocity_reversal(o) - origin for o in used]
        # each reversal the shortest way round the period from the last one
        reversal = origin + sum(w * (d - round(d)) for w, d in zip(weights, drifts))
        target = mesh.aligned(reversal)
        if len(used) == 1 and _same_grid(target, last.mesh) and \
                _mesh_distance(target, last.mesh) < ALIGNMENT:
            target = last.mesh  # already aligned: keep its force samples, Newton starts solved
        mesh = target
    start = sum(w * resample(o, mesh) for w, o in zip(weights, used))
    return mesh, start


def _same_grid(a: Mesh, b: Mesh) -> bool:
    return (a.intervals, a.degree, a.scheme) == (b.intervals, b.degree, b.scheme)


def _mesh_distance(a: Mesh, b: Mesh) -> float:
    """How far apart two meshes' points are, in intervals (periodic)."""
    shift = (a.offset - b.offset) * a.intervals
    return abs(shift - round(shift))


def velocity_reversal(orbit: Orbit) -> float:
    """Normalised time in [0, 1) at which the thorax velocity turns from positive to
    negative (the top of the stroke).

    Parameters
    ----------
    orbit : Orbit
        A steady state.

    Returns
    -------
    float
        Fraction of the period: by Newton on the collocation polynomials, or the mesh point
        a free-phase solve pinned the reversal to (cached on the orbit).
    """
    return orbit.velocity_reversal


def _velocity_reversal(orbit: Orbit) -> float:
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


def _continuation(model, params, mesh, tolerance, align,
                  steps=(0.05, 0.2, 0.4, 0.6, 0.8, 1.0)):
    """From rest, raising the force amplitude in steps; (orbit or None, residual)."""
    start = np.zeros((mesh.intervals, mesh.degree + 1, model.n_states))
    residuals = []
    for s in steps[:-1]:
        residuals.clear()
        (orbit,) = _newton_many(model, [params], [mesh], [start], np.inf, s, residuals)
        if orbit is None:  # not even finite
            return None, residuals[0]
        start = orbit.points
    residuals.clear()
    (orbit,) = solve_many(model, [params], [mesh], [start], tolerance=tolerance, align=align,
                          residuals=residuals)
    return orbit, residuals[0]


def _transient_start(model, params, mesh, periods=30):
    from .transient import simulate

    period = 1 / params.frequency
    t = (periods + mesh.times.ravel()) * period
    run = simulate(model, params, np.concatenate([[0.0], t]), rtol=1e-8, atol=1e-12)
    return run.states[1:].reshape(mesh.intervals, mesh.degree + 1, model.n_states)


def resample(orbit: Orbit, mesh: Mesh) -> np.ndarray:
    """``orbit``'s states on ``mesh``'s points, in normalised time.

    Parameters
    ----------
    orbit : Orbit
        The steady state to interpolate (its collocation polynomials).
    mesh : Mesh
        The target mesh.

    Returns
    -------
    ndarray, shape (intervals, degree + 1, n_states)
        SI.
    """
    if orbit.mesh == mesh:
        return orbit.points
    tau = mesh.times.ravel()
    return orbit.evaluate(tau * orbit.period).reshape(mesh.intervals, mesh.degree + 1, -1)
