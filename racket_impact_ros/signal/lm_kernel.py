"""Compiled bounded Levenberg-Marquardt of the inverse estimate over the surrogate's
sensor models (``surrogate_kernel.sensor_model``), and its weighted residuals. ROS-free.

A fit has a handful of free parameters and about 70 samples per sensor; in Python each
iteration's few dozen small array operations and each evaluation's glue around the
compiled sensor models cost more than the models themselves (about 4 of the 5.5 ms an
estimate spent in its fits). Here the loop, the residuals and the Jacobian are one
compiled call per fit (cached on disk next to this module, like the surrogate kernels).

A fit's sensors come as equal-length tuples (one entry per sensor): surrogate gather
table, location coefficients, whether the sensor is split (rigid and modal bands), sample
times (s after the detected onset), baseline basis, data and row weight. The parameter
vector is the estimator's: location (m), speed (m/s), onset shift (s), modal time scale,
pulse-duration scale, per sensor ln gain and ln modal scale, modal location shift (m);
``free`` holds the indices fitted, the others stay at ``base``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from racket_impact_ros.signal.surrogate_kernel import sensor_model

#: Status codes of ``bounded_lm`` (as scipy.optimize.least_squares): small gradient, small
#: decrease, small step, iteration limit, no decrease possible.
SMALL_GRADIENT, SMALL_DECREASE, SMALL_STEP, ITERATION_LIMIT, NO_DECREASE = 1, 2, 3, 0, -1


@njit(cache=True, nogil=True)
def weighted_residuals(phi, base, free, gathers, cds, splits, ts, qs, ys, wts, u_nodes, lag_den, x0, dx,
                       n_cells, t0, inv_dt, nt, fit_modal_shift, pidx, pmean, psig, pjac):
    """Weighted residuals (data rows (y - model) w per sensor, then one row per nuisance prior,
    (theta_k - mean_k) / sigma_k) and their Jacobian over the free parameters, at the free
    parameters ``phi``; also the full parameter vector."""
    theta = base.copy()
    nfree = free.size
    for k in range(nfree):
        theta[free[k]] = phi[k]
    ns = len(ts)
    n_rows = pidx.size
    for s in range(ns):
        n_rows += ts[s].size
    res = np.empty(n_rows)
    jac = np.empty((n_rows, nfree))
    row = 0
    for s in range(ns):
        split = splits[s]
        modal_scale = math.exp(theta[5 + ns + s]) if split else 1.0
        m, j = sensor_model(gathers[s], cds[s], split, u_nodes, lag_den, x0, dx, n_cells, t0, inv_dt, nt,
                            ts[s], qs[s], theta[0], theta[1], theta[2], theta[3], theta[4], theta[5 + 2 * ns],
                            math.exp(theta[5 + s]), modal_scale, theta.size, 5 + s, 5 + ns + s if split else -1,
                            5 + 2 * ns if split and fit_modal_shift else -1)
        w = wts[s]
        y = ys[s]
        for i in range(m.size):
            res[row + i] = (y[i] - m[i]) * w
            for k in range(nfree):
                jac[row + i, k] = j[i, free[k]] * (-w)
        row += m.size
    for r in range(pidx.size):
        res[row + r] = (theta[pidx[r]] - pmean[r]) / psig[r]
        for k in range(nfree):
            jac[row + r, k] = pjac[r, k]
    return res, jac, theta


@njit(cache=True, nogil=True)
def _damped_step(Aa, ga, dA, lam):
    """The LM step -(A + lam diag(dA))^-1 g; ok False when the matrix is singular."""
    n = ga.size
    M = Aa.copy()
    for k in range(n):
        M[k, k] += lam * dA[k]
    try:
        return -np.linalg.solve(M, ga), True
    except Exception:  # noqa: BLE001 - singular: the caller raises the damping
        return np.zeros(n), False


@njit(cache=True, nogil=True)
def bounded_lm(x_start, lb, ub, scale, xtol, ftol, max_iter, atol, base, free, gathers, cds, splits, ts, qs, ys,
               wts, u_nodes, lag_den, x0, dx, n_cells, t0, inv_dt, nt, fit_modal_shift, pidx, pmean, psig, pjac):
    """Levenberg-Marquardt on scaled variables with the steps clipped to the box [lb, ub] of
    the free parameters, minimising r.r of ``weighted_residuals``. Variables held on a bound
    by the gradient stay out of the step. Converged (SMALL_DECREASE) when an accepted step
    lowers the cost by less than max(ftol cost, atol), or when a near-Gauss-Newton step
    (damping <= 1e-3) predicts less than that: with the residuals in sigma units ``atol``
    is in chi^2 units. Returns (x, status, evaluations, cost r.r)."""
    x = np.minimum(np.maximum(x_start, lb), ub)
    r, J, _ = weighted_residuals(x, base, free, gathers, cds, splits, ts, qs, ys, wts, u_nodes, lag_den, x0, dx,
                                 n_cells, t0, inv_dt, nt, fit_modal_shift, pidx, pmean, psig, pjac)
    cost = np.dot(r, r)
    lam = 1e-3
    nfev = 1
    status = ITERATION_LIMIT
    span = ub - lb
    lb_tol = lb + 1e-10 * span
    ub_tol = ub - 1e-10 * span
    n = x.size
    for _ in range(max_iter):
        Js = J * scale
        A = Js.T @ Js
        g = Js.T @ r
        if np.max(np.abs(g)) <= 1e-12 * max(cost, 1e-300):
            status = SMALL_GRADIENT
            break
        act = ~(((x <= lb_tol) & (g > 0)) | ((x >= ub_tol) & (g < 0)))
        idx = np.nonzero(act)[0]
        if idx.size == 0:
            status = SMALL_GRADIENT
            break
        Aa = A[idx][:, idx]
        ga = g[idx]
        dA = np.diag(Aa).copy()
        for k in range(dA.size):
            if dA[k] <= 0:
                dA[k] = 1e-12
        tol = max(ftol * cost, atol)
        accepted = False
        converged = False
        xn, rn, Jn, cn = x, r, J, cost
        while lam < 1e10:
            sa, ok = _damped_step(Aa, ga, dA, lam)
            if not ok:
                lam *= 10.0
                continue
            if lam <= 1e-3 and -(2.0 * np.dot(ga, sa) + np.dot(sa, Aa @ sa)) < tol:
                converged = True
                break
            step = np.zeros(n)
            step[idx] = sa
            xn = np.minimum(np.maximum(x + step * scale, lb), ub)
            rn, Jn, _ = weighted_residuals(xn, base, free, gathers, cds, splits, ts, qs, ys, wts, u_nodes, lag_den,
                                           x0, dx, n_cells, t0, inv_dt, nt, fit_modal_shift, pidx, pmean, psig, pjac)
            nfev += 1
            cn = np.dot(rn, rn)
            if np.isfinite(cn) and cn < cost:
                accepted = True
                break
            lam *= 4.0
        if converged:
            status = SMALL_DECREASE
            break
        if not accepted:
            status = NO_DECREASE if nfev < 3 else SMALL_DECREASE
            break
        dxs = np.abs((xn - x) / scale)
        drop = cost - cn
        x, r, J, cost = xn, rn, Jn, cn
        lam = max(lam / 4.0, 1e-9)
        if drop < tol:
            status = SMALL_DECREASE
            break
        if np.max(dxs) < xtol * (1.0 + np.max(np.abs(x / scale))):
            status = SMALL_STEP
            break
    return x, status, nfev, cost
