"""Newton's method on a batch of collocated periodic orbits, condensed, optionally bordered.

Each interval's collocation unknowns are eliminated in terms of its first point
(:func:`flapsim.linear.condense`); the continuity conditions then chain the first points
through the intervals by a prefix scan, and periodicity closes the chain with one
``n_states``-square solve per orbit.  The chain's product is the discrete monodromy matrix.

A :class:`Border` adds ``m`` unknowns ``λ`` and ``m`` equations to every orbit: the forcing
phase with a phase condition (:class:`PhaseCondition`), or a continuation parameter with a
pseudo-arclength condition.  The residual's inputs (force, interval lengths, parameters) may
depend on ``λ``; the border supplies their derivatives.  The system then closes with an
``(n_states + m)``-square solve.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ..linear import bordered_step
from .transcription import Transcription

__all__ = ["ABSTOL", "Border", "Derivatives", "Inputs", "MovingMesh", "NewtonResult",
           "PhaseCondition", "Status", "bordered_solve", "newton_solve"]

#: The largest scaled residual (dimensionless) at which Newton stops, by default.
ABSTOL = 1e-11


class Status(enum.IntEnum):
    """How the solve of one orbit ended."""

    CONVERGED = 0
    MAX_ITERATIONS = 1  # still above the tolerance after the last iteration
    DIVERGED = 2  # the iterate or its residual stopped being finite
    REJECTED = 3  # converged, but failed the acceptance test (flapsim.steady)


@dataclass(frozen=True)
class Inputs:
    """The residual's inputs besides the unknowns, for a batch of ``b`` orbits.

    Attributes
    ----------
    force : ndarray, shape (b, intervals, degree), or None
        Muscle force at the collocation points (N); None when a border supplies it.
    durations : ndarray, shape (b, intervals)
        Interval lengths (s).
    scale : ndarray, shape (b, n_states)
        State scales (SI units of the states).
    p : ndarray, shape (b, n_parameters)
        The model's parameter vectors (SI).
    """

    force: np.ndarray
    durations: np.ndarray
    scale: np.ndarray
    p: np.ndarray

    def take(self, rows) -> Inputs:
        """The inputs of orbits ``rows`` (an index array) only (a missing force stays
        missing: a border supplies it).

        Parameters
        ----------
        rows : ndarray of int
            Orbits of the batch.
        """
        force = None if self.force is None else self.force[rows]
        return Inputs(force, self.durations[rows], self.scale[rows], self.p[rows])


@dataclass(frozen=True)
class Derivatives:
    """How the residual's inputs move with the border's unknowns λ (m of them).

    Attributes
    ----------
    force : ndarray, shape (b, intervals, degree, m), optional
        ∂force/∂λ (N per unit of λ).
    durations : ndarray, shape (b, intervals, m), optional
        ∂durations/∂λ (s per unit of λ).
    p : ndarray, shape (b, n_parameters, m), optional
        ∂p/∂λ.
    """

    force: np.ndarray | None = None
    durations: np.ndarray | None = None
    p: np.ndarray | None = None


class Border:
    """Extra unknowns ``λ`` (``size`` per orbit) and as many extra equations ``g(w, λ) = 0``.

    Subclasses implement :meth:`inputs` and :meth:`equations`; ``start`` holds the initial
    λ, shape (b, size).
    """

    size: int = 0
    start: np.ndarray

    def inputs(self, base: Inputs, lam: np.ndarray, rows: np.ndarray) -> tuple[Inputs,
                                                                              Derivatives]:
        """The residual's inputs of orbits ``rows`` at ``lam``, and their derivatives in λ.

        Parameters
        ----------
        base : Inputs
            The inputs of those orbits that λ does not change.
        lam : ndarray, shape (len(rows), size)
            The border's unknowns.
        rows : ndarray of int
            Which orbits of the batch.

        Returns
        -------
        Inputs, Derivatives
        """
        raise NotImplementedError

    def equations(self, w: np.ndarray, lam: np.ndarray, rows: np.ndarray):
        """The extra equations of orbits ``rows``.

        Parameters
        ----------
        w : ndarray, shape (len(rows), intervals, degree + 1, n_states)
            Their scaled states.
        lam : ndarray, shape (len(rows), size)
            The border's unknowns.
        rows : ndarray of int
            Which orbits of the batch.

        Returns
        -------
        g : ndarray, shape (len(rows), size)
            The equations' values (dimensionless).
        g_first : ndarray, shape (len(rows), size, intervals, n_states)
            Their gradient in the scaled states of the intervals' first points.
        g_inner : ndarray, shape (len(rows), size, intervals, degree · n_states), or None
            Their gradient in the collocation points' scaled states (point by point, state
            by state); None when they do not depend on them.
        g_lam : ndarray, shape (len(rows), size, size)
            Their gradient in λ.
        """
        raise NotImplementedError


class PhaseCondition(Border):
    """The forcing phase as an unknown: the force is ``F(τ + shift)``, with the
    normalised-time ``shift`` found so that the thorax velocity vanishes at the first point
    of interval ``pinned``.

    This puts a mesh point on a stroke reversal, where the drag's ``|θ̇|`` has a kink.

    Parameters
    ----------
    force : callable
        ``force(shift, rows) -> (F, dF/dshift)``: the muscle force of orbits ``rows`` at
        their collocation points with the forcing shifted by ``shift`` (shape (len(rows),)),
        and its derivative, each (len(rows), intervals, degree), in N and N per period.
    pinned : ndarray of int, shape (b,)
        The interval whose first point the reversal is pinned to.
    velocity : int
        Index of the thorax velocity in the state.
    """

    size = 1

    def __init__(self, force, pinned, velocity: int):
        self.force = force
        self.pinned = np.asarray(pinned, dtype=int)
        self.velocity = velocity
        self.start = np.zeros((self.pinned.size, 1))

    def inputs(self, base, lam, rows):
        values, rates = self.force(lam[:, 0], rows)
        return (Inputs(values, base.durations, base.scale, base.p),
                Derivatives(force=rates[..., None]))

    def equations(self, w, lam, rows):
        pinned = self.pinned[rows]
        b = rows.size
        g = w[np.arange(b), pinned, 0, self.velocity][:, None]
        g_first = np.zeros((b, 1, w.shape[1], w.shape[3]))
        g_first[np.arange(b), 0, pinned, self.velocity] = 1.0
        return g, g_first, None, np.zeros((b, 1, 1))


class MovingMesh(Border):
    """The mesh's segment boundaries as unknowns, each pinned where the thorax velocity
    vanishes: a mesh point moves with every velocity reversal, in one Newton solve.

    Segment ``a`` runs from boundary ``λ_a`` to ``λ_{a+1}`` (normalised times; the last one
    to ``λ_0 + 1``) and holds ``counts[a]`` equal intervals; the force is sampled where its
    collocation points fall, and the intervals' lengths follow.  With one segment it is a
    free forcing phase (:class:`PhaseCondition`).

    Parameters
    ----------
    force : callable
        ``force(tau, rows) -> (F, dF/dτ)``: the muscle force of orbits ``rows`` at
        normalised times ``tau`` (shape (len(rows), intervals, degree)), and its
        derivative, in N and N per period.
    counts : sequence of int
        Intervals per segment (the same for every orbit of the batch), summing to the
        transcription's intervals.
    start : ndarray, shape (b, m)
        The boundaries' initial normalised times, increasing, spanning less than a period.
    period : ndarray, shape (b,)
        Each orbit's period (s).
    points : ndarray, shape (degree,)
        The collocation points in [0, 1] of one interval.
    velocity : int
        Index of the thorax velocity in the state.
    """

    def __init__(self, force, counts, start, period, points, velocity: int):
        self.force = force
        self.counts = tuple(int(c) for c in counts)
        self.size = len(self.counts)
        self.start = np.asarray(start, dtype=float).reshape(-1, self.size)
        self.period = np.asarray(period, dtype=float)
        self.velocity = velocity
        m = self.size
        segment = np.repeat(np.arange(m), self.counts)  # each interval's segment
        self.first = np.concatenate([[0], np.cumsum(self.counts)[:-1]])  # its first interval
        local = np.arange(segment.size) - self.first[segment]
        n = np.asarray(self.counts, dtype=float)[segment]
        fraction = (local[:, None] + np.asarray(points)[None, :]) / n[:, None]  # (k, d)
        nxt = (segment + 1) % m
        # ∂τ_ij/∂λ and ∂(width_i)/∂λ: constant, from the structure alone
        self.d_tau = np.zeros(fraction.shape + (m,))
        self.d_width = np.zeros((segment.size, m))
        rows = np.arange(segment.size)
        np.add.at(self.d_tau, (rows, slice(None), segment), 1 - fraction)
        np.add.at(self.d_tau, (rows, slice(None), nxt), fraction)
        np.add.at(self.d_width, (rows, segment), -1 / n)
        np.add.at(self.d_width, (rows, nxt), 1 / n)
        self.segment, self.fraction, self.n = segment, fraction, n

    def layout(self, lam):
        """Where the mesh puts its points for segment boundaries ``lam``.

        Parameters
        ----------
        lam : ndarray, shape (b, m)
            The boundaries (normalised times).

        Returns
        -------
        tau : ndarray, shape (b, intervals, degree)
            Normalised times of the collocation points.
        widths : ndarray, shape (b, intervals)
            The intervals' normalised widths.
        """
        ends = np.concatenate([lam, lam[:, :1] + 1.0], axis=1)
        lengths = np.diff(ends, axis=1)  # (b, m)
        tau = ends[:, self.segment, None] + self.fraction[None] * lengths[:, self.segment, None]
        return tau, lengths[:, self.segment] / self.n[None]

    def admissible(self, lam) -> np.ndarray:
        """Whether each orbit's boundaries still bound segments of positive length.

        Parameters
        ----------
        lam : ndarray, shape (b, m)
            The boundaries (normalised times).
        """
        ends = np.concatenate([lam, lam[:, :1] + 1.0], axis=1)
        return np.all(np.diff(ends, axis=1) > 0, axis=1)

    def inputs(self, base, lam, rows):
        tau, widths = self.layout(lam)
        values, rates = self.force(tau, rows)
        period = self.period[rows]
        return (Inputs(values, widths * period[:, None], base.scale, base.p),
                Derivatives(force=rates[..., None] * self.d_tau[None],
                            durations=period[:, None, None] * self.d_width[None]))

    def equations(self, w, lam, rows):
        b = rows.size
        g = w[:, self.first, 0, self.velocity]
        g_first = np.zeros((b, self.size, w.shape[1], w.shape[3]))
        g_first[:, np.arange(self.size), self.first, self.velocity] = 1.0
        return g, g_first, None, np.zeros((b, self.size, self.size))


@dataclass(frozen=True)
class NewtonResult:
    """What :func:`newton_solve` found, per orbit of the batch.

    Attributes
    ----------
    w : ndarray, shape (batch, intervals, degree + 1, n_states)
        Final scaled states (the best iterate of an unconverged orbit).
    lam : ndarray, shape (batch, m)
        The border's unknowns (m = 0 without a border).
    status : ndarray of int, shape (batch,)
        A :class:`Status` per orbit.
    residual : ndarray, shape (batch,)
        ``max |residual|`` at the final iterate, the extra equations included (scaled,
        dimensionless).
    iterations : ndarray of int, shape (batch,)
    monodromy : ndarray, shape (batch, n_states, n_states)
        The discrete monodromy matrix in scaled states: with ``monodromy=True``, of the
        linearisation at the converged orbit; otherwise of the last step's (NaN if the
        start had converged already, or unconverged).  Its eigenvalues approximate the
        Floquet multipliers.
    """

    w: np.ndarray
    lam: np.ndarray
    status: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray
    monodromy: np.ndarray

    @property
    def converged(self) -> np.ndarray:
        """``status == CONVERGED``, shape (batch,)."""
        return self.status == Status.CONVERGED


def newton_solve(transcription: Transcription, start, inputs: Inputs, *, border: Border | None = None,
           abstol: float = ABSTOL, max_iter: int = 30, monodromy: bool = False) -> NewtonResult:
    """Newton's method on a batch of orbits, with the linear system condensed.

    Parameters
    ----------
    transcription : Transcription
        The residual.
    start : ndarray, shape (batch, intervals, degree + 1, n_states)
        Initial scaled states.
    inputs : Inputs
        The residual's other inputs (those the border does not set).
    border : Border, optional
        Extra unknowns and equations (e.g. :class:`PhaseCondition`).
    abstol : float
        Converged when ``max |residual| <= abstol`` (scaled, dimensionless).
    max_iter : int
        Newton iterations at most.
    monodromy : bool
        Condense the Jacobian at each converged orbit once more for its monodromy matrix.

    Returns
    -------
    NewtonResult
        An orbit stops iterating once it has converged; one that has not after
        ``max_iter`` iterations, or whose iterate stops being finite, is reported with its
        best iterate and that residual.
    """
    k, d1, nz = transcription.shape
    w = np.array(start, dtype=float).reshape(-1, k, d1, nz)
    b = w.shape[0]
    m = border.size if border is not None else 0
    lam = np.array(border.start, dtype=float).reshape(b, m) if m else np.zeros((b, 0))
    residual = np.full(b, np.inf)
    iterations = np.zeros(b, dtype=int)
    status = np.full(b, int(Status.MAX_ITERATIONS))
    chain = np.full((b, nz, nz), np.nan)  # the monodromy matrix of each last step
    best, best_w, best_lam = np.full(b, np.inf), w.copy(), lam.copy()
    active = np.arange(b)
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging iterate stops
        for iteration in range(max_iter + 1):
            # while every orbit iterates, whole arrays (views), not copies by index
            whole = active.size == b
            w_a, lam_a = (w, lam) if whole else (w[active], lam[active])
            given = inputs if whole else inputs.take(active)
            here, moves = (border.inputs(given, lam_a, active) if m else (given, None))
            values, jacobian, by_force, by_duration = transcription.evaluate(
                w_a, here.force, here.durations, here.scale, here.p)
            norm = np.abs(values.reshape(active.size, -1)).max(axis=1)
            if m:
                extra, extra_first, extra_inner, extra_lam = border.equations(w_a, lam_a, active)
                norm = np.maximum(norm, np.abs(extra).max(axis=1))
            residual[active] = norm
            better = norm < best[active]  # an unconverged orbit returns its best iterate
            if better.any():
                rows = active[better]
                best[rows], best_w[rows], best_lam[rows] = norm[better], w_a[better], lam_a[better]
            done = norm <= abstol
            status[active[done]] = Status.CONVERGED
            if monodromy and done.any():
                chain[active[done]] = _monodromy(jacobian[done], values[done], nz)
            status[active[~np.isfinite(norm)]] = Status.DIVERGED
            keep = ~done & np.isfinite(norm) & (iteration < max_iter)
            if not keep.any():
                break
            every = keep.all()

            def kept(a):
                return a if every or a is None else a[keep]

            if m:
                columns = _columns(transcription, w_a, here, moves, by_force, by_duration)
                step, d_lam, chain[active[keep]] = bordered_step(
                    kept(values), kept(jacobian), kept(columns), kept(extra), kept(extra_first),
                    kept(extra_inner), kept(extra_lam), nz)
                lam[active[keep]] += d_lam
                check = getattr(border, "admissible", None)
                if check is not None:
                    bad = ~check(lam[active[keep]])
                    if bad.any():  # a step that folded the mesh: stop that orbit
                        status[active[keep][bad]] = Status.DIVERGED
                        keep[np.nonzero(keep)[0][bad]] = False
                        step, d_lam = step[~bad], d_lam[~bad]
            else:
                step, chain[active[keep]] = _step(kept(values), kept(jacobian), nz)
            active = active[keep]  # only those still iterating take a step
            if active.size == b:
                w += step
            else:
                w[active] += step
            iterations[active] += 1
            if not active.size:
                break
    unconverged = status != Status.CONVERGED
    w[unconverged], residual[unconverged], lam[unconverged] = (
        best_w[unconverged], best[unconverged], best_lam[unconverged])
    if not monodromy:
        chain[unconverged] = np.nan
    return NewtonResult(w, lam, status, residual, iterations, chain)


def _columns(transcription, w, here: Inputs, moves: Derivatives, by_force, by_duration):
    """∂residual/∂λ per interval, shape (b, intervals, m, rows)."""
    columns = 0.0
    if moves.force is not None:
        columns = columns + np.einsum("bkjr,bkjm->bkmr", by_force, moves.force)
    if moves.durations is not None:
        columns = columns + by_duration[:, :, None, :] * moves.durations[..., None]
    if moves.p is not None:
        by_p = transcription.evaluate_parameters(w, here.force, here.durations, here.scale,
                                                 here.p)
        columns = columns + np.einsum("bkpr,bpm->bkmr", by_p, moves.p)
    return columns


def _monodromy(jacobian, values, nz):
    """The discrete monodromy matrix of the linearisation given (per orbit)."""
    return _step(values, jacobian, nz)[1]


def _step(values, jacobian, nz):
    """Solve ``J step = -residual`` for each orbit (``jacobian`` column by column, as
    :meth:`Transcription.evaluate` returns it); the step and the monodromy matrix."""
    b, k, rows = values.shape
    step, _, monodromy = bordered_step(values, jacobian, np.empty((b, k, 0, rows)),
                                       np.empty((b, 0)), np.empty((b, 0, k, nz)), None,
                                       np.empty((b, 0, 0)), nz)
    return step, monodromy


def bordered_solve(values, jacobian, columns, extra, extra_first, extra_inner, extra_lam):
    """One bordered linear solve, condensed: the ``(δw, δλ)`` with
    ``J δw + C δλ = -values`` and ``G_first δw_first + G_inner δw_inner + G_λ δλ = -extra``,
    for a continuation's corrector (``values`` the residual) or its tangent (``values``
    zero, ``extra`` minus one).

    Parameters
    ----------
    values : ndarray, shape (b, intervals, rows)
        The right-hand side of the collocation rows, negated (dimensionless).
    jacobian : ndarray, shape (b, intervals, (degree + 1) · n_states, rows)
        ∂residual/∂(scaled states), column by column (:meth:`Transcription.evaluate`).
    columns : ndarray, shape (b, intervals, m, rows)
        ∂residual/∂λ per interval.
    extra : ndarray, shape (b, m)
        The right-hand side of the extra rows, negated.
    extra_first : ndarray, shape (b, m, intervals, n_states)
        The extra rows on the intervals' first points.
    extra_inner : ndarray, shape (b, m, intervals, degree · n_states), or None
        The extra rows on the collocation points.
    extra_lam : ndarray, shape (b, m, m)
        The extra rows on λ.

    Returns
    -------
    step : ndarray, shape (b, intervals, degree + 1, n_states)
    d_lam : ndarray, shape (b, m)
    """
    nz = extra_first.shape[-1]
    step, d_lam, _ = bordered_step(values, jacobian, columns, extra, extra_first, extra_inner,
                                   extra_lam, nz)
    return step, d_lam
