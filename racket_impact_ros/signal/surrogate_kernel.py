"""Compiled inner loop of the inverse estimate: the SVD surrogate evaluated at one
parameter point, one sensor's projected model and Jacobian from it, and the bounded
Levenberg-Marquardt fit over them.

A fit window holds about 70 samples per sensor and the fit evaluates the model some
60 times per impact; in numpy each evaluation is some 40 array operations on arrays
of a few hundred elements, so the interpreter's per-call overhead, not the
arithmetic, set its cost (about 0.15 ms per sensor and evaluation, half of the
estimate's time, on the live node's critical path). These kernels do the same
arithmetic in one pass each, compiled by numba (cached on disk next to this module,
so only the first process after an install compiles them: about 20-25 s, which
``make setup`` pays through ``racket_impact_ros.compile_kernels``).
``sensor_model`` makes one sensor's whole evaluation (speed bracket, location cells,
bands, projection) one compiled call: the Python steps between the kernels had come
to half of an evaluation's 81 us (52 us with it, 2 sensors).

The fit itself is compiled here too (``bounded_lm`` over ``weighted_residuals``): in
Python each iteration's few dozen small array operations and each evaluation's glue
around the sensor models cost more than the models (about 4 of the 5.5 ms an estimate
spent in its fits), so the loop, the residuals and the Jacobian are one call per fit. It
lives in this module because numba's disk cache notices a change to a function's own
file only: a fit cached in another module would keep the old sensor model inlined.
A fit's sensors come as equal-length tuples (one entry per sensor): surrogate gather
table, location coefficients, whether the sensor is split (rigid and modal bands), sample
times (s after the detected onset), baseline basis, data and row weight. The parameter
vector is the estimator's: location (m), speed (m/s), onset shift (s), modal time scale,
pulse-duration scale, per sensor ln gain and ln modal scale, modal location shift (m);
``free`` holds the indices fitted, the others stay at ``base``. ROS-free.

Layout of the surrogate (``racket_impact_ros.signal.surrogate``, ``WaveformSurrogate._finish_tables``):
``gather`` rows are (band, time step k, speed node) with 4R columns [basis_k, dbasis_k, basis_k+1 -
basis_k, dbasis_k+1 - dbasis_k] (R time-basis functions per unit speed, dbasis their
model-time derivative); ``cd`` holds per fine location cell and speed node the basis
coefficients and their location derivatives.
"""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def surrogate_bands(gather: np.ndarray, cd: np.ndarray, cells: np.ndarray, cell_fracs: np.ndarray, node0: int,
                    w: np.ndarray, dw: np.ndarray, v: float, rel: np.ndarray, scales: np.ndarray,
                    t0: float, inv_dt: float, nt: int, nv: int) -> np.ndarray:
    """The surrogate's bands at model times: (N, 4 nb).

    cells, cell_fracs: per band the fine location cell and the position in it (0..1;
    the bands of one sensor may be evaluated at different locations); node0: first of
    the four speed nodes bracketing the speed; w, dw: their cubic Lagrange weights and
    d/du (u = ln v); v: relative speed (m/s); rel: sample times minus the onset shift
    (s); scales: per band its model-time scale (band b's model time is scales[b] * rel).
    Band b's columns 4b .. 4b+3: its response m_b, dm_b/dx, c dw/du (dm_b/dv = that +
    m_b / v) and dm_b/dtau, linear in time between the table's steps (extrapolated
    from the first or last step outside the table)."""
    n_cd = cd.shape[3]
    nb = scales.size
    n = rel.size
    # per band, node and basis function: weights of the value, d/dx, d/du part (all
    # applied to the basis) and of the model-time derivative (applied to dbasis)
    ac = np.empty((nb, 4, n_cd))
    acx = np.empty((nb, 4, n_cd))
    acu = np.empty((nb, 4, n_cd))
    for b in range(nb):
        cell = cells[b]
        fr = cell_fracs[b]
        for node in range(4):
            amp = v * w[node]
            for r in range(n_cd):
                c = cd[cell, node0 + node, 0, r] * (1.0 - fr) + cd[cell + 1, node0 + node, 0, r] * fr
                dc = cd[cell, node0 + node, 1, r] * (1.0 - fr) + cd[cell + 1, node0 + node, 1, r] * fr
                ac[b, node, r] = c * amp
                acx[b, node, r] = dc * amp
                acu[b, node, r] = c * dw[node]
    out = np.empty((n, 4 * nb))
    for b in range(nb):
        for i in range(n):
            tt = (rel[i] * scales[b] - t0) * inv_dt
            k = min(max(int(tt), 0), nt - 2)
            f = tt - k
            row0 = (b * nt + k) * nv + node0
            s0 = s1 = s2 = s3 = 0.0
            for node in range(4):
                row = gather[row0 + node]
                for r in range(n_cd):
                    basis = row[r] + f * row[2 * n_cd + r]
                    s0 += ac[b, node, r] * basis
                    s1 += acx[b, node, r] * basis
                    s2 += acu[b, node, r] * basis
                    s3 += ac[b, node, r] * (row[n_cd + r] + f * row[3 * n_cd + r])
            out[i, 4 * b] = s0
            out[i, 4 * b + 1] = s1
            out[i, 4 * b + 2] = s2
            out[i, 4 * b + 3] = s3
    return out


