"""Small dense linear algebra of the collocation Newton, compiled to C when possible.

Each Newton step of a periodic orbit solves thousands of small systems: every mesh interval's
collocation equations are condensed onto its first point (:func:`condense`), the intervals'
maps are chained, and periodicity (with any bordering equations) closes the chain
(:func:`bordered_step`, all of it in one call).  At this size NumPy's per-call overhead costs
more than the arithmetic, so the kernels are written in C, compiled once with the system's C
compiler and cached (:func:`flapsim.compiled.compile_library`); without one, the same
functions run in NumPy (same results to rounding, slower).
"""

from __future__ import annotations

import ctypes

import numpy as np

from .compiled import compile_library

__all__ = ["bordered_step", "condense", "solve"]

_LINEAR = r"""
#include <math.h>

/* Solve A X = B in place (A: n x n, B: n x nrhs, row-major) by Gaussian elimination with
   partial pivoting; returns 0, or 1 (and B = NaN) if A is singular. */
static int solve_one(long long n, long long nrhs, double* A, double* B) {
  long long i, j, k, p;
  for (k = 0; k < n; ++k) {
    p = k;
    for (i = k + 1; i < n; ++i) if (fabs(A[i * n + k]) > fabs(A[p * n + k])) p = i;
    if (!(fabs(A[p * n + k]) > 0)) {
      for (j = 0; j < n * nrhs; ++j) B[j] = NAN;
      return 1;
    }
    if (p != k) {
      for (j = 0; j < n; ++j) {
        double t = A[k * n + j]; A[k * n + j] = A[p * n + j]; A[p * n + j] = t;
      }
      for (j = 0; j < nrhs; ++j) {
        double t = B[k * nrhs + j]; B[k * nrhs + j] = B[p * nrhs + j]; B[p * nrhs + j] = t;
      }
    }
    for (i = k + 1; i < n; ++i) {
      double f = A[i * n + k] / A[k * n + k];
      if (f == 0) continue;
      for (j = k + 1; j < n; ++j) A[i * n + j] -= f * A[k * n + j];
      for (j = 0; j < nrhs; ++j) B[i * nrhs + j] -= f * B[k * nrhs + j];
    }
  }
  for (k = n - 1; k >= 0; --k)
    for (j = 0; j < nrhs; ++j) {
      double v = B[k * nrhs + j];
      for (i = k + 1; i < n; ++i) v -= A[k * n + i] * B[i * nrhs + j];
      B[k * nrhs + j] = v / A[k * n + k];
    }
  return 0;
}

/* count systems A x = B in place; returns how many were singular. */
long long flapsim_solve(long long count, long long n, long long nrhs, double* a, double* b) {
  long long s, singular = 0;
  for (s = 0; s < count; ++s) singular += solve_one(n, nrhs, a + s * n * n, b + s * n * nrhs);
  return singular;
}

/* Condense count collocation intervals (see flapsim.compiled.condense).  jac: per interval
   the residual's Jacobian in the interval's states, column-major (rows x cols, rows = cols =
   nc + nz); known: per interval nk residual-sized columns (rows each).

   The collocation unknowns of the first-order form q' = v split into positions Q and
   velocities V.  A position equation at point j involves only the positions of the same
   state (through the derivative matrix) and the velocity of the same state at point j, so
   it gives that velocity: V = (rhs - P_q Q) / P_v.  Eliminating V leaves a system half the
   size in Q (a quarter of the work of the full solve). */
static long long condense_one(long long nz, long long nc, long long nk, const double* J,
                              const double* K, double* gs, double* Gs, double* Ts, double* Os) {
  long long r, c, i, j, a, b, singular = 0;
  long long rows = nc + nz, nrhs = nk + nz, nq = nz / 2, d = nc / nz, nQ = nc / 2;
  double R[nc * nrhs + 1], X[nc * nrhs + 1], S[nQ * nQ + 1], Y[nQ * nrhs + 1];
  double inv_pv[nQ + 1], pq[nQ * d + 1], W[nQ * nQ + 1];
  {  /* J(row, col) = J[col * rows + row] */
    /* right-hand sides, collocation rows: [known | A0] */
    for (r = 0; r < nc; ++r) {
      for (j = 0; j < nk; ++j) R[r * nrhs + j] = K[j * rows + r];
      for (c = 0; c < nz; ++c) R[r * nrhs + nk + c] = J[c * rows + r];
    }
    /* unknown Q(p, q) sits in column nz + p*nz + q of the interval, V(p, q) in
       nz + p*nz + nq + q; point p's equations are rows p*nz + (0..nq-1) (positions) and
       p*nz + nq + (0..nq-1) (velocities).  Index e = p*nq + q runs over (point, state). */
    for (i = 0; i < d; ++i)
      for (c = 0; c < nq; ++c) {
        long long e = i * nq + c, prow = i * nz + c;
        inv_pv[e] = 1.0 / J[(nz + i * nz + nq + c) * rows + prow];
        for (b = 0; b < d; ++b) pq[e * d + b] = J[(nz + b * nz + c) * rows + prow];
      }
    for (a = 0; a < nQ; ++a) {  /* velocity equation a = (point, state) */
      long long row = (a / nq) * nz + nq + a % nq;
      for (i = 0; i < d; ++i)
        for (c = 0; c < nq; ++c)
          W[a * nQ + i * nq + c] = J[(nz + i * nz + nq + c) * rows + row] * inv_pv[i * nq + c];
      /* Schur complement S = V_Q - (V_V / P_V) P_Q, and its right-hand sides */
      for (b = 0; b < nQ; ++b) {
        long long pb = b / nq, qb = b % nq;
        double v = J[(nz + pb * nz + qb) * rows + row];
        for (i = 0; i < d; ++i) v -= W[a * nQ + i * nq + qb] * pq[(i * nq + qb) * d + pb];
        S[a * nQ + b] = v;
      }
      for (j = 0; j < nrhs; ++j) Y[a * nrhs + j] = R[row * nrhs + j];
      for (i = 0; i < d; ++i)
        for (c = 0; c < nq; ++c) {
          double w = W[a * nQ + i * nq + c];
          const double* Rp = R + (i * nz + c) * nrhs;
          for (j = 0; j < nrhs; ++j) Y[a * nrhs + j] -= w * Rp[j];
        }
    }
    singular += solve_one(nQ, nrhs, S, Y);
    /* back: Q from Y, V from the position equations */
    for (a = 0; a < nQ; ++a) {
      long long pa = a / nq, qa = a % nq;
      for (j = 0; j < nrhs; ++j) X[(pa * nz + qa) * nrhs + j] = Y[a * nrhs + j];
    }
    for (i = 0; i < d; ++i)
      for (c = 0; c < nq; ++c) {
        long long e = i * nq + c;
        double* Xv = X + (i * nz + nq + c) * nrhs;
        const double* Rp = R + (i * nz + c) * nrhs;
        for (j = 0; j < nrhs; ++j) Xv[j] = Rp[j];
        for (b = 0; b < d; ++b) {
          double w = pq[e * d + b];
          const double* Xq = X + (b * nz + c) * nrhs;
          for (j = 0; j < nrhs; ++j) Xv[j] -= w * Xq[j];
        }
        for (j = 0; j < nrhs; ++j) Xv[j] *= inv_pv[e];
      }
    for (r = 0; r < nc; ++r) {
      for (j = 0; j < nk; ++j) gs[r * nk + j] = -X[r * nrhs + j];
      for (c = 0; c < nz; ++c) Gs[r * nz + c] = -X[r * nrhs + nk + c];
    }
    for (i = 0; i < nz; ++i) {
      for (c = 0; c < nz; ++c) {
        double v = J[c * rows + nc + i];
        for (r = 0; r < nc; ++r) v += J[(nz + r) * rows + nc + i] * Gs[r * nz + c];
        Ts[i * nz + c] = v;
      }
      for (j = 0; j < nk; ++j) {
        double v = K[j * rows + nc + i];
        for (r = 0; r < nc; ++r) v += J[(nz + r) * rows + nc + i] * gs[r * nk + j];
        Os[i * nk + j] = v;
      }
    }
  }
  return singular;
}

long long flapsim_condense(long long count, long long nz, long long nc, long long nk,
                           const double* jac, const double* known, double* g, double* G,
                           double* transfer, double* offset) {
  long long s, rows = nc + nz, singular = 0;
  for (s = 0; s < count; ++s)
    singular += condense_one(nz, nc, nk, jac + s * rows * rows, known + s * nk * rows,
                             g + s * nc * nk, G + s * nc * nz, transfer + s * nz * nz,
                             offset + s * nz * nk);
  return singular;
}

/* The bordered Newton step of count orbits of k intervals each (see
   flapsim.linear.bordered_step): condense every interval, chain the first points through
   them (s[i+1] = T_i s[i] + O_i (1, dlam)), close the cycle s[k] = s[0] together with the m
   extra equations in one (nz + m)-square solve, then substitute back.
   jac (count, k, rows, rows) column-major per interval; known (count, k, 1 + m, rows);
   extra (count, m); extra_first (count, m, k, nz); extra_inner (count, m, k, nc) or NULL;
   extra_lam (count, m, m); work k (nc + nz) (1 + m + nz) doubles.  Out: step (count, k,
   nz + nc), d_lam (count, m), monodromy (count, nz, nz).  Returns how many were singular. */
long long flapsim_bordered_step(long long count, long long k, long long nz, long long nc,
                                long long m, const double* jac, const double* known,
                                const double* extra, const double* extra_first,
                                const double* extra_inner, const double* extra_lam,
                                double* work, double* step, double* d_lam, double* monodromy) {
  long long o, i, r, c, j, q, singular = 0;
  long long rows = nc + nz, nk = 1 + m, n = nz + m;
  long long block = nc * nk + nc * nz + nz * nz + nz * nk;
  double P[nz * nz + 1], C[nz * nk + 1], P2[nz * nz + 1], C2[nz * nk + 1];
  double F[m * nz + 1], BF[m * nz + 1], BK[m * nk + 1], A[n * n + 1], x[n + 1];
  double s[nz + 1], s2[nz + 1], lam1[nk + 1];
  for (o = 0; o < count; ++o) {
    const double* Jo = jac + o * k * rows * rows;
    const double* Ko = known + o * k * nk * rows;
    const double* EF = extra_first + o * m * k * nz;
    const double* EI = extra_inner ? extra_inner + o * m * k * nc : 0;
    double* out = step + o * k * rows;
    for (r = 0; r < nz * nz; ++r) P[r] = 0;
    for (r = 0; r < nz; ++r) P[r * nz + r] = 1;
    for (r = 0; r < nz * nk; ++r) C[r] = 0;
    for (r = 0; r < m * nz; ++r) BF[r] = 0;
    for (r = 0; r < m * nk; ++r) BK[r] = 0;
    for (i = 0; i < k; ++i) {
      double* g = work + i * block;  /* g (nc, nk), G (nc, nz), T (nz, nz), O (nz, nk) */
      double *G = g + nc * nk, *T = G + nc * nz, *O = T + nz * nz;
      singular += condense_one(nz, nc, nk, Jo + i * rows * rows, Ko + i * nk * rows, g, G, T, O);
      if (m) {  /* the extra rows on this first point, the interior folded in */
        for (j = 0; j < m; ++j)
          for (c = 0; c < nz; ++c) {
            double v = EF[(j * k + i) * nz + c];
            if (EI) for (r = 0; r < nc; ++r) v += EI[(j * k + i) * nc + r] * G[r * nz + c];
            F[j * nz + c] = v;
          }
        for (j = 0; j < m; ++j) {
          for (c = 0; c < nz; ++c) {
            double v = 0;
            for (r = 0; r < nz; ++r) v += F[j * nz + r] * P[r * nz + c];
            BF[j * nz + c] += v;
          }
          for (c = 0; c < nk; ++c) {
            double v = 0;
            for (r = 0; r < nz; ++r) v += F[j * nz + r] * C[r * nk + c];
            if (EI) for (r = 0; r < nc; ++r) v += EI[(j * k + i) * nc + r] * g[r * nk + c];
            BK[j * nk + c] += v;
          }
        }
      }
      for (r = 0; r < nz; ++r) {  /* P <- T P, C <- T C + O */
        for (c = 0; c < nz; ++c) {
          double v = 0;
          for (q = 0; q < nz; ++q) v += T[r * nz + q] * P[q * nz + c];
          P2[r * nz + c] = v;
        }
        for (c = 0; c < nk; ++c) {
          double v = O[r * nk + c];
          for (q = 0; q < nz; ++q) v += T[r * nz + q] * C[q * nk + c];
          C2[r * nk + c] = v;
        }
      }
      for (r = 0; r < nz * nz; ++r) P[r] = P2[r];
      for (r = 0; r < nz * nk; ++r) C[r] = C2[r];
    }
    for (r = 0; r < nz * nz; ++r) monodromy[o * nz * nz + r] = P[r];
    /* periodicity (I - M) s0 - C_lam dlam = C_0, and the extra equations */
    for (r = 0; r < nz; ++r) {
      for (c = 0; c < nz; ++c) A[r * n + c] = (r == c) - P[r * nz + c];
      for (c = 0; c < m; ++c) A[r * n + nz + c] = -C[r * nk + 1 + c];
      x[r] = C[r * nk];
    }
    for (j = 0; j < m; ++j) {
      for (c = 0; c < nz; ++c) A[(nz + j) * n + c] = BF[j * nz + c];
      for (c = 0; c < m; ++c)
        A[(nz + j) * n + nz + c] = BK[j * nk + 1 + c] + extra_lam[(o * m + j) * m + c];
      x[nz + j] = -extra[o * m + j] - BK[j * nk];
    }
    singular += solve_one(n, 1, A, x);
    lam1[0] = 1;
    for (j = 0; j < m; ++j) lam1[1 + j] = d_lam[o * m + j] = x[nz + j];
    for (r = 0; r < nz; ++r) s[r] = x[r];
    for (i = 0; i < k; ++i) {  /* back: each interval's first point and interior */
      const double* g = work + i * block;
      const double *G = g + nc * nk, *T = G + nc * nz, *O = T + nz * nz;
      double* here = out + i * rows;
      for (r = 0; r < nz; ++r) here[r] = s[r];
      for (r = 0; r < nc; ++r) {
        double v = 0;
        for (c = 0; c < nk; ++c) v += g[r * nk + c] * lam1[c];
        for (c = 0; c < nz; ++c) v += G[r * nz + c] * s[c];
        here[nz + r] = v;
      }
      for (r = 0; r < nz; ++r) {
        double v = 0;
        for (c = 0; c < nk; ++c) v += O[r * nk + c] * lam1[c];
        for (c = 0; c < nz; ++c) v += T[r * nz + c] * s[c];
        s2[r] = v;
      }
      for (r = 0; r < nz; ++r) s[r] = s2[r];
    }
  }
  return singular;
}
"""
_linear = None


