"""flapsim's periodic orbit as a continuation problem in one parameter, and the branch traced.

The unknowns ``u`` are the orbit's scaled states on a fixed collocation mesh
(:class:`~flapsim.collocation.transcription.Transcription`'s layout, in units of the start's
:func:`~flapsim.solve.state_scale`); ``λ`` is the parameter over its start value
(dimensionless), so that the arclength weighs a relative change of the parameter like a
relative change of the states (``⟨a, b⟩`` is the mean of ``a·b`` over the unknowns).  The
residual is the transcription's; the bordered solves are the condensed Newton's
(:func:`flapsim.collocation.newton.bordered_solve`), ``∂F/∂λ`` by the chain rule through the
force samples, the interval lengths and the model's parameter vector (their own derivatives
by central differences).

**Which orbit a point reports.**  The mesh stays fixed along the branch, so a velocity
reversal drifts off its mesh point; :func:`continue_orbits` therefore solves each point once
more with :func:`flapsim.steady.solve_many` (the mesh aligned, the acceptance test), from the
branch's orbit.  Near a fold that fixed-parameter Newton is nearly singular: it may fail, or
converge to the other branch, which there is a thorax amplitude of order
``sqrt(|λ − λ_fold|)`` away.  Each point's orbit is therefore, in this order (its
:attr:`OrbitBranch.sources`):

- ``"aligned"``: the re-solved orbit, if it passed the acceptance test, is the same orbit
  (thorax amplitude within :data:`SAME_ORBIT` relative) and has as many Floquet multipliers
  outside the unit circle as the branch's orbit (so it is on the same side of a fold);
- ``"continuation"``: else the continuation's own orbit, a solution of the bordered system
  (regular at the fold) on the branch's mesh, if it passes the acceptance test there: the
  continuation's residual (:data:`CONTINUATION_TOLERANCE`) and the energy balance
  (:data:`flapsim.steady.ENERGY_TOLERANCE`, at that mesh);
- ``"rejected"``: else no orbit is reported for the point (a sweep gives NaN and says why).

A fold's own orbit (:attr:`OrbitBranch.folds`) is the continuation's, on the branch's mesh;
with rigid wings on the default 40 intervals the continuation's orbits differ from aligned
solves by about 1e-7 of the thorax amplitude (up to a few 1e-6 a few points from a fold,
where the fixed-parameter problem's sensitivity grows; tests/test_fold.py).

**Multiplier crossings.**  A real multiplier through +1 (the fold's) or −1 (a period
doubling) is where the number of real multipliers beyond +1 (or −1) changes parity: a pair of
real multipliers that meet and turn complex, inside or outside the circle, changes it by 0 or
2.  (Comparing only the largest real multiplier misses the crossing where, between two points,
the multiplier that left through +1 meets another and the pair turns complex, as at the lower
fold of the hardening thorax.)  A complex pair through the circle is a Neimark–Sacker point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..collocation.newton import bordered_solve
from ..floquet import Floquet, floquet_of
from ..forcing import SineForce, sample_forces
from ..orbit import Orbit
from ..parameters import Parameters
from ..solve import state_scale, transcription
from ..orbit import energy_balance
from ..steady import ENERGY_TOLERANCE, solve_many
from .arclength import arclength
from .problem import Branch, Problem

__all__ = ["CONTINUATION_TOLERANCE", "SAME_ORBIT", "SOURCES", "Crossing", "OrbitBranch",
           "OrbitProblem", "continue_orbits", "crossings"]

_H = 1e-6  # the central difference's step in λ (relative)
#: The continuation corrector's tolerance on the scaled residual (dimensionless).
CONTINUATION_TOLERANCE = 1e-11
#: An aligned re-solve is the same orbit when its thorax amplitude is within this (relative).
SAME_ORBIT = 1e-3
#: Where a branch point's orbit comes from (see the module notes).
SOURCES = ("aligned", "continuation", "rejected")


class OrbitProblem(Problem):
    """The collocation residual of ``model``'s orbit on ``mesh`` with parameter ``name``
    free, as a :class:`~flapsim.continuation.problem.Problem`.

    Parameters
    ----------
    model : flapsim.dynamics.Model
        The equations of motion.
    params : Parameters
        The other parameters (SI); ``name``'s value there is the reference λ = 1.
    name : str
        The parameter continued in (a field of :class:`Parameters`).
    mesh : Mesh
        The fixed collocation mesh.
    forcing : Forcing, optional
        The muscle force (default the sine of the parameters).
    """

    def __init__(self, model, params: Parameters, name: str, mesh, forcing=None):
        self.model, self.name, self.mesh = model, name, mesh
        self.forcing = SineForce() if forcing is None else forcing
        self.reference = float(getattr(params, name))
        if name != "wing_frequency" and params.youngs_modulus is None and model.n_modes:
            params = params.replace(youngs_modulus=model.youngs_modulus(params))  # E held
        self.params = params
        self.problem = transcription(model, mesh)
        self.scale = state_scale(model, params, self.forcing)
        self.times = mesh.times[None, :, 1:]
        self.size = self.problem.n_unknowns

    def at(self, lam: float) -> Parameters:
        """The parameters at λ (SI).

        Parameters
        ----------
        lam : float
            The parameter over its reference value.
        """
        return self.params.replace(**{self.name: float(lam) * self.reference})

    def _inputs(self, lam):
        params = self.at(lam)
        force = sample_forces([self.forcing], [params], self.times)
        durations = self.mesh.durations(1 / params.frequency)[None]
        return force, durations, self.model.parameter_vector(params)[None]

    def residual(self, u, lam):
        force, durations, p = self._inputs(lam)
        w = u.reshape((1,) + self.problem.shape)
        return self.problem.residuals(w, force, durations, self.scale[None], p).ravel()

    def bordered_solve(self, u, lam, row_u, row_lam, rhs_u, rhs_lam):
        force, durations, p = self._inputs(lam)
        w = u.reshape((1,) + self.problem.shape)
        _, jacobian, by_force, by_duration = self.problem.evaluate(
            w, force, durations, self.scale[None], p)
        up, down = self._inputs(lam + _H), self._inputs(lam - _H)
        rate = [(a - b) / (2 * _H) for a, b in zip(up, down)]
        columns = (np.einsum("bkjr,bkj->bkr", by_force, rate[0])
                   + by_duration * rate[1][..., None])
        if np.any(rate[2] != 0):
            by_p = self.problem.evaluate_parameters(w, force, durations, self.scale[None], p)
            columns = columns + np.einsum("bkpr,bp->bkr", by_p, rate[2])
        k, d1, nz = self.problem.shape
        row = np.asarray(row_u).reshape(k, d1, nz) / self.size
        step, d_lam = bordered_solve(
            -np.asarray(rhs_u).reshape(1, k, -1), jacobian, columns[:, :, None, :],
            np.array([[-rhs_lam]]), row[None, None, :, 0, :],
            row[None, None, :, 1:, :].reshape(1, 1, k, -1), np.array([[[row_lam]]]))
        return step.ravel(), float(d_lam[0, 0])

    def inner(self, a, b):
        return float(np.dot(a, b)) / self.size

    def orbit(self, u, lam) -> Orbit:
        """The orbit of unknowns ``u`` at λ (SI states on the fixed mesh).

        Parameters
        ----------
        u : ndarray
            Scaled states.
        lam : float
            The parameter over its reference value.
        """
        params = self.at(lam)
        points = u.reshape(self.problem.shape) * self.scale
        residual = self.norm(self.residual(u, lam))
        return Orbit(self.model, params, self.mesh, points, residual, -1, self.forcing)


@dataclass(frozen=True)
class Crossing:
    """A multiplier crossing the unit circle between two points of a branch.

    Attributes
    ----------
    kind : str
        ``"period-doubling"`` (a real multiplier through −1), ``"Neimark-Sacker"`` (a
        complex pair through ``|μ| = 1``) or ``"fold"`` (a real multiplier through +1).
    value : float
        The parameter where it crosses, by linear interpolation (SI).
    arclength : float
        Where on the branch, likewise.
    after : int
        The index of the branch point it precedes.
    """

    kind: str
    value: float
    arclength: float
    after: int


def crossings(floquets, values, lengths, *, tolerance: float = 1e-9) -> list[Crossing]:
    """Where the multipliers of consecutive points cross the unit circle (see the module
    notes).

    Parameters
    ----------
    floquets : sequence of Floquet or None
        Each point's multipliers (None: unknown, skipped).
    values : array_like
        The parameter at each point (SI).
    lengths : array_like
        The arclength of each point.
    tolerance : float
        A multiplier with ``|Im μ|`` below it counts as real.

    Returns
    -------
    list of Crossing
        In branch order; each located by linear interpolation of its margin (the real
        multiplier nearest the crossing, or, on a side where that one has turned complex,
        the modulus of the pair).
    """
    out = []

    def classes(f: Floquet):
        mu = f.multipliers
        real = np.abs(mu.imag) <= tolerance
        plus, minus = real & (mu.real > 0), real & (mu.real <= 0)
        # the margins: the real multiplier beyond or nearest +1 (−1); without one, the
        # largest modulus of the complex multipliers on that side of the imaginary axis
        pd = np.max(-mu.real[minus], initial=-np.inf)
        sn = np.max(mu.real[plus], initial=-np.inf)
        ns = np.max(np.abs(mu[~real]), initial=-np.inf)
        side_plus = ~real & (mu.real > 0)
        side_minus = ~real & (mu.real <= 0)
        if not np.isfinite(sn):
            sn = np.max(np.abs(mu[side_plus]), initial=-np.inf)
        if not np.isfinite(pd):
            pd = np.max(np.abs(mu[side_minus]), initial=-np.inf)
        counts = {"fold": int(np.sum(mu.real[plus] > 1)),
                  "period-doubling": int(np.sum(mu.real[minus] < -1))}
        return {"period-doubling": pd, "fold": sn, "Neimark-Sacker": ns}, counts

    def add(kind, x, y, i):
        t = x / (x - y) if np.isfinite(x) and np.isfinite(y) and x != y else 0.5
        out.append(Crossing(kind, float(values[i - 1] + t * (values[i] - values[i - 1])),
                            float(lengths[i - 1] + t * (lengths[i] - lengths[i - 1])), i))

    for i in range(1, len(floquets)):
        a, b = floquets[i - 1], floquets[i]
        if a is None or b is None:
            continue
        (ma, ca), (mb, cb) = classes(a), classes(b)
        for kind in ("period-doubling", "fold"):
            if (ca[kind] - cb[kind]) % 2:
                add(kind, ma[kind] - 1, mb[kind] - 1, i)
        x, y = ma["Neimark-Sacker"] - 1, mb["Neimark-Sacker"] - 1
        if np.isfinite(x) and np.isfinite(y) and (x < 0) != (y < 0):
            add("Neimark-Sacker", x, y, i)
    return out


@dataclass(frozen=True)
class OrbitBranch:
    """A branch of periodic orbits in branch order.

    Attributes
    ----------
    name : str
        The parameter continued in.
    values : ndarray
        Its value at each point (SI).
    arclength : ndarray
        The arclength of each point (dimensionless: see the module notes).
    orbits : list of Orbit
        Each point's orbit (solved again on an aligned mesh where that gave the same one).
    floquets : list of Floquet
        Each point's multipliers.
    folds : list of (float, float, Orbit)
        Each turning point's parameter value (SI), arclength and orbit there.
    crossings : list of Crossing
        Multipliers crossing the unit circle (period-doubling, Neimark–Sacker, and the
        +1 crossing that accompanies a fold).
    branch : Branch
        The continuation's own record (scaled unknowns).
    sources : list of str
        Where each point's orbit comes from, one of :data:`SOURCES` (see the module notes);
        a ``"rejected"`` point's orbit and multipliers are the continuation's, reported only
        for the record.
    """

    name: str
    values: np.ndarray
    arclength: np.ndarray
    orbits: list
    floquets: list
    folds: list
    crossings: list
    branch: Branch
    sources: list = field(default_factory=list)


def continue_orbits(model, params: Parameters, name: str, value_range, *, start: Orbit,
                    step: float, forcing=None, max_steps: int = 1000,
                    polish: bool = True) -> OrbitBranch:
    """Pseudo-arclength continuation of the periodic orbit ``start`` in parameter ``name``.

    Parameters
    ----------
    model : flapsim.dynamics.Model
        The equations of motion.
    params : Parameters
        The parameters (SI); ``name``'s value is where the branch starts.
    name : str
        The parameter continued in.
    value_range : (float, float)
        The branch ends where the parameter reaches either end (SI).
    start : Orbit
        The orbit at ``params`` (its mesh is the branch's).
    step : float
        The first arclength step (dimensionless, see the module notes; about the relative
        change of the parameter per step where the branch is flat).
    forcing : Forcing, optional
        The muscle force (default ``start``'s).
    max_steps : int
        Points at most.
    polish : bool
        Solve each point again on an aligned mesh (see the module notes); without, each
        point's orbit is the continuation's own, accepted by its energy balance.

    Returns
    -------
    OrbitBranch
    """
    forcing = start.forcing if forcing is None else forcing
    problem = OrbitProblem(model, params, name, start.mesh, forcing)
    lo, hi = (float(v) / problem.reference for v in value_range)
    direction = 1 if abs(hi - 1) >= abs(lo - 1) else -1
    u0 = (start.resample(start.mesh) / problem.scale).ravel()
    branch = arclength(problem, u0, 1.0, step=step, lam_range=(lo, hi), direction=direction,
                       max_steps=max_steps, tolerance=CONTINUATION_TOLERANCE)
    orbits = [problem.orbit(u, lam) for u, lam in zip(branch.u, branch.lam)]
    orbits, floquets, sources = _accepted(model, orbits, polish)
    values = branch.lam * problem.reference
    folds = [(f.lam * problem.reference, f.arclength, problem.orbit(f.u, f.lam))
             for f in branch.folds]
    known = [f if s != "rejected" else None for f, s in zip(floquets, sources)]
    return OrbitBranch(name, values, branch.arclength, orbits, floquets, folds,
                       crossings(known, values, branch.arclength), branch, sources)


def _accepted(model, orbits, polish):
    """Each point's orbit, multipliers and source (see the module notes)."""
    floquets = floquet_of(orbits)
    balances = energy_balance(orbits)
    sources = ["continuation" if b <= ENERGY_TOLERANCE else "rejected" for b in balances]
    if not polish:
        return list(orbits), floquets, sources
    found = solve_many(model, [o.params for o in orbits], [o.mesh for o in orbits],
                       [o.points for o in orbits], forcings=[o.forcing for o in orbits])
    rows = [i for i, s in enumerate(found) if s.ok]
    again = dict(zip(rows, floquet_of([found[i].orbit for i in rows])))
    out, out_floquets = list(orbits), list(floquets)
    for i, orbit in enumerate(orbits):
        if i not in again:
            continue
        a = np.ptp(orbit.points[..., 0])
        b = np.ptp(found[i].orbit.points[..., 0])
        outside = [int(np.sum(np.abs(f.multipliers) > 1)) for f in (floquets[i], again[i])]
        if abs(b - a) <= SAME_ORBIT * abs(a) and outside[0] == outside[1]:
            out[i], out_floquets[i], sources[i] = found[i].orbit, again[i], "aligned"
    return out, out_floquets, sources
