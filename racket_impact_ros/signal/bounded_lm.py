"""The result of the inverse estimate's bounded Levenberg-Marquardt fit (the fit itself is
compiled: ``surrogate_kernel.bounded_lm``), and the covariance from an information matrix with
unconstrained directions. No ROS imports."""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np


class LMResult:
    def __init__(self, x: np.ndarray, success: bool, status: int, nfev: int, cost: float) -> None:
        self.x, self.success, self.status, self.nfev, self.cost = x, success, status, nfev, cost


def invert_info(info: np.ndarray, rcond: float = 1e-10) -> Tuple[np.ndarray, bool, float]:
    """Covariance from an information matrix, scaled to unit diagonal first;
    directions with vanishing information get infinite variance. Returns (covariance,
    singular, condition number of the scaled matrix)."""
    d = np.sqrt(np.clip(np.diag(info), 0.0, None))
    if np.any(d <= 0) or not np.all(np.isfinite(info)):
        cov = np.full(info.shape, np.inf)
        good = d > 0
        if good.any():
            sub = info[np.ix_(good, good)]
            try:
                cs, sing, cond = invert_info(sub, rcond)
                cov[np.ix_(good, good)] = cs
            except Exception:  # noqa: BLE001
                pass
        return cov, True, math.inf
    corr = info / np.outer(d, d)
    w, vec = np.linalg.eigh(corr)
    cond = float(w.max() / w.min()) if w.min() > 0 else math.inf
    singular = w.min() <= rcond * w.max()
    with np.errstate(divide='ignore'):
        inv_w = np.where(w > rcond * w.max(), 1.0 / np.maximum(w, 1e-300), np.inf)
    if singular:
        # variance is infinite along the null directions: any parameter loading on them
        cov_s = np.zeros_like(corr)
        for k in range(w.size):
            outer = np.outer(vec[:, k], vec[:, k])
            if np.isfinite(inv_w[k]):
                cov_s += inv_w[k] * outer
            else:
                cov_s = cov_s + np.where(np.abs(outer) > 1e-12, np.inf, 0.0)
    else:
        cov_s = (vec * inv_w) @ vec.T
    cov = cov_s / np.outer(d, d)
    return cov, bool(singular), cond
