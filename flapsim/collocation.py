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
        """The same mesh with ``factor`` times as many intervals."""
        return Mesh(self.intervals * factor, self.degree, self.scheme,
                    self.offset % (1 / (self.intervals * factor)))

    def aligned(self, tau: float) -> Mesh:
        """The same mesh shifted so that normalised time ``tau`` is a mesh point."""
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

    def basis(self, s) -> np.ndarray:
        """Lagrange basis on :attr:`points` evaluated at ``s`` ∈ [0, 1], shape (len(s), d+1)."""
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
    """The collocation residual of a model's periodic orbit, as CasADi functions.

    Parameters
    ----------
    model : Model
        The equations of motion.
    mesh : Mesh
        The collocation mesh.

    Notes
    -----
    Unknowns are scaled states, ordered interval by interval, point by point, state by state:
    ``w.reshape(intervals, degree + 1, n_states)``.  ``scale`` converts them to SI.
    """

    def __init__(self, model: Model, mesh: Mesh):
        self.model = model
        self.mesh = mesh
        k, d, nz = mesh.intervals, mesh.degree, model.n_states
        self.shape = (k, d + 1, nz)
        self.n_unknowns = k * (d + 1) * nz
        w = ca.SX.sym("w", self.n_unknowns)
        force = ca.SX.sym("muscle_force", k * d)
        period = ca.SX.sym("period")
        scale = ca.SX.sym("scale", nz)
        p = ca.SX.sym("p", len(model.parameter_names))

        # the dynamics at every collocation point at once
        states = ca.reshape(w, nz, k * (d + 1))
        at_points = states[:, [i * (d + 1) + j for i in range(k) for j in range(1, d + 1)]]
        physical = ca.diag(scale) @ at_points
        ode = model.ode.map(k * d)
        rates = ode(physical, force.T, ca.repmat(p, 1, k * d))
        rates = ca.diag(1 / scale) @ rates * (period / k)

        residuals = []
        for i in range(k):
            z = states[:, i * (d + 1):(i + 1) * (d + 1)]
            slopes = z @ mesh.derivative_matrix.T
            residuals.append(slopes - rates[:, i * d:(i + 1) * d])
            following = states[:, ((i + 1) % k) * (d + 1)]
            residuals.append(z @ mesh.end_weights - following)
        residual = ca.vertcat(*[ca.vec(r) for r in residuals])
        self.residual = ca.Function("periodic_residual", [w, force, period, scale, p],
                                    [residual], ["w", "muscle_force", "period", "scale", "p"],
                                    ["residual"])

    @functools.cached_property
    def _packed_residual(self) -> ca.Function:
        """``residual(w, args)`` with the force, period, scale and p packed in ``args``."""
        w = ca.SX.sym("w", self.n_unknowns)
        args = ca.SX.sym("args", self.n_args)
        return ca.Function("g", [w, args], [self.residual(w, *self._split(args))])

    @functools.cached_property
    def newton(self) -> ca.Function:
        """``w = newton(w0, args)``: CasADi's Newton rootfinder (``args`` from :meth:`pack`)."""
        return ca.rootfinder("periodic_orbit", "newton", self._packed_residual,
                             {"abstol": NEWTON_ABSTOL, "abstolStep": 1e-14, "max_iter": 30,
                              "error_on_fail": False})

    @functools.cached_property
    def residual_norm(self) -> ca.Function:
        """``max |residual(w, args)|`` with the Newton function's argument layout."""
        w = ca.SX.sym("w", self.n_unknowns)
        args = ca.SX.sym("args", self.n_args)
        return ca.Function("residual_norm", [w, args],
                           [ca.norm_inf(self._packed_residual(w, args))])

    @property
    def n_args(self) -> int:
        k, d, nz = self.shape[0], self.shape[1] - 1, self.shape[2]
        return k * d + 1 + nz + len(self.model.parameter_names)

    def _split(self, args):
        k, d, nz = self.shape[0], self.shape[1] - 1, self.shape[2]
        sizes = np.cumsum([0, k * d, 1, nz, len(self.model.parameter_names)])
        return [args[int(a):int(b)] for a, b in zip(sizes[:-1], sizes[1:])]

    def pack(self, force, period, scale, p) -> np.ndarray:
        """The Newton function's parameter vector."""
        return np.concatenate([np.ravel(force), [period], np.ravel(scale), np.ravel(p)])