@njit(cache=True, nogil=True)
def projected_sensor_model(bands: np.ndarray, rel: np.ndarray, scales: np.ndarray, v: float, gain: float,
                           modal_scale: float, q: np.ndarray, n_theta: int, col_gain: int,
                           col_modal: int, col_modal_shift: int) -> tuple:
    """One sensor's model and Jacobian from its ``surrogate_bands``, with the baseline
    basis q (N, nq; orthonormal columns) projected out: (m (N,), jac (N, n_theta)).

    m = gain * (rigid band + modal_scale * modal band) for a split sensor (two bands),
    gain * band for an unsplit one. Jacobian columns: 0..4 location (m), speed (m/s),
    onset shift (s), modal time scale alpha, pulse-duration scale beta; ``col_gain``
    d/d ln gain; ``col_modal`` d/d ln modal_scale and ``col_modal_shift`` d/d(modal
    location shift) (split sensors only, else -1)."""
    n = bands.shape[0]
    split = scales.size == 2
    y = np.zeros((n, 8))    # m, dm/dx, dm/dv, dm/dshift, dm/dalpha, dm/dbeta, modal band's m and d/dx
    for i in range(n):
        for b in range(scales.size):
            weight = modal_scale if b == 1 else 1.0
            m_b = bands[i, 4 * b]
            y[i, 0] += weight * m_b
            y[i, 1] += weight * bands[i, 4 * b + 1]
            y[i, 2] += weight * (bands[i, 4 * b + 2] + m_b / v)
            y[i, 3] -= weight * scales[b] * bands[i, 4 * b + 3]
        if split:
            y[i, 4] = modal_scale * rel[i] * bands[i, 7]   # modal time scale: modal band
            y[i, 5] = rel[i] * bands[i, 3]                 # pulse duration: rigid band
            y[i, 6] = bands[i, 4]
            y[i, 7] = bands[i, 5]
        else:
            y[i, 4] = rel[i] * bands[i, 3]                 # one band: the whole response's time scale
    for c in range(8):
        for j in range(q.shape[1]):
            dot = 0.0
            for i in range(n):
                dot += q[i, j] * y[i, c]
            for i in range(n):
                y[i, c] -= dot * q[i, j]
    m = gain * y[:, 0]
    jac = np.zeros((n, n_theta))
    for i in range(n):
        for c in range(5):
            jac[i, c] = gain * y[i, c + 1]
        jac[i, col_gain] = m[i]
        if col_modal >= 0:
            jac[i, col_modal] = gain * modal_scale * y[i, 6]
        if col_modal_shift >= 0:
            jac[i, col_modal_shift] = gain * modal_scale * y[i, 7]
    return m, jac


@njit(cache=True, nogil=True)
def _bracket(u_nodes: np.ndarray, lag_den: np.ndarray, u: float):
    """First of the four speed nodes around u = ln v, their cubic Lagrange weights and d/du."""
    i = np.searchsorted(u_nodes, u) - 1          # side='left', as bisect.bisect_left
    i0 = min(max(i - 1, 0), u_nodes.size - 4)
    d0, d1, d2, d3 = u - u_nodes[i0], u - u_nodes[i0 + 1], u - u_nodes[i0 + 2], u - u_nodes[i0 + 3]
    k0, k1, k2, k3 = lag_den[i0, 0], lag_den[i0, 1], lag_den[i0, 2], lag_den[i0, 3]
    w = np.array([d1 * d2 * d3 * k0, d0 * d2 * d3 * k1, d0 * d1 * d3 * k2, d0 * d1 * d2 * k3])
    dw = np.array([(d2 * d3 + d1 * d3 + d1 * d2) * k0, (d2 * d3 + d0 * d3 + d0 * d2) * k1,
                   (d1 * d3 + d0 * d3 + d0 * d1) * k2, (d1 * d2 + d0 * d2 + d0 * d1) * k3])
    return i0, w, dw


@njit(cache=True, nogil=True)
def _location_cell(x: float, x0: float, dx: float, n_cells: int):
    """The fine location cell of x (m) and the position in it (0..1, beyond on the ends)."""
    fx = (x - x0) / dx
    j = min(max(int(math.floor(fx)), 0), n_cells - 2)
    return j, fx - j


