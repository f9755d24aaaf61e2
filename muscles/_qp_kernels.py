"""Compiled (numba) kernels of the load sharing's QP (:mod:`muscles.qp`): the dual Newton and its line search.

- :func:`dual_newton_kernel`: :meth:`muscles.qp.ComponentQP._solve_dual_newton` from a given start, the whole
  iteration in one call (the numpy code spent ~25 us per iteration in Python between small array operations);
- :func:`line_search_kernel`: :func:`muscles.qp.exact_line_search`;
- :func:`finite_problem_kernel`: :func:`muscles.qp._finite_problem` in one pass.

The formulas and the stopping rules are those of the numpy code; its matrix products (BLAS) sum in another order
than these loops, and the 5 x 5 Newton system is solved by a Cholesky in loops instead of LAPACK's dposv, so the
two paths agree to rounding, not bitwise (forces to ~2e-10 N on subject01; the dual Newton's own tolerance,
1e-9 N·m on the equilibrium, is larger; ``tests/test_muscles_activation_numba.py``). ``muscles._jit.ENABLED``
selects this path at each call; compiled on first use and cached on disk like :mod:`muscles._kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from muscles._activation_kernels import _jit

__all__ = ["dual_newton_kernel", "finite_problem_kernel", "line_search_kernel"]


@_jit
def finite_problem_kernel(A, b, h, g, lo, up):
    """muscles.qp._finite_problem: every entry finite, except ``up``, which may be +inf (not NaN or -inf)."""
    for v in A.ravel():
        if not math.isfinite(v):
            return False
    for arr in (b, h, g, lo):
        for v in arr:
            if not math.isfinite(v):
                return False
    for v in up:
        if math.isnan(v) or v == -np.inf:
            return False
    return True


@_jit
def _sift_down(T, dw, k, m):
    """Restore the min-heap order of T[:m] (payload dw) below position k."""
    while True:
        c = 2 * k + 1
        if c >= m:
            return
        if c + 1 < m and T[c + 1] < T[c]:
            c += 1
        if not T[c] < T[k]:
            return
        T[k], T[c] = T[c], T[k]
        dw[k], dw[c] = dw[c], dw[k]
        k = c


@_jit
def line_search_kernel(xu, c, s, slope, lo, up):
    """muscles.qp.exact_line_search (same breakpoints, order and cumulative sums).

    The breakpoints are taken in increasing order from a binary heap instead of sorted: the walk stops at the
    first one past the maximiser, on subject01 about 6 of 175 (a heap is O(n) to build and O(log n) per
    breakpoint taken; the full sort was 90 % of the dual Newton's time). Breakpoints at equal times may be
    taken in another order than numpy's argsort (their curvature changes then add up in another order).
    """
    n = xu.shape[0]
    T = np.empty(2 * n)
    dw = np.empty(2 * n)
    k0 = 0.0
    m = 0
    for i in range(n):
        t1 = (xu[i] - lo[i]) / c[i]
        t2 = (xu[i] - up[i]) / c[i]
        # np.fmin / np.fmax: nan only where both are nan (c == 0)
        if math.isnan(t1):
            ta = t2
            tb = t2
        elif math.isnan(t2):
            ta = t1
            tb = t1
        else:
            ta = min(t1, t2)
            tb = max(t1, t2)
        w = s[i] * c[i]
        if ta <= 0.0 and tb > 0.0:
            k0 += w
        if ta > 0.0 and ta < np.inf:  # entering time
            T[m] = ta
            dw[m] = w
            m += 1
        if tb > 0.0 and tb < np.inf:  # leaving time
            T[m] = tb
            dw[m] = -w
            m += 1
    if m == 0:
        return slope / k0 if k0 > 0 else np.inf
    for k in range(m // 2 - 1, -1, -1):  # heapify
        _sift_down(T, dw, k, m)
    csum = 0.0  # cumsum(dw in time order); K = csum + k0
    dsum = 0.0  # cumsum(drop); phi' = slope - dsum
    Tprev = 0.0
    Kprev = k0
    phiprev = slope
    for j in range(m):
        Tj = T[0]
        dj = dw[0]
        dsum += (Tj - Tprev) * Kprev
        phi = slope - dsum  # phi'(T_j)
        if phi <= 0.0:
            if j == 0:
                return slope / k0
            return Tprev + phiprev / Kprev
        csum += dj
        Kprev = csum + k0
        Tprev = Tj
        phiprev = phi
        last = m - 1 - j  # pop the minimum
        T[0] = T[last]
        dw[0] = dw[last]
        _sift_down(T, dw, 0, last)
    return Tprev + phiprev / Kprev if Kprev > 0 else np.inf


@_jit
def _cholesky_solve(H, r):
    """Solution of H d = r for a small symmetric H (m x m) by Cholesky (LAPACK dposv's factorisation, in
    plain loops); ``ok`` is False where H is not numerically positive definite (dposv's info != 0)."""
    m = H.shape[0]
    Lc = np.zeros((m, m))
    for j in range(m):
        s = H[j, j]
        for k in range(j):
            s -= Lc[j, k] * Lc[j, k]
        if not s > 0.0:
            return r.copy(), False
        Lc[j, j] = math.sqrt(s)
        for i in range(j + 1, m):
            s = H[i, j]
            for k in range(j):
                s -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = s / Lc[j, j]
    y = np.empty(m)
    for i in range(m):
        s = r[i]
        for k in range(i):
            s -= Lc[i, k] * y[k]
        y[i] = s / Lc[i, i]
    d = np.empty(m)
    for i in range(m - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, m):
            s -= Lc[k, i] * d[k]
        d[i] = s / Lc[i, i]
    return d, True


@_jit
def _columns(A):
    """A (m, n) by columns, its zeros left out: the rows (``rows[ptr[j]:ptr[j + 1]]``, increasing) and values of
    column j's nonzeros. A variable acts on few of the equations (a muscle on its leg's coordinates, a contact on
    the pelvis's and its leg's): the loops below skip the zeros, and sum what is left in the dense loops' order."""
    m, n = A.shape
    ptr = np.empty(n + 1, dtype=np.int64)
    rows = np.empty(m * n, dtype=np.int64)
    vals = np.empty(m * n)
    q = 0
    for j in range(n):
        ptr[j] = q
        for i in range(m):
            if A[i, j] != 0.0:
                rows[q] = i
                vals[q] = A[i, j]
                q += 1
    ptr[n] = q
    return ptr, rows, vals


@_jit
def _dual_point(ptr, rows, vals, hinv, g, lo, up, b, lam, xu, x, r):
    """The Lagrangian's box minimiser at ``lam``: xu = -(g + A^T lam) / h, x = clip(xu, lo, up), r = A x - b
    (filled in place; A by columns, :func:`_columns`)."""
    n = xu.shape[0]
    for i in range(r.shape[0]):
        r[i] = 0.0
    for j in range(n):
        y = 0.0
        for p in range(ptr[j], ptr[j + 1]):
            y += lam[rows[p]] * vals[p]
        xu[j] = -(g[j] + y) * hinv[j]
        x[j] = min(max(xu[j], lo[j]), up[j])
        for p in range(ptr[j], ptr[j + 1]):
            r[rows[p]] += vals[p] * x[j]
    for i in range(r.shape[0]):
        r[i] -= b[i]


@_jit
def _free_set(xu, lo, up, free):
    """Indices (into ``free``, increasing) of the variables strictly inside their bounds; returns their number."""
    nfree = 0
    for j in range(xu.shape[0]):
        if xu[j] > lo[j] and xu[j] < up[j]:
            free[nfree] = j
            nfree += 1
    return nfree


@_jit
def dual_newton_kernel(A, h, g, lo, up, b, lam0, tol, max_iter):
    """muscles.qp.ComponentQP._solve_dual_newton from the start ``lam0`` (the same iteration, stopping rules,
    regularisation and exact line search, :func:`line_search_kernel`); returns x, lambda, converged,
    iterations. The sums run in plain loops (the numpy code's BLAS products may round differently)."""
    m, n = A.shape
    hinv = 1.0 / h
    ptr, rows, vals = _columns(A)
    valh = np.empty(vals.shape[0])  # A h^-1 by columns
    norms = np.zeros(m)
    for j in range(n):
        for p in range(ptr[j], ptr[j + 1]):
            valh[p] = vals[p] * hinv[j]
            norms[rows[p]] += valh[p] * vals[p]
    reg = 0.0
    for i in range(m):
        if i == 0 or norms[i] > reg:
            reg = norms[i]
    reg *= 1e-10
    eps8 = 8.0 * np.finfo(np.float64).eps
    lam = lam0.copy()
    xu = np.empty(n)
    x = np.empty(n)
    r = np.empty(m)
    c = np.empty(n)
    s_ = np.empty(n)
    Hm = np.empty((m, m))
    free = np.empty(n, dtype=np.int64)  # the free variables (lo < xu < up), in increasing order
    noise = np.empty(n)
    _dual_point(ptr, rows, vals, hinv, g, lo, up, b, lam, xu, x, r)
    it = 0
    converged = False
    while True:
        err = 0.0
        for i in range(m):
            err = max(err, abs(r[i]))
        if err <= tol:
            converged = True
            break
        if err <= 1e3 * tol:
            # the residual's rounding floor (see the numpy code)
            nfree = _free_set(xu, lo, up, free)
            for q in range(nfree):
                j = free[q]
                y = abs(g[j])
                for k in range(m):
                    y += abs(lam[k]) * abs(A[k, j])
                noise[q] = y * hinv[j]
            floor = 0.0
            for i in range(m):
                s = 0.0
                for q in range(nfree):
                    s += abs(A[i, free[q]]) * noise[q]
                floor = max(floor, s)
            if err <= eps8 * floor:
                converged = True
                break
        if it >= max_iter:
            break
        it += 1
        nfree = _free_set(xu, lo, up, free)
        for i in range(m):  # H = A_free h^-1 A_free^T: each entry summed over the free variables in order
            for k in range(m):
                Hm[i, k] = 0.0
        for q in range(nfree):
            j = free[q]
            for p in range(ptr[j], ptr[j + 1]):
                i, a = rows[p], valh[p]
                for p2 in range(p, ptr[j + 1]):
                    Hm[i, rows[p2]] += a * vals[p2]
        for i in range(m):
            for k in range(i + 1, m):
                Hm[k, i] = Hm[i, k]
            Hm[i, i] += reg
        d, ok = _cholesky_solve(Hm, r)
        if not ok:
            break  # not positive definite: fall back
        slope = 0.0
        for i in range(m):
            slope += r[i] * d[i]
        for j in range(n):
            y = 0.0
            for p in range(ptr[j], ptr[j + 1]):
                y += d[rows[p]] * vals[p]
            s_[j] = y
            c[j] = y * hinv[j]
        t = line_search_kernel(xu, c, s_, slope, lo, up)
        if not (np.isfinite(t) and t > 0.0):
            break  # no ascent possible: fall back
        for i in range(m):
            lam[i] = lam[i] + t * d[i]
        _dual_point(ptr, rows, vals, hinv, g, lo, up, b, lam, xu, x, r)
    return x, lam, converged, it