def _linear_library():
    """The compiled linear-algebra kernels, or False without a compiler."""
    global _linear
    if _linear is None:
        library = compile_library(_LINEAR, "flapsim_linear", "-O3")
        if library is None:
            _linear = False
        else:
            library.flapsim_solve.restype = ctypes.c_longlong
            library.flapsim_solve.argtypes = [ctypes.c_longlong] * 3 + [ctypes.c_void_p] * 2
            library.flapsim_condense.restype = ctypes.c_longlong
            library.flapsim_condense.argtypes = [ctypes.c_longlong] * 4 + [ctypes.c_void_p] * 6
            library.flapsim_bordered_step.restype = ctypes.c_longlong
            library.flapsim_bordered_step.argtypes = ([ctypes.c_longlong] * 5
                                                      + [ctypes.c_void_p] * 10)
            _linear = library
    return _linear


def solve(a: np.ndarray, b: np.ndarray, *, compiled: bool = True) -> np.ndarray:
    """``x`` with ``a @ x = b`` for stacks of small dense systems.

    Parameters
    ----------
    a : ndarray, shape (..., n, n)
    b : ndarray, shape (..., n, nrhs)
        Same leading shape as ``a``.
    compiled : bool
        Use the compiled kernel (default) or NumPy.

    Returns
    -------
    ndarray, shape (..., n, nrhs)
        NaN for a singular system (``numpy.linalg.solve`` would raise for the whole stack).

    Notes
    -----
    Compiled Gaussian elimination with partial pivoting: for the thousands of 10×10 to
    40×40 systems of a Newton step it is several times faster than ``numpy.linalg.solve``,
    whose per-matrix overhead dominates at this size (and whose threaded BLAS can slow
    a busy machine down).  Without a compiler, NumPy solves them.
    """
    a, b = np.asarray(a), np.asarray(b)
    if a.ndim < 2 or b.ndim < 2 or a.shape[-1] != a.shape[-2] or b.shape[-2] != a.shape[-1]:
        raise ValueError(f"solve: a {a.shape} must be (..., n, n) and b {b.shape} "
                         f"(..., n, nrhs)")
    shape = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    a = np.array(np.broadcast_to(a, shape + a.shape[-2:]), dtype=float, order="C")
    x = np.array(np.broadcast_to(b, shape + b.shape[-2:]), dtype=float, order="C")
    library = _linear_library() if compiled else False
    if library is False:
        return _numpy_solve(a, x)
    n, nrhs = a.shape[-1], x.shape[-1]
    library.flapsim_solve(int(np.prod(shape, dtype=int)), n, nrhs, a.ctypes.data, x.ctypes.data)
    return x