@njit(cache=True, nogil=True)
def sensor_bands(gather: np.ndarray, cd: np.ndarray, split: bool, u_nodes: np.ndarray, lag_den: np.ndarray,
                 x0: float, dx: float, n_cells: int, t0: float, inv_dt: float, nt: int, t: np.ndarray,
                 x: float, v: float, shift: float, alpha: float, beta: float, modal_shift: float) -> tuple:
    """One sensor's surrogate bands at a hit at x (m) with relative speed v (m/s), times t (s
    after the detected onset): the speed bracket (cubic Lagrange over the nodes ``u_nodes`` =
    ln v, denominators ``lag_den`` per bracket start) and location cells (fine table from
    x0, step dx, ``n_cells`` cells), then ``surrogate_bands``: a split sensor's rigid band at
    model time beta (t - shift) and its modal band at alpha (t - shift) for a hit at
    x + modal_shift; otherwise one band at alpha (t - shift). Returns (bands, t - shift,
    the bands' time scales)."""
    i0, w, dw = _bracket(u_nodes, lag_den, math.log(v))
    j, fr = _location_cell(x, x0, dx, n_cells)
    rel = t - shift
    if split:
        jm, frm = _location_cell(x + modal_shift, x0, dx, n_cells)
        scales = np.array([beta, alpha])
        cells = np.array([j, jm])
        fracs = np.array([fr, frm])
    else:
        scales = np.array([alpha])
        cells = np.array([j])
        fracs = np.array([fr])
    return surrogate_bands(gather, cd, cells, fracs, i0, w, dw, v, rel, scales, t0, inv_dt, nt, u_nodes.size), \
        rel, scales


@njit(cache=True, nogil=True)
def sensor_model(gather: np.ndarray, cd: np.ndarray, split: bool, u_nodes: np.ndarray, lag_den: np.ndarray,
                 x0: float, dx: float, n_cells: int, t0: float, inv_dt: float, nt: int,
                 t: np.ndarray, q: np.ndarray, theta: np.ndarray, s: int, fit_modal_shift: bool) -> tuple:
    """Sensor ``s``'s projected model and Jacobian at the estimator's parameter vector
    ``theta`` (6 + 2 ns entries for ns sensors, layout in the module docstring), in one
    compiled call: ``sensor_bands`` and ``projected_sensor_model`` of them, with the gain
    exp(theta[5 + s]) and, for a split sensor, the modal scale exp(theta[5 + ns + s]) and
    the modal location shift (its Jacobian column only when ``fit_modal_shift``)."""
    ns = (theta.size - 6) // 2
    modal_scale = math.exp(theta[5 + ns + s]) if split else 1.0
    bands, rel, scales = sensor_bands(gather, cd, split, u_nodes, lag_den, x0, dx, n_cells, t0, inv_dt, nt, t,
                                      theta[0], theta[1], theta[2], theta[3], theta[4], theta[5 + 2 * ns])
    return projected_sensor_model(bands, rel, scales, theta[1], math.exp(theta[5 + s]), modal_scale, q, theta.size,
                                  5 + s, 5 + ns + s if split else -1, 5 + 2 * ns if split and fit_modal_shift else -1)


#: Status codes of ``bounded_lm`` (as scipy.optimize.least_squares): small gradient, small
#: decrease, small step, iteration limit, no decrease possible.
SMALL_GRADIENT, SMALL_DECREASE, SMALL_STEP, ITERATION_LIMIT, NO_DECREASE = 1, 2, 3, 0, -1


@njit(cache=True, nogil=True)
def weighted_residuals(phi: np.ndarray, base: np.ndarray, free: np.ndarray, gathers: Tuple[np.ndarray, ...],
                       cds: Tuple[np.ndarray, ...], splits: np.ndarray, ts: Tuple[np.ndarray, ...],
                       qs: Tuple[np.ndarray, ...], ys: Tuple[np.ndarray, ...], wts: np.ndarray, u_nodes: np.ndarray,
                       lag_den: np.ndarray, x0: float, dx: float, n_cells: int, t0: float, inv_dt: float, nt: int,
                       fit_modal_shift: bool, pidx: np.ndarray, pmean: np.ndarray, psig: np.ndarray,
                       pjac: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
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
        m, j = sensor_model(gathers[s], cds[s], splits[s], u_nodes, lag_den, x0, dx, n_cells, t0, inv_dt, nt,
                            ts[s], qs[s], theta, s, fit_modal_shift)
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
def bounded_lm(x_start: np.ndarray, lb: np.ndarray, ub: np.ndarray, scale: np.ndarray, xtol: float, ftol: float,
               max_iter: int, atol: float, base: np.ndarray, free: np.ndarray, gathers: Tuple[np.ndarray, ...],
               cds: Tuple[np.ndarray, ...], splits: np.ndarray, ts: Tuple[np.ndarray, ...],
               qs: Tuple[np.ndarray, ...], ys: Tuple[np.ndarray, ...], wts: np.ndarray, u_nodes: np.ndarray,
               lag_den: np.ndarray, x0: float, dx: float, n_cells: int, t0: float, inv_dt: float, nt: int,
               fit_modal_shift: bool, pidx: np.ndarray, pmean: np.ndarray, psig: np.ndarray,
               pjac: np.ndarray) -> Tuple[np.ndarray, int, int, float]:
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
