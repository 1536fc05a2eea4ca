"""Periodic orbits discretised by orthogonal collocation.

One period, in normalised time ``τ = t / period ∈ [0, 1]``, is cut into ``intervals`` equal
intervals.  On each, the state is the polynomial of degree ``degree`` through its value at the
interval's start and at the Legendre or Radau points.  The residual (collocation equations,
continuity, and periodicity ``z(1) = z(0)``) is a CasADi function of the unknowns, the muscle
force at the collocation points, the period and the model parameters.  The steady-state solver
finds its root by Newton; an optimiser can take the same residual as its constraints with the
force among the decision variables.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .compiled import condense as _condense
from .compiled import solve as _solve_stack
from .model import Model

SCHEMES = ("legendre", "radau")
NEWTON_ABSTOL = 1e-11  # max |scaled residual| Newton stops at


@dataclass(frozen=True)
class Mesh:
    """The collocation mesh over one period.

    Parameters
    ----------
    intervals : int
        Equal intervals per period (>= 2).
    degree : int
        Polynomial degree on each interval (1 to 9).
    scheme : {"legendre", "radau"}
        Collocation points.
    offset : float
        Normalised time of the first mesh point, in [0, 1/intervals).  The steady-state solver
        moves it so that a mesh point falls where the thorax velocity changes sign: the drag's
        ``|θ̇|`` has a kink there, which costs a polynomial inside an interval its accuracy.
    """

    intervals: int = 40
    degree: int = 5
    scheme: str = "legendre"
    offset: float = 0.0

    def __post_init__(self):
        if not isinstance(self.intervals, int) or self.intervals < 2:
            raise ValueError(f"mesh intervals = {self.intervals!r} is out of range: "
                             "expected an integer >= 2")
        if not isinstance(self.degree, int) or not 1 <= self.degree <= 9:
            raise ValueError(f"mesh degree = {self.degree!r} is out of range: "
                             "expected an integer from 1 to 9")
        if not 0.0 <= self.offset < 1.0 / self.intervals:
            raise ValueError(f"mesh offset = {self.offset!r} is out of range: expected a "
                             f"value in [0, 1/intervals) = [0, {1 / self.intervals:g})")
        if self.scheme not in SCHEMES:
            raise ValueError(f"mesh scheme = {self.scheme!r} is unknown; "
                             f"expected one of {', '.join(SCHEMES)}")

    def refined(self, factor: int = 2) -> Mesh:
        """The same mesh with ``factor`` times as many intervals.

        Parameters
        ----------
        factor : int
            Multiplier of the number of intervals (>= 1); the offset is reduced modulo the
            new interval width.
        """
        return Mesh(self.intervals * factor, self.degree, self.scheme,
                    self.offset % (1 / (self.intervals * factor)))

    def aligned(self, tau: float) -> Mesh:
        """The same mesh shifted so that normalised time ``tau`` is a mesh point.

        Parameters
        ----------
        tau : float
            Normalised time (fraction of the period) that becomes a mesh point.
        """
        return Mesh(self.intervals, self.degree, self.scheme,
                    float(np.mod(tau, 1.0 / self.intervals)))

    @property
    def points(self) -> np.ndarray:
        """0 and the collocation points in [0, 1] of one interval, shape (degree + 1,)."""
        return _points(self.degree, self.scheme)

    @functools.cached_property
    def times(self) -> np.ndarray:
        """Normalised times of all points, shape (intervals, degree + 1)."""
        start = self.offset + np.arange(self.intervals)[:, None] / self.intervals
        return start + self.points[None, :] / self.intervals

    def locate(self, tau):
        """Where normalised times fall on the mesh: their interval and basis weights.

        Parameters
        ----------
        tau : float or array_like
            Normalised time since the first mesh point (fraction of the period; periodic).

        Returns
        -------
        index : ndarray of int, shape of ``tau``
            The interval of each time.
        basis : ndarray, shape of ``tau`` + (degree + 1,)
            Weights of the interval's points: the state is ``basis @ points[index]``.
        """
        tau = np.asarray(tau, dtype=float)
        local = np.mod(tau, 1.0) * self.intervals
        index = np.minimum(local.astype(int), self.intervals - 1)
        basis = self.basis((local - index).ravel()).reshape(*tau.shape, -1)
        return index, basis

    def basis(self, s) -> np.ndarray:
        """Lagrange basis on :attr:`points` evaluated at ``s``, shape (len(s), degree + 1).

        Parameters
        ----------
        s : float or array_like
            Positions within one interval, in [0, 1] (fraction of an interval).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        return np.vander(s, self.degree + 1) @ self.polynomials.T

    @property
    def derivative_matrix(self) -> np.ndarray:
        """``D[j, r] = dℓ_r/ds`` at point j (j = 1…d), on the unit interval."""
        return _derivative_matrix(self.degree, self.scheme)

    @property
    def polynomials(self) -> np.ndarray:
        """Power-series coefficients of the Lagrange basis, highest power first: row r is
        ``ℓ_r(s)``, so ``polynomials.T @ values`` is the interpolant's coefficients."""
        return _polynomials(self.degree, self.scheme)

    @property
    def end_weights(self) -> np.ndarray:
        """``ℓ_r(1)``: the state at the end of an interval from its points."""
        return _polynomials(self.degree, self.scheme).sum(axis=1)