def condense(jacobian: np.ndarray, known: np.ndarray, n_states: int, *,
             compiled: bool = True):
    """Eliminate each collocation interval's interior unknowns from its linearised residual.

    Parameters
    ----------
    jacobian : ndarray, shape (..., cols, rows)
        Each interval's residual Jacobian in its states, stored column by column (the layout
        :class:`Batched` returns); rows = cols = collocation equations + ``n_states``
        continuity equations, columns = the first point's states, then the collocation
        points'.
    known : ndarray, shape (..., n_known, rows)
        Columns moved to the right-hand side: the residual itself, and optionally its
        derivative in an extra unknown (the forcing shift).
    n_states : int
        States per point: positions, then velocities, in the first-order form q̇ = v that
        :attr:`flapsim.dynamics.Model.ode` has (the compiled kernel relies on it to eliminate
        the velocities first).
    compiled : bool
        Use the compiled kernel (default) or NumPy (a plain dense solve).

    Returns
    -------
    g : ndarray, shape (..., n_colloc, n_known)
    big_g : ndarray, shape (..., n_colloc, n_states)
        The interior step ``δZ = g[..., 0] + big_g δz0 (+ g[..., 1] δshift)``, from the
        collocation equations ``A0 δz0 + Ac δZ + known = 0``.
    transfer : ndarray, shape (..., n_states, n_states)
    offset : ndarray, shape (..., n_states, n_known)
        The continuity equations then give the next first point:
        ``δz0' = transfer δz0 + offset[..., 0] (+ offset[..., 1] δshift)``.
        Units: those of the scaled residual (dimensionless).
    """
    jacobian, known = np.asarray(jacobian), np.asarray(known)
    lead = jacobian.shape[:-2]
    rows = jacobian.shape[-1]
    n_colloc = rows - n_states
    n_known = known.shape[-2] if known.ndim >= 2 else 0
    if (jacobian.ndim < 2 or jacobian.shape[-2] != rows or known.shape[:-2] != lead
            or known.shape[-1] != rows or n_known < 1 or n_states < 2 or n_states % 2
            or n_colloc < n_states or n_colloc % n_states):
        raise ValueError(f"condense: jacobian {jacobian.shape} must be (..., cols, rows) "
                         f"with rows = cols = a multiple of n_states = {n_states} (even), and "
                         f"known {known.shape} (..., n_known, rows) with the same leading shape")
    library = _linear_library() if compiled else False
    if library is False:
        j = np.swapaxes(jacobian, -1, -2)
        rhs = np.concatenate([np.swapaxes(known[..., :n_colloc], -1, -2),
                              j[..., :n_colloc, :n_states]], axis=-1)
        solved = -_numpy_solve(j[..., :n_colloc, n_states:], rhs)
        g, big_g = solved[..., :n_known], solved[..., n_known:]
        l_colloc = j[..., n_colloc:, n_states:]
        transfer = j[..., n_colloc:, :n_states] + l_colloc @ big_g
        offset = l_colloc @ g + np.swapaxes(known[..., n_colloc:], -1, -2)
        return g, big_g, transfer, offset
    count = int(np.prod(lead, dtype=int))
    jacobian = np.ascontiguousarray(jacobian, dtype=float)
    known = np.ascontiguousarray(known, dtype=float)
    g = np.empty(lead + (n_colloc, n_known))
    big_g = np.empty(lead + (n_colloc, n_states))
    transfer = np.empty(lead + (n_states, n_states))
    offset = np.empty(lead + (n_states, n_known))
    library.flapsim_condense(count, n_states, n_colloc, n_known, jacobian.ctypes.data,
                             known.ctypes.data, g.ctypes.data, big_g.ctypes.data,
                             transfer.ctypes.data, offset.ctypes.data)
    return g, big_g, transfer, offset


