"""Complex exponentials e^{s t} of several rates over a time axis (pure numpy).

The closed-form responses (modal vibration, tissue filter) are sums of terms
c e^{s t} over 0.1 s at 20 kHz: the complex exponential of every rate at every
sample is most of a prediction's cost. On a uniform time axis (what the
predictor and the surrogate tabulation use) e^{s t_k} = e^{s t_0} (e^{s dt})^k,
so one exponential per rate and a running product give the same numbers to
rounding (the product's rounding, and that of the step dt = t_1 - t_0, grow by
about one unit in the last place per step: below 1e-11 relative after 2000 steps
of a 5 kHz mode, for rates with Re s <= 0 as every damped mode and tissue pole
has) at a fraction of the cost. The step is the first interval, so an axis and
its prefix give the same numbers bit for bit (the peak search of a shorter
prediction horizon sees the same samples).
"""
from __future__ import annotations

import numpy as np

#: Shortest time axis (samples) worth the uniformity check.
_MIN_RECURRENCE_SAMPLES = 32
#: Largest deviation of a time from the uniform axis through its ends, in units of the step,
#: for the recurrence to be used (``np.arange(n) / fs`` deviates by about 1e-13 of a step).
_UNIFORM_TOLERANCE = 1e-9


def uniform_step_s(t_s: np.ndarray) -> float:
    """The step (s) of a uniform, increasing time axis t_s (s), or 0.0 when t_s is not one."""
    n = t_s.size
    if n < _MIN_RECURRENCE_SAMPLES:
        return 0.0
    # the first step, not the mean one: the same axis prefix gives the same step (and the same
    # exponentials) whatever the axis length
    dt = float(t_s[1] - t_s[0])
    if not dt > 0.0:
        return 0.0
    deviation = np.abs(t_s - (t_s[0] + dt * np.arange(n)))
    return dt if float(deviation.max()) <= _UNIFORM_TOLERANCE * dt else 0.0


def exp_outer(rates: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """e^{rates_i t_k}: (R, N) complex for complex rates (R,) (1/s, Re <= 0 for the
    recurrence's accuracy bound) and times t_s (N,) (s)."""
    s = np.asarray(rates, dtype=complex).reshape(-1)
    t = np.asarray(t_s, dtype=float).reshape(-1)
    dt = uniform_step_s(t)
    if dt == 0.0 or np.any(s.real > 0.0):
        return np.exp(s[:, None] * t[None, :])
    factors = np.empty((s.size, t.size), dtype=complex)
    factors[:, 0] = np.exp(s * t[0])
    factors[:, 1:] = np.exp(s * dt)[:, None]
    return np.cumprod(factors, axis=1)


def causal_exp_outer(rates: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """e^{rates_i max(t_k, 0)}: as ``exp_outer`` with the time held at 0 before t = 0
    (a response that starts at t = 0); t_s (s) in any order."""
    t = np.asarray(t_s, dtype=float).reshape(-1)
    start = int(np.searchsorted(t, 0.0))
    if np.any(t[:start] >= 0.0) or np.any(t[start:] < 0.0):   # not increasing through 0
        return exp_outer(rates, np.maximum(t, 0.0))
    if start == 0:
        return exp_outer(rates, t)
    out = np.ones((np.size(rates), t.size), dtype=complex)
    out[:, start:] = exp_outer(rates, t[start:])
    return out
