"""Lagrange's equations with non-conservative generalised forces."""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class EquationsOfMotion:
    """``mass_matrix(q) q̈ = forcing(q, q̇)``, kept apart so CasADi does the linear solve.

    ``residual`` is the left-hand side ``d/dt ∂T/∂q̇ − ∂T/∂q + ∂U/∂q`` as a function of
    ``q, q̇, q̈``; the equations are ``residual = Q``.

    Attributes
    ----------
    coordinates, speeds, accelerations : list of sympy.Symbol
        q, q̇ and q̈, in the same order (x in m, modal coordinates in m kg^½; their rates
        per s and per s²).
    residual : sympy.Matrix
        ``d/dt ∂T/∂q̇_i − ∂T/∂q_i + ∂U/∂q_i``, one row per coordinate (N for x; N kg^-½ for
        a modal coordinate: the units of energy per unit of the coordinate).
    generalised_forces : sympy.Matrix
        The non-conservative generalised forces ``Q_i``, in the units of ``residual``.
    """

    coordinates: list[sp.Symbol]
    speeds: list[sp.Symbol]
    accelerations: list[sp.Symbol]
    residual: sp.Matrix
    generalised_forces: sp.Matrix

    @property
    def mass_matrix(self) -> sp.Matrix:
        """``∂(residual)/∂q̈``: the mass matrix (kg in x, kg^½ across, 1 in the modes)."""
        return self.residual.jacobian(self.accelerations)

    @property
    def forcing(self) -> sp.Matrix:
        """``Q − residual`` at zero acceleration: the right-hand side of
        ``mass_matrix · q̈ = forcing``, in the units of ``residual``."""
        at_rest = {a: 0 for a in self.accelerations}
        return self.generalised_forces - self.residual.xreplace(at_rest)


def lagrange_residual(kinetic, potential, coordinates, speeds, accelerations) -> sp.Matrix:
    """``d/dt ∂T/∂q̇_i − ∂T/∂q_i + ∂U/∂q_i`` for every coordinate ``q_i``.

    Parameters
    ----------
    kinetic, potential : sympy.Expr
        Kinetic energy T(q, q̇) and potential energy U(q) (J).
    coordinates, speeds, accelerations : list of sympy.Symbol
        q, q̇ and q̈, in the same order; the time derivative is taken by the chain rule
        through them.

    Returns
    -------
    sympy.Matrix
        One row per coordinate, in J per unit of that coordinate.
    """
    rows = []
    for q_i, v_i in zip(coordinates, speeds):
        momentum = sp.diff(kinetic, v_i)
        rate = sum(sp.diff(momentum, q) * v + sp.diff(momentum, v) * a
                   for q, v, a in zip(coordinates, speeds, accelerations))
        rows.append(rate - sp.diff(kinetic, q_i) + sp.diff(potential, q_i))
    return sp.Matrix(rows)


def generalised_forces(virtual_work, variations) -> sp.Matrix:
    """``Q_i = ∂(δW)/∂(δq_i)``: the virtual work is linear in the variations.

    Parameters
    ----------
    virtual_work : sympy.Expr
        δW of the non-conservative forces (J), linear in ``variations``.
    variations : list of sympy.Symbol
        The virtual displacements δq, in the order of the coordinates.

    Returns
    -------
    sympy.Matrix
        ``Q_i``, one row per variation, in J per unit of that coordinate.
    """
    return sp.Matrix([sp.diff(virtual_work, d) for d in variations])


def truncate(expr, symbols, order: int):
    """Drop the terms of ``expr`` above ``order`` in ``symbols`` (all scaled together).

    Parameters
    ----------
    expr : sympy.Expr
        The expression to truncate.
    symbols : sequence of sympy.Symbol
        The small quantities; each is scaled by one ε and the expansion in ε is cut.
    order : int
        Highest total power of ``symbols`` kept (1: first order).

    Returns
    -------
    sympy.Expr
        The expanded terms of total order ``<= order`` in ``symbols``.
    """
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
