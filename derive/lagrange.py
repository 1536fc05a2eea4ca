"""Lagrange's equations with non-conservative generalised forces."""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class EquationsOfMotion:
    """``mass_matrix(q) q̈ = forcing(q, q̇)``, kept apart so CasADi does the linear solve.

    ``residual`` is the left-hand side ``d/dt ∂T/∂q̇ − ∂T/∂q + ∂U/∂q`` as a function of
    ``q, q̇, q̈``; the equations are ``residual = Q``.
    """

    coordinates: list[sp.Symbol]
    speeds: list[sp.Symbol]
    accelerations: list[sp.Symbol]
    residual: sp.Matrix
    generalised_forces: sp.Matrix

    @property
    def mass_matrix(self) -> sp.Matrix:
        return self.residual.jacobian(self.accelerations)

    @property
    def forcing(self) -> sp.Matrix:
        at_rest = {a: 0 for a in self.accelerations}
        return self.generalised_forces - self.residual.xreplace(at_rest)


def lagrange_residual(kinetic, potential, coordinates, speeds, accelerations) -> sp.Matrix:
    """``d/dt ∂T/∂q̇_i − ∂T/∂q_i + ∂U/∂q_i`` for every coordinate ``q_i``."""
    rows = []
    for q_i, v_i in zip(coordinates, speeds):
        momentum = sp.diff(kinetic, v_i)
        rate = sum(sp.diff(momentum, q) * v + sp.diff(momentum, v) * a
                   for q, v, a in zip(coordinates, speeds, accelerations))
        rows.append(rate - sp.diff(kinetic, q_i) + sp.diff(potential, q_i))
    return sp.Matrix(rows)


def generalised_forces(virtual_work, variations) -> sp.Matrix:
    """``Q_i = ∂(δW)/∂(δq_i)``: the virtual work is linear in the variations."""
    return sp.Matrix([sp.diff(virtual_work, d) for d in variations])


def truncate(expr, symbols, order: int):
    """Drop the terms of ``expr`` above ``order`` in ``symbols`` (all scaled together)."""
    eps = sp.Symbol("_eps")
    scaled = sp.expand(expr.xreplace({s: eps * s for s in symbols}))
    return sum(scaled.coeff(eps, n) for n in range(order + 1))


def lagrange_equations(kinetic, potential, virtual_work, coordinates, speeds, accelerations,
                       variations, *, truncate_in=(), order=None) -> EquationsOfMotion:
    """Apply Lagrange's equations.

    Parameters
    ----------
    kinetic, potential : sympy.Expr
        T(q, q̇) and U(q).
    virtual_work : sympy.Expr
        δW of the non-conservative forces, linear in ``variations``.
    coordinates, speeds, accelerations, variations : list of sympy.Symbol
        q, q̇, q̈ and δq, in the same order.
    truncate_in : sequence of sympy.Symbol
        Small quantities; with ``order`` set, each equation's conservative part is truncated
        to that order in them (the paper truncates at first order in the wing deformation).
    order : int or None
        Truncation order, or None to keep the equations whole.
    """
    residual = lagrange_residual(kinetic, potential, coordinates, speeds, accelerations)
    if order is not None:
        residual = residual.applyfunc(lambda e: truncate(e, truncate_in, order))
    residual = residual.applyfunc(sp.expand)
    forces = generalised_forces(virtual_work, variations)
    return EquationsOfMotion(list(coordinates), list(speeds), list(accelerations), residual,
                             forces)