@functools.lru_cache(maxsize=None)
def _points(degree: int, scheme: str) -> np.ndarray:
    return np.array([0.0, *ca.collocation_points(degree, scheme)])


@functools.lru_cache(maxsize=None)
def _polynomials(degree: int, scheme: str) -> np.ndarray:
    pts = _points(degree, scheme)
    rows = []
    for r in range(pts.size):
        coeffs = np.poly1d([1.0])
        for m in range(pts.size):
            if m != r:
                coeffs *= np.poly1d([1.0, -pts[m]]) / (pts[r] - pts[m])
        rows.append(coeffs.coeffs)
    return np.array(rows)


@functools.lru_cache(maxsize=None)
def _derivative_matrix(degree: int, scheme: str) -> np.ndarray:
    pts = _points(degree, scheme)
    rows = _polynomials(degree, scheme)
    return np.array([np.polyval(np.polyder(row), pts) for row in rows]).T[1:]


class PeriodicCollocation:
    """The collocation residual of a model's periodic orbit, and its Newton solver.

    Parameters
    ----------
    model : Model
        The equations of motion.
    mesh : Mesh
        The collocation mesh (its offset does not enter: it only moves the times at which the
        caller samples the muscle force).

    Notes
    -----
    Unknowns are scaled states, ordered interval by interval, point by point, state by state:
    ``w.reshape(intervals, degree + 1, n_states)``.  ``scale`` converts them to SI.  The
    residual is written once, for one interval (:attr:`interval`): the collocation equations
    at its ``degree`` points, then continuity into the next interval's first point.  The
    whole-orbit :attr:`residual` maps it over the intervals; :meth:`solve` evaluates it and its
    Jacobian interval by interval, compiled (:class:`flapsim.compiled.Batched`).
    """

    def __init__(self, model: Model, mesh: Mesh):
        self.model = model
        self.mesh = mesh
        k, d, nz = mesh.intervals, mesh.degree, model.n_states
        self.shape = (k, d + 1, nz)
        self.n_unknowns = k * (d + 1) * nz
        n_p = len(model.parameter_names)

        z = ca.SX.sym("z", (d + 1) * nz)  # one interval's points, point by point
        following = ca.SX.sym("following", nz)  # the next interval's first point
        force = ca.SX.sym("muscle_force", d)
        period = ca.SX.sym("period")
        scale = ca.SX.sym("scale", nz)
        p = ca.SX.sym("p", n_p)
        points = ca.reshape(z, nz, d + 1)
        physical = ca.diag(scale) @ points[:, 1:]
        rates = model.ode.map(d)(physical, force.T, ca.repmat(p, 1, d))
        rates = ca.diag(1 / scale) @ rates * (period / k)
        residual = ca.vertcat(ca.vec(points @ mesh.derivative_matrix.T - rates),
                              points @ mesh.end_weights - following)
        names = ["z", "following", "muscle_force", "period", "scale", "p"]
        self.interval = ca.Function("interval_residual",
                                    [z, following, force, period, scale, p], [residual],
                                    names, ["residual"])
        self._interval_jacobian = ca.Function(
            "interval_jacobian", [z, following, force, period, scale, p],
            [residual, ca.jacobian(residual, z), ca.jacobian(residual, force)])

        w = ca.SX.sym("w", self.n_unknowns)
        forces = ca.SX.sym("muscle_force", k * d)
        columns = ca.reshape(w, (d + 1) * nz, k)
        firsts = columns[:nz, [(i + 1) % k for i in range(k)]]
        residuals = self.interval.map(k)(columns, firsts, ca.reshape(forces, d, k), period,
                                         scale, p)
        self.residual = ca.Function("periodic_residual", [w, forces, period, scale, p],
                                    [ca.vec(residuals)],
                                    ["w", "muscle_force", "period", "scale", "p"],
                                    ["residual"])

    @functools.cached_property
    def jacobian(self):
        """``(residual, ∂residual/∂z)`` of one interval, batched and compiled."""
        from .compiled import Batched

        return Batched(self._interval_jacobian)

    def solve(self, start, force, period, scale, p, *, phase_times=None, phase_interval=None,
              abstol: float = NEWTON_ABSTOL, max_iter: int = 30) -> NewtonResult:
        """Newton's method on a batch of orbits, with the linear system condensed.

        Parameters
        ----------
        start : ndarray, shape (batch, intervals, degree + 1, n_states)
            Initial scaled states.
        force : ndarray, shape (batch, intervals, degree), or (batch,) with ``phase_times``
            Muscle force at the collocation points (N); with ``phase_times``, the force
            amplitudes F0 (N).
        period : ndarray, shape (batch,)
            Periods (s).
        scale : ndarray, shape (batch, n_states)
            Scale of each state (SI units of the state).
        p : ndarray, shape (batch, n_parameters)
            The model's parameter vectors (SI).
        phase_times : ndarray, shape (batch, intervals, degree), optional
            Make the forcing phase an unknown: the force at the collocation points is
            ``F0 sin(2π (phase_times + shift))``, with the normalised-time ``shift`` found
            together with the states so that the thorax velocity vanishes at the first point
            of interval ``phase_interval``.  This puts a mesh point on a stroke reversal,
            where the drag has a kink, in the same solve (see :class:`Mesh`).
        phase_interval : ndarray of int, shape (batch,), optional
            With ``phase_times``: the interval whose first point the reversal is pinned to,
            the one nearest the start's reversal (default 0).
        abstol : float
            Converged when ``max |residual| <= abstol`` (scaled, dimensionless).
        max_iter : int
            Newton iterations at most.

        Returns
        -------
        NewtonResult

        Notes
        -----
        Each interval's collocation unknowns are eliminated in terms of its first point; the
        continuity conditions then chain the first points through the intervals, and
        periodicity closes the chain with one ``n_states``-square solve per orbit (bordered
        by the phase condition when the phase is free; the chain's product is the discrete
        monodromy matrix, returned for stability).  An orbit stops iterating once it has
        converged; one that has not after ``max_iter`` iterations, or whose iterate stops
        being finite, is reported unconverged, with its best iterate and that residual.
        """
        k, d1, nz = self.shape
        w = np.array(start, dtype=float).reshape(-1, k, d1, nz)
        b = w.shape[0]
        free = phase_times is not None
        if free:
            amplitude = np.broadcast_to(np.asarray(force, dtype=float), (b,))[:, None, None]
            times = np.asarray(phase_times, dtype=float).reshape(b, k, d1 - 1)
        else:
            fixed = np.asarray(force, dtype=float).reshape(b, k, d1 - 1)
        period = np.broadcast_to(np.asarray(period, dtype=float), (b,))
        scale = np.broadcast_to(np.asarray(scale, dtype=float), (b, nz))
        p = np.asarray(p, dtype=float).reshape(b, -1)
        shift = np.zeros(b)
        residual = np.full(b, np.inf)
        iterations = np.zeros(b, dtype=int)
        converged = np.zeros(b, dtype=bool)
        monodromy = np.full((b, nz, nz), np.nan)
        chain = np.full((b, nz, nz), np.nan)  # the monodromy matrix of each last step
        best, best_w, best_shift = np.full(b, np.inf), w.copy(), shift.copy()
        velocity = self.model.n_coordinates  # the thorax velocity's index in the state
        pinned = np.zeros(b, dtype=int) if phase_interval is None else \
            np.asarray(phase_interval, dtype=int).reshape(b) % k
        active = np.arange(b)
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging iterate stops
            for iteration in range(max_iter + 1):
                if free:
                    angle = 2 * np.pi * (times[active] + shift[active, None, None])
                    force = amplitude[active] * np.sin(angle)
                else:
                    force = fixed[active]
                values, jacobian, by_force = self._evaluate(w[active], force, period[active],
                                                            scale[active], p[active])
                norm = np.max(np.abs(values.reshape(active.size, -1)), axis=1)
                if free:
                    phase = w[active, pinned[active], 0, velocity]
                    norm = np.maximum(norm, np.abs(phase))
                residual[active] = norm
                better = norm < best[active]  # an unconverged orbit returns its best iterate
                best[active[better]] = norm[better]
                best_w[active[better]] = w[active[better]]
                best_shift[active[better]] = shift[active[better]]
                done = norm <= abstol
                converged[active[done]] = True
                monodromy[active[done]] = chain[active[done]]
                keep = ~done & np.isfinite(norm) & (iteration < max_iter)
                if not keep.any():
                    break
                active = active[keep]  # only those still iterating take a step
                values, jacobian, by_force = values[keep], jacobian[keep], by_force[keep]
                if free:
                    rate = 2 * np.pi * amplitude[active] * np.cos(angle[keep])  # dF/dshift (N)
                    column = np.einsum("bkjr,bkj->bkr", by_force, rate)
                    step, d_shift, chain[active] = self._newton_step(
                        values, jacobian, column, phase[keep], pinned[active])
                    shift[active] += d_shift
                else:
                    step, _, chain[active] = self._newton_step(values, jacobian)
                w[active] += step
                iterations[active] += 1
        failed = ~converged
        w[failed], residual[failed], shift[failed] = best_w[failed], best[failed], \
            best_shift[failed]
        return NewtonResult(w, converged, residual, iterations, monodromy, shift)

    def _evaluate(self, w, force, period, scale, p):
        """Residuals (batch, intervals, rows) and their Jacobians in the interval's states
        and force samples, column by column: (batch, intervals, cols, rows) and (batch,
        intervals, degree, rows)."""
        b, k, d1, nz = w.shape
        rows = (d1 - 1) * nz + nz
        following = np.roll(w[:, :, 0, :], -1, axis=1)
        values, jacobian, by_force = self.jacobian(
            w.reshape(b * k, -1), following.reshape(b * k, -1), force.reshape(b * k, -1),
            period[:, None], scale, p)  # per-orbit rows serve all k intervals
        return (values.reshape(b, k, rows), jacobian.reshape(b, k, d1 * nz, rows),
                by_force.reshape(b, k, d1 - 1, rows))

    def _newton_step(self, values, jacobian, column=None, phase=None, pinned=None):
        """Solve ``J step = -residual`` for each orbit (``jacobian`` column by column, as
        :meth:`_evaluate` returns it).

        With ``column`` (∂residual/∂shift, (batch, intervals, rows)), ``phase`` (the thorax
        velocity at the first point of interval ``pinned``, (batch,)) the forcing shift is
        an unknown too, fixed by the phase condition.  Returns the step, the shift's step
        (or None) and the product of the interval transfer matrices round the orbit (the
        discrete monodromy matrix).
        """
        b, k, rows = values.shape
        nz = self.shape[2]
        free = column is not None
        # collocation unknowns in terms of the first point (and the shift):
        # δZ = g + G δz0 (+ h δshift); continuity: δz0[i+1] = M[i] δz0[i] + m[i] (+ n[i] δshift)
        known = values[:, :, None, :] if not free else np.stack([values, column], axis=2)
        g, big_g, transfer, offset = _condense(jacobian, known, nz)
        # compose the affine maps by a prefix scan (log2(intervals) batched products rather
        # than a Python loop), then close the cycle with periodicity: δz0[k] = δz0[0]
        span = 1
        while span < k:
            later = transfer[:, span:]
            offset = np.concatenate([offset[:, :span], later @ offset[:, :-span]
                                     + offset[:, span:]], axis=1)
            transfer = np.concatenate([transfer[:, :span], later @ transfer[:, :-span]], axis=1)
            span *= 2
        monodromy = transfer[:, -1]
        closing = np.eye(nz) - monodromy
        if free:
            # bordered: periodicity [I - Φ, -n_K] [δz0; δshift] = m_K, and the phase condition
            # on δz0[pinned] = P δz0 + m + n δshift (P, m, n composed up to that interval)
            velocity = self.model.n_coordinates
            rows_b = np.arange(b)
            before = pinned - 1  # -1: the first interval itself (identity, no offset)
            reach = np.where((before >= 0)[:, None, None], transfer[rows_b, before], np.eye(nz))
            reach_offset = np.where((before >= 0)[:, None, None], offset[rows_b, before], 0.0)
            system = np.zeros((b, nz + 1, nz + 1))
            system[:, :nz, :nz] = closing
            system[:, :nz, nz] = -offset[:, -1, :, 1]
            system[:, nz, :nz] = reach[:, velocity, :]
            system[:, nz, nz] = reach_offset[:, velocity, 1]
            rhs = np.concatenate([offset[:, -1, :, :1],
                                  (-phase - reach_offset[:, velocity, 0])[:, None, None]],
                                 axis=1)
            unknown = _solve_stack(system, rhs)[..., 0]
            first, d_shift = unknown[:, :nz], unknown[:, nz]
            constant = offset[..., 0] + offset[..., 1] * d_shift[:, None, None]
            local = g[..., 0] + g[..., 1] * d_shift[:, None, None]
        else:
            first = _solve_stack(closing, offset[:, -1, :, :1])[..., 0]
            d_shift = None
            constant, local = offset[..., 0], g[..., 0]
        starts = np.concatenate([first[:, None], np.einsum(
            "bkij,bj->bki", transfer[:, :-1], first) + constant[:, :-1]], axis=1)
        colloc = local + np.einsum("bkij,bkj->bki", big_g, starts)
        step = np.concatenate([starts[:, :, None, :],
                               colloc.reshape(b, k, -1, nz)], axis=2)
        return step, d_shift, monodromy


@dataclass(frozen=True)
class NewtonResult:
    """What :meth:`PeriodicCollocation.solve` found, per orbit of the batch.

    Attributes
    ----------
    w : ndarray, shape (batch, intervals, degree + 1, n_states)
        Final scaled states.
    converged : ndarray of bool, shape (batch,)
    residual : ndarray, shape (batch,)
        ``max |residual|`` at the final iterate (scaled, dimensionless).
    iterations : ndarray of int, shape (batch,)
    monodromy : ndarray, shape (batch, n_states, n_states)
        The discrete monodromy matrix of the linearisation at the last iterate before
        convergence, in scaled states (NaN if unconverged, or if the start had converged
        already): its eigenvalues approximate the Floquet multipliers.
    shift : ndarray, shape (batch,)
        The forcing shift found with a free phase (normalised time; 0 otherwise).
    """

    w: np.ndarray
    converged: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray
    monodromy: np.ndarray
    shift: np.ndarray
