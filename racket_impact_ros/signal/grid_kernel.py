"""Compiled start grid of the inverse estimate: the profiled-amplitude moments of one
sensor over every (speed node, time scale, onset shift, grid location).

``ImpactEstimator._grid`` scores a few thousand start points before the fit (10 speed
nodes x 2 time scales x 11 shifts x 36 locations on the default racket). In numpy that
was one gather of the surrogate's time basis at every scaled, shifted sample time and
a chain of batched products over arrays of a few thousand elements, about 1 ms per
sensor of interpreter and temporary-array overhead for some 0.4 M multiply-adds. This
kernel does the same arithmetic in one pass, without the temporaries. ROS-free; cached
on disk by numba (``racket_impact_ros.compile_kernels`` compiles it at install).
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, fastmath=True)
def grid_moments(table: np.ndarray, ct: np.ndarray, cct: np.ndarray, t: np.ndarray,
                 y: np.ndarray, q: np.ndarray, w: float, alphas: np.ndarray, shifts: np.ndarray,
                 t0: float, inv_dt: float, nt: int, num: np.ndarray, den: np.ndarray) -> None:
    """Add one sensor's weighted moments to ``num`` and ``den`` (nv, na, ns, ng), in place.

    The model at speed node v, time scale alpha, onset shift s and grid location g is
    m(t) = sum_r c[v, g, r] B_v,r(alpha (t - s)), B the time basis (per unit speed)
    linear between the table's steps (``table``: (nt, nv, 2R), per step and speed node the
    basis at the step and its forward difference; times outside the table extrapolate
    from the first or last step). With the baseline basis q (N, nb, orthonormal)
    projected out of the model and the data y (N,), already projected, the amplitude that minimises |y - a m|^2 is
    num / den with num = <m, y> and den = |m - q q^T m|^2; ``w`` (1/sigma^2) weights
    the sensor. ct: (nv, R, ng) the coefficients c transposed; cct: (nv, R (R + 1) / 2,
    ng) the products c_r c_r' for r <= r' (row-major upper triangle), the off-diagonal
    ones doubled (``packed_outer``); t: (N,) sample times (s after the detected onset);
    t0 (s) and inv_dt (1/s): the basis's first model time and inverse step; nt: its
    steps. fastmath: the sums may be reordered (vectorised); the result agrees with the
    ordered sums to rounding."""
    _, nv, rank2 = table.shape
    rank = rank2 // 2
    n = t.size
    nb = q.shape[1]
    ng = ct.shape[2]
    npair = rank * (rank + 1) // 2
    qt = np.ascontiguousarray(q.T)
    k = np.empty(n, np.intp)
    f = np.empty(n)
    basis = np.empty((nv, rank, n))
    qy = np.empty(rank)
    bq = np.empty((rank, nb))
    gram = np.empty(npair)
    sn_g = np.empty(ng)
    sd_g = np.empty(ng)
    for ia in range(alphas.size):
        for js in range(shifts.size):
            for i in range(n):
                tt = (alphas[ia] * (t[i] - shifts[js]) - t0) * inv_dt
                ki = min(max(int(tt), 0), nt - 2)
                k[i] = ki
                f[i] = tt - ki
            for i in range(n):
                row = table[k[i]]
                for v in range(nv):
                    for r in range(rank):
                        basis[v, r, i] = row[v, r] + row[v, rank + r] * f[i]
            for v in range(nv):
                bv = basis[v]
                for r in range(rank):
                    acc = 0.0
                    for i in range(n):
                        acc += bv[r, i] * y[i]
                    qy[r] = acc
                    for j in range(nb):
                        acc = 0.0
                        for i in range(n):
                            acc += bv[r, i] * qt[j, i]
                        bq[r, j] = acc
                pair = 0
                for r in range(rank):
                    for r2 in range(r, rank):
                        acc = 0.0
                        for i in range(n):
                            acc += bv[r, i] * bv[r2, i]
                        for j in range(nb):
                            acc -= bq[r, j] * bq[r2, j]
                        gram[pair] = acc
                        pair += 1
                for g in range(ng):
                    sn_g[g] = 0.0
                    sd_g[g] = 0.0
                for r in range(rank):
                    for g in range(ng):
                        sn_g[g] += qy[r] * ct[v, r, g]
                for pp in range(npair):
                    for g in range(ng):
                        sd_g[g] += gram[pp] * cct[v, pp, g]
                for g in range(ng):
                    num[v, ia, js, g] += w * sn_g[g]
                    den[v, ia, js, g] += w * sd_g[g]


def packed_outer(c: np.ndarray) -> np.ndarray:
    """(..., R) coefficients -> (..., R (R + 1) / 2) products c_r c_r' for r <= r' (row-major
    upper triangle), the off-diagonal ones doubled: sum over the pairs of these times the
    packed symmetric Gram matrix is c^T G c."""
    rank = c.shape[-1]
    i, j = np.triu_indices(rank)
    return c[..., i] * c[..., j] * np.where(i == j, 1.0, 2.0)