def _numpy_solve(a, b):
    try:
        return np.linalg.solve(a, b)
    except np.linalg.LinAlgError:  # a singular system: NaN for it alone
        out = np.full(b.shape, np.nan)
        for index in np.ndindex(b.shape[:-2]):
            try:
                out[index] = np.linalg.solve(a[index], b[index])
            except np.linalg.LinAlgError:
                pass
        return out




def bordered_step(values, jacobian, columns, extra, extra_first, extra_inner, extra_lam,
                  n_states: int, *, compiled: bool = True):
    """The condensed, bordered Newton step of a batch of periodic orbits.

    Solves ``J δw + C δλ = -values`` (collocation, continuity and, through the cycle,
    periodicity) together with ``G_first δw_first + G_inner δw_inner + G_λ δλ = -extra``
    for each orbit.  Every interval's step is affine in its first point and in ``δλ``
    (:func:`condense`); chaining the intervals leaves an ``(n_states + m)``-square system.

    Parameters
    ----------
    values : ndarray, shape (b, intervals, rows)
        The residual (dimensionless).
    jacobian : ndarray, shape (b, intervals, (degree + 1) · n_states, rows)
        ∂residual/∂(scaled states), column by column.
    columns : ndarray, shape (b, intervals, m, rows)
        ∂residual/∂λ per interval (m may be 0).
    extra : ndarray, shape (b, m)
        The extra equations' values.
    extra_first : ndarray, shape (b, m, intervals, n_states)
        Their gradient in the intervals' first points.
    extra_inner : ndarray, shape (b, m, intervals, degree · n_states), or None
        Their gradient in the collocation points.
    extra_lam : ndarray, shape (b, m, m)
        Their gradient in λ.
    n_states : int
        States per point (positions, then velocities).
    compiled : bool
        Use the compiled kernel (default) or NumPy.

    Returns
    -------
    step : ndarray, shape (b, intervals, degree + 1, n_states)
        The states' step (scaled).
    d_lam : ndarray, shape (b, m)
        λ's step.
    monodromy : ndarray, shape (b, n_states, n_states)
        The product of the interval maps (the discrete monodromy matrix, scaled states).
        A singular system gives NaN steps for that orbit.
    """
    values = np.ascontiguousarray(values, dtype=float)
    b, k, rows = values.shape
    nz = int(n_states)
    nc = rows - nz
    m = columns.shape[2]
    library = _linear_library() if compiled else False
    if library is False:
        return _numpy_bordered_step(values, jacobian, columns, extra, extra_first, extra_inner,
                                    extra_lam, nz)
    known = np.empty((b, k, 1 + m, rows))
    known[:, :, 0] = values
    known[:, :, 1:] = columns
    jacobian = np.ascontiguousarray(jacobian, dtype=float)
    extra = np.ascontiguousarray(extra, dtype=float).reshape(b, m)
    extra_first = np.ascontiguousarray(extra_first, dtype=float).reshape(b, m, k, nz)
    extra_lam = np.ascontiguousarray(extra_lam, dtype=float).reshape(b, m, m)
    inner = (None if extra_inner is None
             else np.ascontiguousarray(extra_inner, dtype=float).reshape(b, m, k, nc))
    work = np.empty(k * (nc + nz) * (1 + m + nz))
    step = np.empty((b, k, rows // nz, nz))
    d_lam = np.empty((b, m))
    monodromy = np.empty((b, nz, nz))
    library.flapsim_bordered_step(b, k, nz, nc, m, jacobian.ctypes.data, known.ctypes.data,
                                  extra.ctypes.data, extra_first.ctypes.data,
                                  None if inner is None else inner.ctypes.data,
                                  extra_lam.ctypes.data, work.ctypes.data, step.ctypes.data,
                                  d_lam.ctypes.data, monodromy.ctypes.data)
    return step, d_lam, monodromy


def _scan(transfer, offset):
    """Compose the affine maps ``δz0[i+1] = T[i] δz0[i] + O[i]`` from the first point by a
    prefix scan (log2(intervals) batched products rather than a Python loop): entry i of
    the results maps δz0[0] to δz0[i+1]."""
    k = transfer.shape[1]
    span = 1
    while span < k:
        later = transfer[:, span:]
        offset = np.concatenate([offset[:, :span], later @ offset[:, :-span]
                                 + offset[:, span:]], axis=1)
        transfer = np.concatenate([transfer[:, :span], later @ transfer[:, :-span]], axis=1)
        span *= 2
    return transfer, offset


def _numpy_bordered_step(values, jacobian, columns, extra, extra_first, extra_inner, extra_lam,
                         nz):
    b, k, rows = values.shape
    m = columns.shape[2]
    known = np.concatenate([values[:, :, None, :], columns], axis=2)
    g, big_g, transfer, offset = condense(jacobian, known, nz, compiled=False)
    transfer, offset = _scan(transfer, offset)
    monodromy = transfer[:, -1]
    # the first points: s[0] = δz0, s[i] = P[i-1] δz0 + c[i] + B[i] δλ (P, c, B: the scan's
    # transfer[i-1] and offset[i-1] columns); the extra equations' gradient on each first
    # point, with the interior's folded in through δZ = g + G s
    folded = np.asarray(extra_first, dtype=float).reshape(b, m, k, nz)
    if extra_inner is not None:
        folded = folded + np.einsum("bmkc,bkcz->bmkz", extra_inner, big_g)
    by_first = folded[:, :, 0] + np.einsum("bmkz,bkzy->bmy", folded[:, :, 1:], transfer[:, :-1])
    by_known = np.einsum("bmkz,bkzj->bmj", folded[:, :, 1:], offset[:, :-1])  # (b, m, m + 1)
    if extra_inner is not None:
        by_known = by_known + np.einsum("bmkc,bkcj->bmj", extra_inner, g)
    system = np.empty((b, nz + m, nz + m))
    system[:, :nz, :nz] = np.eye(nz) - monodromy
    system[:, :nz, nz:] = -offset[:, -1, :, 1:]
    system[:, nz:, :nz] = by_first
    system[:, nz:, nz:] = by_known[:, :, 1:] + np.asarray(extra_lam).reshape(b, m, m)
    rhs = np.concatenate([offset[:, -1, :, :1],
                          (-np.asarray(extra).reshape(b, m) - by_known[:, :, 0])[:, :, None]],
                         axis=1)
    unknown = _numpy_solve(system, rhs)[..., 0]
    first, d_lam = unknown[:, :nz], unknown[:, nz:]
    later = (np.einsum("bkij,bj->bki", transfer[:, :-1], first) + offset[:, :-1, :, 0]
             + np.einsum("bkij,bj->bki", offset[:, :-1, :, 1:], d_lam))
    starts = np.concatenate([first[:, None], later], axis=1)
    colloc = (g[..., 0] + np.einsum("bkcj,bj->bkc", g[..., 1:], d_lam)
              + np.einsum("bkij,bkj->bki", big_g, starts))
    step = np.concatenate([starts[:, :, None, :], colloc.reshape(b, k, -1, nz)], axis=2)
    return step, d_lam, monodromy
