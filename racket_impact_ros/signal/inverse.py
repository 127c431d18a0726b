"""Inverse estimate of the impact location and the relative incoming speed
from the measured shock-axis waveforms at the grip and the wrist.

Pure numpy/scipy, no ROS imports. The forward model is any callable
``forward(location_m, relative_speed_mps, t_s) -> {sensor: array}`` returning
the shock-axis (z, face normal, positive along the impact force)
acceleration in m/s^2 at times ``t_s`` after contact start (zero before it),
e.g. ``racket_impact_ros.model.predictor.Predictor.waveforms``; nothing here
depends on the predictor's internals (``make_estimator`` is a convenience).

What carries the information
----------------------------
* location: the rigid-body part's size and sign at each sensor (the grip
  sensor lies beyond the system centre of mass, the wrist before it, so their
  ratio moves with the distance to the centre of percussion) and the modal
  amplitudes relative to the rigid part (phi_k(x_j) vanishes at the nodes);
* speed: the overall amplitude (roughly proportional to v) and the pulse
  duration T_c(v);
* onset: the detector's contact-start estimate has an error, fitted as a
  small shift (default +-1 ms).

Robustness to a real racket (velocity domain, nuisance parameters)
------------------------------------------------------------------
A real hand-held racket is not the forward model: its first mode sits
~10 % lower, its hand-held damping and modal amplitudes at the handle differ
(the grip moves the handle node by centimetres), the contact pulse differs
by several %, a skin-mounted wrist sensor has an uncertain transmissibility
and the detector's onset is off by up to ~1 ms. Fitting the acceleration
waveform sample against sample then fails: the ringing's phase slips by
~1 rad within 20 ms and the fit shrinks the modal amplitude by moving the
location to the first mode's node, while the speed follows the wrong
amplitude. Hence, by default:

* **velocity domain** (``domain='velocity'``): data and model are integrated
  (after the pre-onset acceleration level -- swing, gravity, bias -- is
  removed from the data) and compared as velocity. The rigid-body part is
  then a step of height J * (1/M + a X / I) with J = (1 + e) m_eff v the
  impulse, which the mass properties fix well; the modes are weighted 1/omega
  less than in acceleration. The baseline is a low-order polynomial
  (``baseline_degree``, default linear); cosines would absorb the step.
* **nuisance parameters with priors** (profiled in the same least squares;
  their uncertainty enters the reported covariance): a modal time scale
  ``alpha`` (prior sigma ``time_scale_prior_sigma``: modal periods and decay
  of the hand-held frame; at most ``max_time_scale_above`` above 1, i.e. the
  held frame ringing at most 5 % faster than the free one, since a hand
  lowers the frequencies), a pulse-duration scale ``beta``
  (``contact_time_prior_sigma``), a gain per sensor (ln-normal,
  ``gain_prior_sigma``: grip 5 %, wrist 50 %) and a modal-amplitude scale per
  sensor whose rigid-body part is known (``modal_scale_prior_sigma``; grip
  only by default), and a shift of the impact location seen by the modal
  part of the split sensors (``modal_location_shift_prior_sigma_m``, 35 mm):
  the model's modal part at x + delta, its rigid part at x. Held, the
  frame's mode shapes are not the free-free ones (the paper notes that the
  hand moves the handle node; the face node moves too), the model's own
  free-free shapes are a uniform beam's fitted to the racket's mass
  properties and frequencies, not the frame's, and the grip's modal
  amplitude changes sign at the face node, so a node off by a few
  centimetres would otherwise move the location estimate by as much. The
  rigid-body parts (the grip's velocity step, the wrist on its joint) fix
  x; the modal part is allowed its own location within a few centimetres
  (on simulated hand-held sessions, with the time scale bound below:
  location RMS 15.8-16.3 mm with 15 mm, 10.2-11.7 mm with 35 mm over four
  sets of seeds, speed RMS 5.1-5.3 -> 4.5-5.1 %). The rigid/modal split needs ``rigid_forward``; 'auto'
  takes it from a Kawazoe predictor's public ``shock_state`` and
  ``rigid_accel_per_force`` (``rigid_part_of``). The fitted values are in
  ``Estimate.nuisance``; a value beyond 2.5 prior sigmas is flagged
  ``<name>_off_prior:<sensor>``.
* **saturation**: samples on the window's extreme value, reached at least
  ``saturation_run`` times, are clipped (``saturated:<sensor>``); they are
  masked like missing samples and, in the velocity domain, each masked run
  is followed by a free velocity step (the area it hides).
* **sensor consistency**: each sensor is refitted alone from the joint
  solution (one weighted fit with the joint fit's weights for that sensor,
  at most ``consistency_max_iter`` iterations); disagreement beyond their
  own sigmas is added to the variances and flagged ``inconsistent_sensors``.

Known weakness: mismatch that these nuisances cannot absorb (modes shifted
by different factors, a contact spectrum exciting the modes differently, a
wrist whose low-frequency response differs in sign from the rigid-body
model) biases the *location* by centimetres with a sigma that does not
cover it; the speed, resting on the impulse, stays within a few %.
``domain='acceleration'`` with the nuisances off (gain priors 0,
``max_time_scale_deviation=0``) is the original sample-against-sample fit.

Method (and why)
----------------
1. **Surrogate of the forward model, built once in the constructor**
   (``racket_impact_ros.signal.surrogate.WaveformSurrogate``, which also
   holds the on-disk cache). The live budget (< 10 ms per estimate) does not
   allow the hundreds of forward calls a grid search plus a least-squares
   fit need, so the forward model is tabulated on (location, speed) nodes
   and compressed by an SVD per speed node and sensor (loss-free for a
   modal model: rigid part + one term per mode), on a master time axis that
   spans the fit window stretched by the largest time scale plus the onset
   shift. Its error against the forward model over the fit window is
   measured in the constructor at off-node points (``surrogate_error``,
   relative RMS). ``cache_key`` (a JSON-able description of the forward
   model; ``make_estimator`` derives it from the predictor's
   racket/ball/strings/arm/layout dataclasses, see ``predictor_cache_key``),
   ``cache`` and ``cache_dir`` go to the surrogate; ``cache_status`` and
   ``cache_path`` report it.
2. **Same processing for data and model.** Both go through the same
   zero-phase Butterworth low-pass (``lowpass_hz``, default 1 kHz: keeps the
   rigid pulse and the first frame modes, removes the sensor's own bandwidth
   and the high-order modes in which a modal model and a real frame differ
   most). Swing acceleration (< 30 Hz), gravity and bias are removed by
   projecting both data and model off a low-order cosine (DCT) baseline
   spanning the fit window up to ``baseline_hz`` (variable projection: the
   same as fitting the baseline's coefficients jointly, without the extra
   parameters). The data are then decimated to about ``analysis_rate_hz``
   (the model is evaluated at exactly the retained sample times, so there is
   no aliasing question: the comparison is sample against sample).
3. **Window**: from ``window_pre_s`` before the detected onset to
   ``window_post_s`` after it (default -8 ms .. +20 ms): the rigid pulse
   lasts ~5 ms, the first mode's amplitude needs a few cycles (138 Hz:
   ~3 in 20 ms); later samples add mostly the model's mismatch: a 3 %
   frequency error accumulates 0.5 rad of phase in 20 ms, and the hand-held
   damping is uncertain to tens of %. (bench/bench_inverse.py's mismatched
   set: 13 mm / 10 % RMS with 30 ms, 11 mm / 6 % with 15 ms.)
   Samples later than ``input_post_s_at(fs)`` = ``window_post_s`` + the
   low-pass filter's edge (1.5 / f_c, f_c = min(``lowpass_hz``, 0.45 fs)) +
   one sample period + ``input_margin_s`` (default 0.5 ms, slack for stamp
   jitter; 2 ms gave the same estimates within 1e-8 m) are cut off before
   anything else: 22.1 ms after the onset at 20 kHz, 29.2 ms at 500 Hz. An
   estimate reads nothing past that time and can start as soon as the data
   reach it (the live node does, while the detector's longer window is still
   filling).
4. **Weights**: each sensor's residuals are divided by sigma_s sqrt(tau_s).
   The grid (5.) uses sigma_s^2 = noise_s^2 + (``mismatch_fraction`` * rms of
   its signal)^2, noise_s from the pre-onset samples. The fit starts from
   sigma_s = the sensor's residual rms at the grid's best point (floored at
   its noise) and tau_s its residual correlation time there: the real
   mismatch is often several times ``mismatch_fraction``, and weights that
   much too large let the nuisances wander in the first pass. That first
   pass is capped at ``first_pass_max_iter`` iterations; then sigma_s and
   tau_s are reset to the residuals' and the fit repeated (feasible weighted
   least squares): a sensor that the model fits worse counts less. The
   second fit is skipped when no weight moved by more than
   ``reweight_ratio`` and the first pass converged (the covariance below uses
   the raw residuals, not the weights, so it is unaffected).
5. **Initialisation on a grid** over location x speed node x shift. For each
   grid point the common amplitude is profiled out in closed form (so the
   speed nodes need not be dense), using inner products computed in the
   SVD's reduced space: the grid costs a few array operations per speed
   node, not one model evaluation per point. The tables are per unit speed,
   so the profiled amplitude is the start speed (clipped to the bounds).
6. **Fit**: a bounded Levenberg-Marquardt (``surrogate_kernel.bounded_lm``) over
   (location, speed, shift and the nuisances) with the analytic Jacobian of
   the surrogate, each evaluation giving the residuals and the Jacobian
   together. The whole fit is one compiled call (numba): the loop, the
   weighted residuals and each sensor's surrogate, Jacobian and baseline
   projection (``surrogate_kernel.sensor_model``); in numpy an evaluation
   was some 40 calls on arrays of a few hundred elements and the loop a few
   dozen more per iteration, whose overhead was most of the estimate's time
   (12.0 ms median offline with the compiled sensor models alone, 8.7 ms
   with the compiled fit, the same estimates to 1e-15). The
   residuals are in sigma units, so the cost is a chi^2: the fit stops when a
   step lowers it by less than ``chi2_tol`` (default 0.01; a remaining
   decrease that small moves no parameter by a noticeable part of its
   sigma), or a near-Gauss-Newton step predicts less, besides ``ftol`` /
   ``xtol``.
7. **Uncertainty**: cov = (sum_s J_s^T J_s / (s_s^2 tau_s))^-1 with s_s^2 the
   sensor's whitened residual variance (dof-corrected for the baseline and
   the three parameters) and tau_s its integrated residual autocorrelation
   time in samples (1 + 2 sum of the initial positive autocorrelations): the
   residuals are low-passed and contain model mismatch, so they are far from
   independent; dividing by tau_s is the effective-sample-size inflation.
   Plus a model-error floor: a fully correlated error of
   max(``model_error_fraction``, 3 x ``surrogate_error``) times the model's
   rms per sensor (variance N e^2 per effective sample), covering the
   surrogate's interpolation and sub-percent differences such as an
   unmodelled sensor bandwidth. Directions the data do not constrain get
   infinite variance (eigen-decomposition of the information matrix).
   This covers noise and the *random-looking* part of the mismatch, not a
   systematic bias of the forward model: see ``relative_residual``.
8. **Multimodality**: the grid's location profile (best cost per location)
   is searched for a second local minimum at least
   ``ambiguity_separation_m`` from the best; if competitive, it is refined
   too, with the best solution's final weights (one fit, so that the two
   costs compare directly; reweighted only if it wins). If the two refined
   costs differ by less than ``ambiguity_chi2`` (in tau-inflated chi^2
   units), the result is flagged ``multimodal`` and the runner-up is listed
   in ``alternatives``; the better one is reported.

Flags (``Estimate.flags``; the caller's ``flags`` are passed through first):
``at_bound`` (location or speed on a bound), ``shift_at_bound``,
``ill_conditioned`` (a parameter unconstrained, near-degenerate, or its sigma
from the fit alone a large part of its range, or a wide sigma with a parameter at
its bound: no prediction), ``wide_uncertainty`` (the fit alone is well
conditioned and nothing is at a bound, but with the consistency check's
systematic term the location sigma exceeds a quarter of the location range or
the speed sigma a quarter of the speed: the estimate stands, with that sigma;
``conditioning_flag``), ``multimodal``, ``low_sample_rate`` (a sensor
below ``min_sample_rate_hz`` or too slow for the common low-pass),
``short_window`` (a window ends before ``window_post_s``), ``nan_samples``,
``missing_sensor:<name>`` / ``unusable_sensor:<name>``, ``unsorted_times``,
``not_converged``, ``high_residual`` and ``high_residual:<s>`` (the model explains
less than 1 - ``high_residual_fraction`` of sensor s's signal), ``low_snr``,
``insufficient_data`` (nothing to fit: all numbers NaN), ``saturated:<s>``,
``gain_off_prior:<s>`` / ``modal_scale_off_prior:<s>``, ``modal_location_shift_off_prior``,
``inconsistent_sensors``. ``residual_rms_mps2`` is in the fit's domain (m/s
in the velocity domain).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from scipy import signal as sps

from racket_impact_ros.signal.bounded_lm import LMResult, invert_info
from racket_impact_ros.signal.estimate import Estimate, nan_estimate
from racket_impact_ros.signal.grid_kernel import grid_moments, packed_outer
from racket_impact_ros.signal.surrogate import ForwardModel, WaveformSurrogate
from racket_impact_ros.signal.surrogate_cache import CACHE_FORMAT_VERSION, default_cache_dir, predictor_cache_key
from racket_impact_ros.signal.surrogate_kernel import bounded_lm, sensor_model
from racket_impact_ros.signal.window_math import (autocorr_time, clipped_samples, cumtrapz, sample_rate_hz, true_runs,
                                                  valid_rate, zero_phase_filter)

#: ``ImpactEstimator.estimate``'s on_solution(location m, speed m/s, statistical 3x3 covariance).
SolutionCallback = Callable[[float, float, np.ndarray], None]

SHOCK_AXIS = 2  # racket_impact_ros.streams.SHOCK_AXIS (kept local: no import cycle)

#: Prior sigma of ln(gain) per sensor ('*': any other sensor): how far the
#: sensor's overall sensitivity to the model may be off (calibration, mount,
#: the model's mass properties). The grip sensor is rigidly mounted on the
#: handle and its rigid-body response is set by the racket's measured mass
#: properties; a skin-mounted wrist sensor's transmissibility is uncertain by
#: a factor of order 1.6.
DEFAULT_GAIN_PRIOR_SIGMA = {'grip': 0.05, 'wrist': 0.5, '*': 0.5}
#: Slowest sensor rate (Hz) the suite supports (consumer IMUs): ``ImpactEstimator.input_post_s``
#: is the input horizon at this rate.
SLOWEST_RATE_HZ = 500.0
#: Prior sigma of ln(scale) of the response above ``band_split_hz`` (the
#: frame's resonances) per sensor. A sensor on the handle sits a few cm from
#: the first mode's handle node, which a grip moves by centimetres: the
#: modal amplitude there is uncertain by a factor of about 2.
DEFAULT_MODAL_SCALE_PRIOR_SIGMA = {'grip': 0.7, '*': 0.0}


__all__ = ['Estimate', 'ImpactEstimator', 'make_estimator', 'predictor_cache_key', 'default_cache_dir',
           'CACHE_FORMAT_VERSION', 'ForwardModel']


@dataclass
class _Prep:
    """One sensor's processed measured window."""

    name: str
    t: np.ndarray        # retained sample times (s, relative to the detected onset)
    y: np.ndarray        # low-passed, baseline-projected data at t
    q: np.ndarray        # (N, nb) orthonormal baseline basis at t
    noise: float         # noise sigma after the low-pass (m/s^2), nan if unknown
    signal_rms: float    # rms of y after onset
    lag_step: int = 1


@dataclass
class _Starts:
    """Where the fit starts: the grid's best point and its runner-up (full parameter vectors)."""

    theta: np.ndarray               # the best point
    amplitude_ok: bool              # its profiled amplitude (the speed) came out positive
    best_cost: float                # its location profile's cost
    second: Optional[np.ndarray]    # the runner-up, or None
    second_cost: float              # its profile cost (nan without one)


#: a location sigma above this fraction of the location range, or a speed sigma above this
#: fraction of the speed, is wide
WIDE_SIGMA_FRACTION = 0.25


def conditioning_flag(degenerate: bool, sigma: np.ndarray, statistical_sigma: np.ndarray, speed_mps: float,
                      span_m: float, pinned: bool) -> Optional[str]:
    """'ill_conditioned', 'wide_uncertainty' or None for a fit's (location m, speed m/s) sigmas.

    degenerate: the information matrix is singular or nearly so; sigma: with the consistency
    check's systematic term; statistical_sigma: from the fit alone; span_m: the location
    range (m); pinned: the location, speed or onset shift is at its bound.
    ill_conditioned (no prediction): degenerate, a sigma not finite, the fit alone wide, or
    wide with a parameter pinned (a pinned parameter has no share in the covariance, so the
    sigma understates what is unknown). wide_uncertainty: only the systematic term makes it
    wide (the sensors disagree; the estimate stands, with that sigma).
    """
    def wide(s: np.ndarray) -> bool:
        return bool(s[0] > WIDE_SIGMA_FRACTION * span_m or s[1] > WIDE_SIGMA_FRACTION * speed_mps)

    if degenerate or not np.all(np.isfinite(sigma)) or wide(statistical_sigma) or (pinned and wide(sigma)):
        return 'ill_conditioned'
    return 'wide_uncertainty' if wide(sigma) else None


def _per_sensor(name: str, defaults: Mapping[str, float], given: Optional[Mapping[str, float]],
                sensors: Sequence[str]) -> Dict[str, float]:
    """Per-sensor prior sigmas: ``defaults`` updated by ``given`` ('*': any other sensor),
    each finite and >= 0 (else ValueError naming ``name`` and the key)."""
    merged = dict(defaults)
    if given is not None:
        merged.update({str(k): float(v) for k, v in dict(given).items()})
    for k, v in merged.items():
        if not (math.isfinite(v) and v >= 0.0):
            raise ValueError(f'ImpactEstimator: invalid {name}[{k!r}] = {v!r}')
    return {s: merged.get(s, merged['*']) for s in sensors}


def _rigid_forward_of(rigid_forward: Any, forward: ForwardModel) -> Optional[ForwardModel]:
    """The rigid-body part to split sensors with: ``rigid_part_of(forward)`` for 'auto', None
    or a callable as given (else ValueError)."""
    if isinstance(rigid_forward, str):
        if rigid_forward != 'auto':
            raise ValueError(f"ImpactEstimator: rigid_forward must be 'auto', None or a callable, "
                             f"got {rigid_forward!r}")
        return rigid_part_of(forward)
    if rigid_forward is not None and not callable(rigid_forward):
        raise ValueError('ImpactEstimator: rigid_forward must be callable')
    return rigid_forward


class ImpactEstimator:
    """Fit location, relative speed and onset shift to measured shock-axis
    windows, by least squares against a tabulated forward model (see the
    module docstring for the method).

    forward: ``forward(location_m, relative_speed_mps, t_s) -> {sensor: (len(t_s),) array}``.
    bounds_location_m, bounds_speed_mps: the search box (also the surrogate's range).
    sensors: which of the forward model's outputs to fit.
    The constructor calls ``forward`` about ``n_location_nodes * n_speed_nodes``
    times (plus a few validation calls) unless the tables come from the
    on-disk cache (``cache_key``; two probe calls then); ``estimate`` never
    calls it.
    cache_key: JSON-able description of ``forward`` (None: no cache; the
    callable itself cannot be hashed). cache: False switches the cache off
    (so does ``RACKET_IMPACT_CACHE=0``). cache_dir: folder (default
    ``default_cache_dir()``).
    """

    def __init__(self, forward: ForwardModel, bounds_location_m: Tuple[float, float],
                 bounds_speed_mps: Tuple[float, float] = (5.0, 80.0),
                 sensors: Sequence[str] = ('grip', 'wrist'), *,
                 window_pre_s: float = 0.008, window_post_s: float = 0.020,
                 max_onset_shift_s: float = 0.001,
                 lowpass_hz: float = 1000.0, filter_order: int = 2,
                 baseline_hz: float = 40.0, analysis_rate_hz: float = 2500.0,
                 min_sample_rate_hz: Optional[float] = None,
                 mismatch_fraction: float = 0.1,
                 location_node_step_m: float = 0.01, n_speed_nodes: int = 20,
                 master_rate_hz: float = 40000.0, max_rank: int = 12, rank_tolerance: float = 1e-7,
                 grid_location_step_m: float = 0.01, grid_shift_step_s: float = 2e-4,
                 grid_speed_stride: int = 2,
                 ambiguity_separation_m: float = 0.03, ambiguity_chi2: float = 9.0,
                 high_residual_fraction: float = 0.5, min_post_onset_s: float = 0.008,
                 reweight_iterations: int = 1, reweight_ratio: float = 1.5, model_error_fraction: float = 1e-3,
                 validate_surrogate: bool = True,
                 domain: str = 'velocity',
                 max_time_scale_deviation: float = 0.2, max_time_scale_above: float = 0.05,
                 time_scale_prior_sigma: float = 0.1,
                 grid_time_scales: Sequence[float] = (0.9, 1.0, 1.1),
                 gain_prior_sigma: Optional[Mapping[str, float]] = None,
                 saturation_run: int = 3, baseline_degree: int = 1,
                 rigid_forward: Any = 'auto', modal_scale_prior_sigma: Optional[Mapping[str, float]] = None,
                 xtol: float = 1e-5, ftol: float = 1e-6, contact_time_prior_sigma: float = 0.08,
                 modal_location_shift_prior_sigma_m: float = 0.035,
                 consistency_check: bool = True, consistency_max_iter: int = 10, chi2_tol: float = 0.01,
                 first_pass_max_iter: int = 8, input_margin_s: float = 0.0005,
                 cache_key: Any = None, cache: Optional[bool] = None, cache_dir: Optional[os.PathLike] = None):
        lo, hi = (float(b) for b in bounds_location_m)
        vlo, vhi = (float(b) for b in bounds_speed_mps)
        checks = [
            ('bounds_location_m', math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi, (lo, hi)),
            ('bounds_speed_mps', math.isfinite(vlo) and math.isfinite(vhi) and 0.0 < vlo < vhi, (vlo, vhi)),
            ('window_pre_s', 0.0 < window_pre_s <= 0.05, window_pre_s),
            ('window_post_s', 0.005 <= window_post_s <= 0.2, window_post_s),
            ('max_onset_shift_s', 0.0 <= max_onset_shift_s <= 0.01, max_onset_shift_s),
            ('lowpass_hz', 50.0 <= lowpass_hz < master_rate_hz / 4, lowpass_hz),
            ('baseline_hz', 0.0 <= baseline_hz < lowpass_hz / 4, baseline_hz),
            ('n_speed_nodes', int(n_speed_nodes) >= 4, n_speed_nodes),
            ('location_node_step_m', 0.0 < location_node_step_m <= (hi - lo) / 3 if hi > lo else False,
             location_node_step_m),
            ('mismatch_fraction', 0.0 <= mismatch_fraction < 10, mismatch_fraction),
            ('domain', domain in ('velocity', 'acceleration'), domain),
            ('max_time_scale_deviation', 0.0 <= max_time_scale_deviation <= 0.5, max_time_scale_deviation),
            ('max_time_scale_above', 0.0 <= max_time_scale_above <= 0.5, max_time_scale_above),
            ('time_scale_prior_sigma', time_scale_prior_sigma >= 0.0, time_scale_prior_sigma),
            ('saturation_run', int(saturation_run) >= 2, saturation_run),
            ('input_margin_s', 0.0 <= input_margin_s <= 0.1, input_margin_s),
        ]
        for name, good, value in checks:
            if not good:
                raise ValueError(f'ImpactEstimator: invalid {name} = {value!r}')
        if not sensors:
            raise ValueError('ImpactEstimator: sensors must name at least one forward-model output')
        self.forward = forward
        self.sensors = tuple(sensors)
        self.bounds_location_m = (lo, hi)
        self.bounds_speed_mps = (vlo, vhi)
        self.window_pre_s = float(window_pre_s)
        self.window_post_s = float(window_post_s)
        self.input_margin_s = float(input_margin_s)
        self.max_onset_shift_s = float(max_onset_shift_s)
        self.lowpass_hz = float(lowpass_hz)
        self.filter_order = int(filter_order)
        self.baseline_hz = float(baseline_hz)
        self.analysis_rate_hz = float(analysis_rate_hz)
        self.min_sample_rate_hz = float(min_sample_rate_hz) if min_sample_rate_hz else 2.5 * self.lowpass_hz
        self.mismatch_fraction = float(mismatch_fraction)
        self.grid_location_step_m = float(grid_location_step_m)
        self.grid_shift_step_s = float(grid_shift_step_s)
        self.grid_speed_stride = max(1, int(grid_speed_stride))
        self.ambiguity_separation_m = float(ambiguity_separation_m)
        self.ambiguity_chi2 = float(ambiguity_chi2)
        self.high_residual_fraction = float(high_residual_fraction)
        self.min_post_onset_s = float(min_post_onset_s)
        self.reweight_iterations = int(reweight_iterations)
        self.reweight_ratio = float(reweight_ratio)
        self.model_error_fraction = float(model_error_fraction)
        self.domain = domain
        self.max_time_scale_deviation = float(max_time_scale_deviation)
        #: alpha - 1 at most this (<= max_time_scale_deviation): a held frame rings slower than
        #: the free one (the hand adds mass; paper 8.2: the frequency drops slightly when
        #: held), so faster only within the modal data's own uncertainty
        self.max_time_scale_above = min(float(max_time_scale_above), self.max_time_scale_deviation)
        self.time_scale_prior_sigma = float(time_scale_prior_sigma)
        self.fit_time_scale = self.max_time_scale_deviation > 0 and self.time_scale_prior_sigma > 0
        dev = self.max_time_scale_deviation
        self.grid_time_scales = tuple(sorted({float(a) for a in grid_time_scales
                                              if -dev <= a - 1.0 <= self.max_time_scale_above} | {1.0})) \
            if self.fit_time_scale else (1.0,)
        self.gain_prior_sigma = _per_sensor('gain_prior_sigma', DEFAULT_GAIN_PRIOR_SIGMA, gain_prior_sigma,
                                            self.sensors)
        self.saturation_run = int(saturation_run)
        self.xtol, self.ftol = float(xtol), float(ftol)
        self.contact_time_prior_sigma = float(contact_time_prior_sigma)
        self.consistency_check = bool(consistency_check)
        self.consistency_max_iter = max(1, int(consistency_max_iter))
        self.chi2_tol = float(chi2_tol)
        self.first_pass_max_iter = max(1, int(first_pass_max_iter))
        if not (math.isfinite(self.chi2_tol) and self.chi2_tol >= 0):
            raise ValueError(f'ImpactEstimator: invalid chi2_tol = {chi2_tol!r}')
        if not (math.isfinite(self.contact_time_prior_sigma) and self.contact_time_prior_sigma >= 0):
            raise ValueError(f'ImpactEstimator: invalid contact_time_prior_sigma = {contact_time_prior_sigma!r}')
        modal_scales = _per_sensor('modal_scale_prior_sigma', DEFAULT_MODAL_SCALE_PRIOR_SIGMA,
                                   modal_scale_prior_sigma, self.sensors)
        self.rigid_forward = _rigid_forward_of(rigid_forward, forward)
        # without a rigid-body part no sensor is split into rigid and modal bands
        self.modal_scale_prior_sigma = modal_scales if self.rigid_forward is not None else \
            {s: 0.0 for s in modal_scales}
        self._split = tuple(s for s in self.sensors if self.modal_scale_prior_sigma[s] > 0)
        self.fit_modal_scale = bool(self._split)
        self.modal_location_shift_prior_sigma_m = float(modal_location_shift_prior_sigma_m)
        if not (math.isfinite(self.modal_location_shift_prior_sigma_m)
                and 0.0 <= self.modal_location_shift_prior_sigma_m <= 0.1):
            raise ValueError('ImpactEstimator: invalid modal_location_shift_prior_sigma_m = '
                             f'{modal_location_shift_prior_sigma_m!r}')
        self.fit_modal_shift = self.fit_modal_scale and self.modal_location_shift_prior_sigma_m > 0
        self.baseline_degree = int(baseline_degree)
        self.method = ('svd-surrogate; lowpass %.0f Hz + DCT baseline %.0f Hz; grid(x,v-node,shift, amplitude '
                       'profiled) -> bounded Levenberg-Marquardt, reweighted; cov from J with residual-'
                       'autocorrelation inflation' % (self.lowpass_hz, self.baseline_hz))
        self._sos_cache: Dict[tuple, Tuple[np.ndarray, np.ndarray]] = {}
        self.cache_key = cache_key
        # the master time span the fit may reach: the window stretched by the largest time
        # scale, plus the shift and the low-pass's settling
        margin = 4.0 / self.lowpass_hz + 0.002
        stretch = 1.0 + max(self.max_time_scale_deviation if self.fit_time_scale else 0.0,
                            min(4.0 * self.contact_time_prior_sigma, 0.4) if self.fit_modal_scale else 0.0)
        span = (-(stretch * (self.window_pre_s + self.max_onset_shift_s) + margin),
                stretch * (self.window_post_s + self.max_onset_shift_s) + margin)
        self.surrogate = WaveformSurrogate(
            forward, self.sensors, (lo, hi), (vlo, vhi), span, split=self._split, rigid_forward=self.rigid_forward,
            domain=self.domain, lowpass_hz=self.lowpass_hz, filter_order=self.filter_order,
            location_node_step_m=float(location_node_step_m), n_speed_nodes=int(n_speed_nodes),
            master_rate_hz=float(master_rate_hz), max_rank=int(max_rank), rank_tolerance=float(rank_tolerance),
            grid_speed_stride=self.grid_speed_stride, cache_key=cache_key, cache=cache, cache_dir=cache_dir)
        #: relative RMS error of the surrogate against the forward model over the fit window
        self.surrogate_error = (self.surrogate.relative_error(-self.window_pre_s, self.window_post_s)
                                if validate_surrogate else math.nan)

    @property
    def cache_status(self) -> str:
        """The surrogate cache's 'off', 'hit', 'miss', 'invalid' or 'write_failed'."""
        return self.surrogate.cache_status

    @property
    def cache_path(self) -> Optional[Path]:
        """The surrogate cache's file (None: no cache)."""
        return self.surrogate.cache_path

    @property
    def build_time_s(self) -> float:
        """Wall time of the surrogate's construction (s)."""
        return self.surrogate.build_time_s

    # ------------------------------------------------------------------ filters
    def _lowpass(self, fs: float, fc: float, order: Optional[int] = None) -> Tuple[np.ndarray, np.ndarray]:
        """The Butterworth low-pass at rate fs and cut-off fc (Hz) as second-order sections
        and their ``scipy.signal.sosfilt_zi`` (both kept per filter)."""
        order = self.filter_order if order is None else int(order)
        key = (round(fs, 6), round(fc, 6), order)
        if key not in self._sos_cache:
            sos = sps.butter(order, fc, btype='low', fs=fs, output='sos')
            self._sos_cache[key] = (sos, sps.sosfilt_zi(sos))
        return self._sos_cache[key]

    def model_waveforms(self, location_m: float, relative_speed_mps: float, t_s: np.ndarray,
                        onset_shift_s: float = 0.0, time_scale: float = 1.0) -> Dict[str, np.ndarray]:
        """The surrogate's low-passed model waveforms (before the baseline
        projection, without the sensor gains) at times ``t_s`` relative to the
        detected onset; in the fit's domain (velocity, m/s, or acceleration)."""
        t = np.asarray(t_s, dtype=float)
        return {s: self.surrogate.value(s, t, location_m, relative_speed_mps, onset_shift_s, time_scale)
                for s in self.sensors}

    # ------------------------------------------------------------------ data
    def _prepare(self, name: str, times, accel, fs_given, flags: List[str]) -> Optional[_Prep]:
        """One sensor's window made ready for the fit (flags appended to ``flags``; None when
        the sensor cannot be used): clean samples on a gap-free time axis, the analysis
        low-pass, the retained fit samples (away from filled samples and the filter's edges,
        decimated to about ``analysis_rate_hz``), the velocity integral, and the data with
        the baseline basis projected out."""
        clean = self._clean_samples(name, times, accel, fs_given, flags)
        if clean is None:
            return None
        t_lin, ag, good, fs = clean
        fc = self._analysis_cutoff(fs, flags)
        sos, zi = self._lowpass(fs, fc)
        try:
            yf = zero_phase_filter(sos, zi, ag - ag[0]) + ag[0]
        except ValueError:
            flags.extend((f'unusable_sensor:{name}', 'short_window'))
            return None
        bad_near = ~good
        if bad_near.any():
            width = max(1, int(round(fs / fc)))
            bad_near = np.convolve(bad_near.astype(float), np.ones(2 * width + 1), mode='same') > 0
        edge = 1.5 / fc
        t_lo = max(-self.window_pre_s, t_lin[0] + edge)
        t_hi = min(self.window_post_s, t_lin[-1] - edge)
        if t_hi < self.window_post_s - 0.5 / fs:
            flags.append('short_window')
        if t_lo > -0.5 * self.window_pre_s or t_hi < self.min_post_onset_s:
            flags.append(f'unusable_sensor:{name}')
            if 'short_window' not in flags:
                flags.append('short_window')
            return None
        step = max(1, int(fs // self.analysis_rate_hz))
        idx = np.nonzero((t_lin >= t_lo) & (t_lin <= t_hi) & ~bad_near)[0][::step]
        if idx.size < 16:
            flags.append(f'unusable_sensor:{name}')
            return None
        tw = t_lin[idx]
        pre = (t_lin < -self.max_onset_shift_s - 2.0 / fc) & (t_lin > t_lin[0] + edge) & ~bad_near
        if self.domain == 'velocity':
            # the swing's acceleration (plus gravity and bias) is smooth over the
            # window: its level before the impact, removed before integrating,
            # leaves the velocity change caused by the impact (the baseline then
            # only needs a few low-order terms, which do not absorb the step)
            if pre.sum() >= 4:
                yf = yf - float(np.mean(yf[pre]))
            yf = cumtrapz(yf, np.diff(t_lin))
        yw = yf[idx]
        q = self._baseline_basis(tw, t_lo, t_hi, t_lin, bad_near)
        y = yw - q @ (q.T @ yw)
        post = tw > self.max_onset_shift_s
        signal_rms = float(np.sqrt(np.mean(y[post] ** 2))) if post.any() else 0.0
        return _Prep(name, tw, y, q, self._pre_onset_noise(t_lin[pre], yf[pre]), signal_rms, step)

    def _clean_samples(self, name: str, times, accel, fs_given, flags: List[str]):
        """The window's shock-axis samples inside the input horizon, sorted and de-duplicated,
        on a finite time axis: (times s, acceleration m/s^2 with the missing, non-finite and
        clipped samples filled linearly, mask of the real ones, sample rate Hz); None (and
        ``unusable_sensor:<name>``) when too few are left."""
        try:
            t = np.asarray(times, dtype=float).reshape(-1)
            a = np.asarray(accel, dtype=float)
        except (TypeError, ValueError):
            flags.append(f'unusable_sensor:{name}')
            return None
        if a.ndim == 2 and a.shape[1] == 3:
            a = a[:, SHOCK_AXIS]
        a = a.reshape(-1)
        if t.size == a.size:
            keep = self.input_mask(t, fs_given)
            t, a = t[keep], a[keep]
        if t.size != a.size or t.size < 16:
            flags.append(f'unusable_sensor:{name}')
            if t.size < 16:
                flags.append('short_window')
            return None
        good = np.isfinite(t) & np.isfinite(a)
        if not np.all(good):
            flags.append('nan_samples')
            if good.sum() < 0.8 * good.size:
                flags.append(f'unusable_sensor:{name}')
                return None
        if np.any(np.diff(t[np.isfinite(t)]) <= 0):
            flags.append('unsorted_times')
            order = np.argsort(np.where(np.isfinite(t), t, np.inf), kind='stable')
            t, a, good = t[order], a[order], good[order]
            keep = np.concatenate([[True], np.diff(t) > 0]) | ~np.isfinite(t)
            t, a, good = t[keep], a[keep], good[keep] & keep[keep]
        if np.count_nonzero(good) < 16:
            flags.append(f'unusable_sensor:{name}')
            return None
        fs = sample_rate_hz(fs_given, t[good])
        if not (math.isfinite(fs) and fs > 0):
            flags.append(f'unusable_sensor:{name}')
            return None
        clipped = self._clipped(a, good)
        if clipped.any():
            # range saturation: the clipped samples carry no amplitude information;
            # they are treated as missing (and, in the velocity domain, the unknown
            # area they hide becomes a free velocity step after the run)
            flags.append(f'saturated:{name}')
            good = good & ~clipped
            if np.count_nonzero(good) < 16:
                flags.append(f'unusable_sensor:{name}')
                return None
        # a gap-free copy for the filter: linear fill of the missing samples on the
        # finite times; samples near a fill are not used for the fit
        filled = np.interp(t, t[good], a[good]) if not np.all(good) else a
        finite = np.isfinite(t)
        if not np.all(finite):
            return t[finite], filled[finite], good[finite], fs
        return t, filled, good, fs

    def _analysis_cutoff(self, fs: float, flags: List[str]) -> float:
        """The low-pass cut-off (Hz) at rate fs (Hz): ``lowpass_hz``, at most 0.45 fs;
        'low_sample_rate' below ``min_sample_rate_hz`` or when capped."""
        fc = self.lowpass_hz
        if fs < self.min_sample_rate_hz:
            flags.append('low_sample_rate')
        if fc >= 0.45 * fs:
            fc = 0.45 * fs
            if 'low_sample_rate' not in flags:
                flags.append('low_sample_rate')
        return fc

    def _baseline_basis(self, tw: np.ndarray, t_lo: float, t_hi: float, t_lin: np.ndarray,
                        bad_near: np.ndarray) -> np.ndarray:
        """Orthonormal columns (len(tw), nb) of the baseline projected off data and model at
        the fit times tw (s): in velocity a polynomial of ``baseline_degree`` (the swing's
        acceleration is smooth over the window: < 30 Hz over a few tens of ms; cosines would
        also absorb the impulse's velocity step, which is the speed information) plus a free
        step after each masked run inside the window (the area it hides); in acceleration
        cosines up to ``baseline_hz``."""
        span = t_hi - t_lo
        z = (tw - t_lo) / span
        if self.domain == 'velocity':
            cols = [np.vander(2.0 * z - 1.0, self.baseline_degree + 1, increasing=True)]
            for _, a1 in true_runs(bad_near):
                if a1 < t_lin.size and t_lo < t_lin[a1] < t_hi:
                    cols.append((tw >= t_lin[a1]).astype(float)[:, None])
        else:
            nb = int(math.ceil(2.0 * span * self.baseline_hz)) + 1
            cols = [np.cos(np.pi * np.outer(z, np.arange(nb)))]
        q, rr = np.linalg.qr(np.concatenate(cols, axis=1))
        return q[:, np.abs(np.diag(rr)) > 1e-9 * max(np.abs(np.diag(rr)).max(), 1e-300)]

    def _pre_onset_noise(self, tp: np.ndarray, yp: np.ndarray) -> float:
        """Noise sigma of the processed data before any possible onset (times tp s, values
        yp): the residual of a low-order polynomial (quadratic in velocity, linear in
        acceleration); nan with fewer than 8 samples."""
        if tp.size < 8:
            return math.nan
        coeff = np.polyfit(tp - tp.mean(), yp, 2 if self.domain == 'velocity' else 1)
        return float(np.std(yp - np.polyval(coeff, tp - tp.mean())))

    def _clipped(self, a: np.ndarray, good: np.ndarray) -> np.ndarray:
        """Samples clipped at the sensor's range (``window_math.clipped_samples``)."""
        return clipped_samples(a, good, self.saturation_run)

    # ------------------------------------------------------------------ estimate
    def estimate(self, window_times_s: Mapping[str, np.ndarray], window_accel_z: Mapping[str, np.ndarray],
                 sample_rate_hz: Mapping[str, float], flags: Sequence[str] = (),
                 on_solution: Optional[SolutionCallback] = None) -> Estimate:
        """Estimate one impact.

        window_times_s[sensor]: sample times (s) relative to the detector's
        onset (t = 0 at the detected contact start); the window should reach
        from at least ``window_pre_s`` (better a few ms more, for the noise
        estimate) before to ``window_post_s`` (+ a few ms for the filter
        edges) after it.
        window_accel_z[sensor]: the shock-axis (z) samples, m/s^2, either (N,)
        or the (N, 3) window (column z is used).
        sample_rate_hz[sensor]: nominal rate (estimated from the times if
        missing or invalid).
        flags: upstream flags, passed through into the result.
        on_solution(location m, speed m/s, statistical 3x3 covariance): called once the
        joint fit has converged, before the consistency refits, so that a caller can
        start work that needs the solution (the prediction helper). When a runner-up
        minimum is refined, it is called first with the best fit before that refit and
        again only if the runner-up wins; the last call has the returned Estimate's
        location, speed and ``statistical_covariance``.
        Never raises on bad data: returns a flagged Estimate (NaN if nothing fits).
        """
        start = time.perf_counter()
        out_flags: List[str] = [str(f) for f in flags]
        preps: List[_Prep] = []
        for s in self.sensors:
            if s not in window_times_s or s not in window_accel_z:
                out_flags.append(f'missing_sensor:{s}')
                continue
            fs = sample_rate_hz.get(s, math.nan) if isinstance(sample_rate_hz, Mapping) else sample_rate_hz
            try:
                p = self._prepare(s, window_times_s[s], window_accel_z[s], fs, out_flags)
            except Exception as exc:  # noqa: BLE001 - bad input must be a flag, never a crash
                out_flags.append(f'unusable_sensor:{s}')
                out_flags.append(f'error:{type(exc).__name__}')
                p = None
            if p is not None:
                preps.append(p)
        if not preps:
            out_flags.append('insufficient_data')
            return nan_estimate(self.method, out_flags, self.sensors, time.perf_counter() - start)
        try:
            return self._fit(preps, out_flags, start, on_solution)
        except Exception as exc:  # noqa: BLE001
            out_flags.append('insufficient_data')
            out_flags.append(f'error:{type(exc).__name__}')
            return nan_estimate(self.method, out_flags, self.sensors, time.perf_counter() - start)

    def input_post_s_at(self, fs_hz: float) -> float:
        """Latest sample time (s after the onset) an estimate reads from a sensor sampled at
        ``fs_hz``: ``window_post_s`` + the low-pass edge 1.5 / f_c (f_c = min(``lowpass_hz``,
        0.45 fs), the part of the zero-phase filter's output that its end disturbs and
        ``_prepare`` leaves out) + one sample period + ``input_margin_s``. Later samples are
        cut off first, so the estimate of a window does not depend on how far past this the
        window reaches: a caller may estimate as soon as the data reach this time."""
        fs = float(fs_hz) if valid_rate(fs_hz) else SLOWEST_RATE_HZ
        fc = min(self.lowpass_hz, 0.45 * fs)
        return self.window_post_s + 1.5 / fc + 1.0 / fs + self.input_margin_s

    @property
    def full_band_rate_hz(self) -> float:
        """Slowest sensor rate (Hz) filtered at the full ``lowpass_hz`` (lowpass_hz / 0.45);
        slower sensors get a lower cut-off and a later input horizon."""
        return self.lowpass_hz / 0.45

    @property
    def input_post_s(self) -> float:
        """``input_post_s_at`` the slowest sensor rate the suite supports (``SLOWEST_RATE_HZ``):
        the horizon that serves any rate from there up (s after the onset)."""
        return self.input_post_s_at(SLOWEST_RATE_HZ)

    def input_mask(self, times_s: np.ndarray, fs_hz: Optional[float] = None) -> np.ndarray:
        """Samples an estimate reads (bool, per sample time in s after the onset): all but
        those later than ``input_post_s_at(fs_hz)``; ``fs_hz`` None or invalid: the median
        spacing of the finite times decides (non-finite times are kept: they are flagged)."""
        t = np.asarray(times_s, dtype=float)
        return ~(t > self.input_post_s_at(sample_rate_hz(fs_hz, t)))

    def _initial_sigma(self, p: _Prep) -> float:
        noise = p.noise if math.isfinite(p.noise) else 0.0
        sig = math.hypot(noise, self.mismatch_fraction * p.signal_rms)
        if sig <= 0:
            sig = max(p.signal_rms, 1e-6)
        return sig

    def _grid(self, preps: List[_Prep], sigma: Dict[str, float]):
        """Cost over (time scale, speed node, grid location, shift) with the
        common amplitude profiled out; returns the cost array and its axes."""
        lo, hi = self.bounds_location_m
        ng = max(3, int(round((hi - lo) / self.grid_location_step_m)) + 1)
        xg = np.linspace(lo, hi, ng)
        sur = self.surrogate
        jg = np.clip(np.round((xg - sur.xf0) / sur.dxf).astype(int), 0, sur.nf - 1)
        smax = self.max_onset_shift_s
        ns = max(1, 2 * int(round(smax / self.grid_shift_step_s)) + 1) if smax > 0 else 1
        shifts = np.linspace(-smax, smax, ns) if ns > 1 else np.zeros(1)
        alphas = np.asarray(self.grid_time_scales, dtype=float)
        stride = self.grid_speed_stride
        nv = sur.u_nodes[::stride].size
        na = alphas.size
        num = np.zeros((nv, na, ns, ng))
        den = np.zeros((nv, na, ns, ng))
        yy = 0.0
        for p in preps:
            tab = sur.tables[p.name]
            w = 1.0 / sigma[p.name] ** 2
            yy += w * float(p.y @ p.y)
            key = (stride, ng, lo, hi)
            if tab.grid_coef is None or tab.grid_coef[0] != key:
                c = tab.coef[::stride, jg]                                             # (nv, ng, R)
                tab.grid_coef = (key, np.ascontiguousarray(c.transpose(0, 2, 1)),
                                 np.ascontiguousarray(packed_outer(c).transpose(0, 2, 1)))
            _, ct, cct = tab.grid_coef                                       # (nv, R, ng), (nv, R (R + 1) / 2, ng)
            grid_moments(tab.grid_table, ct, cct, np.ascontiguousarray(p.t), np.ascontiguousarray(p.y),
                         np.ascontiguousarray(p.q), w, alphas, shifts, sur.t0, sur.inv_dt, sur.nt, num, den)
        num = num.transpose(1, 0, 3, 2)                                                # (na, nv, ng, ns)
        den = den.transpose(1, 0, 3, 2)
        with np.errstate(divide='ignore', invalid='ignore'):
            amp = np.where(den > 0, num / den, 0.0)
        # the tables are per unit speed: the profiled amplitude *is* the speed (the
        # node only sets the pulse shape; an amplitude far from the node is allowed:
        # the real contact may last longer or shorter than the model's at that speed)
        cost = np.where(amp > 0, yy - num * amp, yy)
        if na > 1 and self.time_scale_prior_sigma > 0:
            # the time-scale prior, in the grid's (un-inflated) chi^2 units
            cost = cost + ((alphas - 1.0) / self.time_scale_prior_sigma)[:, None, None, None] ** 2
        speed = amp
        return cost, xg, shifts, speed, yy, alphas

    # parameter vector (5 + 2 ns + 1): x (m), v (m/s), shift (s), alpha, beta, ln(gain) per
    # prepared sensor, ln(modal scale) per prepared sensor, modal location shift delta (m)
    def _layout(self, preps: List[_Prep]):
        """Indices of the free parameters and the prior sigmas of the nuisances."""
        free = [0, 1, 2]
        prior = {}
        if self.fit_time_scale:
            free.append(3)
            prior[3] = self.time_scale_prior_sigma
        if self.fit_modal_scale and self.contact_time_prior_sigma > 0:
            free.append(4)
            prior[4] = self.contact_time_prior_sigma
        ns = len(preps)
        for i, p in enumerate(preps):
            sg = self.gain_prior_sigma.get(p.name, 0.0)
            if sg > 0:
                free.append(5 + i)
                prior[5 + i] = sg
        if self.fit_modal_scale:
            for i, p in enumerate(preps):
                sk = self.modal_scale_prior_sigma.get(p.name, 0.0)
                if sk > 0:
                    free.append(5 + ns + i)
                    prior[5 + ns + i] = sk
        if self.fit_modal_shift and any(p.name in self._split for p in preps):
            free.append(5 + 2 * ns)
            prior[5 + 2 * ns] = self.modal_location_shift_prior_sigma_m
        return free, prior

    def _bounds(self, preps):
        lo, hi = self.bounds_location_m
        vlo, vhi = self.bounds_speed_mps
        smax = max(self.max_onset_shift_s, 1e-9)
        dev = max(self.max_time_scale_deviation, 1e-9)
        cdev = max(min(4.0 * self.contact_time_prior_sigma, 0.4), 1e-9)
        lb = [lo, vlo, -smax, 1.0 - dev, 1.0 - cdev]
        ub = [hi, vhi, smax, 1.0 + max(self.max_time_scale_above, 1e-9), 1.0 + cdev]   # above <= dev
        for table in (self.gain_prior_sigma, self.modal_scale_prior_sigma):
            for p in preps:
                lim = max(4.0 * table.get(p.name, 0.0), 1e-9)
                lb.append(-lim)
                ub.append(lim)
        lim = max(4.0 * self.modal_location_shift_prior_sigma_m, 1e-9)
        lb.append(-lim)
        ub.append(lim)
        return np.array(lb), np.array(ub)

    def _sensor_model(self, p: _Prep, theta: np.ndarray, i: int):
        """Projected model of one sensor, (N,) and its (N, n_theta) Jacobian:
        gain * (band below the split + modal scale * band above it, that one at the
        location plus the modal location shift), with the baseline basis projected out
        (``surrogate_kernel.sensor_model``: the steps of ``WaveformSurrogate.bands`` and the
        projection in one compiled call)."""
        tab = self.surrogate.tables[p.name]
        return sensor_model(tab.gather_all, tab.cd, p.name in self._split, *self.surrogate.axes,
                            np.ascontiguousarray(p.t), np.ascontiguousarray(p.q), np.asarray(theta, dtype=float), i,
                            bool(self.fit_modal_shift))

    def _prior_rows(self, theta, prior):
        idx = sorted(prior)
        r = np.array([(theta[k] - (1.0 if k in (3, 4) else 0.0)) / prior[k] for k in idx])
        jac = np.zeros((len(idx), theta.size))
        for row, k in enumerate(idx):
            jac[row, k] = 1.0 / prior[k]
        return r, jac

    def _problem(self, preps, weight, theta: np.ndarray) -> tuple:
        """The weighted least-squares problem as ``surrogate_kernel.weighted_residuals`` takes it after
        the free parameters: (full parameter vector ``theta`` holding the fixed ones, free
        indices, then per sensor its surrogate tables, split flag, times, baseline basis, data
        and row weight ``weight[name]``, the surrogate's axes, and the nuisance priors' rows)."""
        free, prior = self._layout(preps)
        free = np.asarray(free, dtype=np.intp)
        pidx = np.array(sorted(prior), dtype=np.intp)
        pmean = np.where((pidx == 3) | (pidx == 4), 1.0, 0.0)
        psig = np.array([prior[int(k)] for k in pidx], dtype=float)
        pjac = np.zeros((pidx.size, theta.size))
        pjac[np.arange(pidx.size), pidx] = 1.0 / psig
        tables = [self.surrogate.tables[p.name] for p in preps]
        return (theta, free, tuple(t.gather_all for t in tables), tuple(t.cd for t in tables),
                np.array([p.name in self._split for p in preps]), tuple(np.ascontiguousarray(p.t) for p in preps),
                tuple(np.ascontiguousarray(p.q) for p in preps), tuple(np.ascontiguousarray(p.y) for p in preps),
                np.array([float(weight[p.name]) for p in preps]), *self.surrogate.axes,
                bool(self.fit_modal_shift), pidx, pmean, psig,
                np.ascontiguousarray(pjac[:, free]))

    def _solve(self, preps, weight, theta0, counter, max_iter: int = 40):
        """Bounded LM fit (``surrogate_kernel.bounded_lm``) of ``_problem`` from theta0; returns an
        LMResult with the full parameter vector ``theta`` and the per-sensor (model, Jacobian)
        ``pieces`` there."""
        lb, ub = self._bounds(preps)
        theta0 = np.clip(np.asarray(theta0, dtype=float), lb + 1e-9 * (ub - lb), ub - 1e-9 * (ub - lb))
        problem = self._problem(preps, weight, theta0)
        free = problem[1]
        scale = np.array([0.01, max(1.0, 0.05 * theta0[1]), 1e-4, 0.02, 0.02] + [0.05] * (2 * len(preps)) + [0.005])
        x, status, nfev, cost = bounded_lm(theta0[free], lb[free], ub[free], scale[free], self.xtol, self.ftol,
                                           max_iter, self.chi2_tol, *problem)
        counter[0] += int(nfev)
        res = LMResult(x, status > 0, int(status), int(nfev), 0.5 * float(cost))
        res.theta = theta0.copy()
        res.theta[free] = x
        res.pieces = [self._sensor_model(p, res.theta, i) for i, p in enumerate(preps)]
        return res

    def _stats(self, preps, theta, pieces=None):
        """Per-sensor raw residual RMS, residual variance, tau and Jacobians
        (``pieces``: the per-sensor (model, Jacobian) at theta, if known)."""
        out = {}
        npar = 3.0 + (1.0 if self.fit_time_scale else 0.0) + (1.0 if 4 in self._layout(preps)[1] else 0.0)
        for i, p in enumerate(preps):
            m, jac = pieces[i] if pieces is not None else self._sensor_model(p, theta, i)
            r = p.y - m
            rss = float(r @ r)
            dof = max(1, p.t.size - p.q.shape[1] - npar / len(preps) - 1.0)
            out[p.name] = dict(rss=rss, dof=dof, rms=math.sqrt(rss / dof),
                               tau=autocorr_time(r), jac=-jac, model_rms=float(np.sqrt(np.mean(m ** 2))),
                               rel=float(math.sqrt(rss / r.size) / max(np.sqrt(np.mean(p.y ** 2)), 1e-300)),
                               resid=r)
        return out

    def _start_weights(self, preps, theta0, counter):
        """sigma_s and tau_s from the residuals at theta0 (floored at the noise)."""
        lb, ub = self._bounds(preps)
        th = np.clip(np.asarray(theta0, dtype=float), lb + 1e-9 * (ub - lb), ub - 1e-9 * (ub - lb))
        counter[0] += 1
        st = self._stats(preps, th)
        sigma, tau = {}, {}
        for p in preps:
            floor = p.noise if math.isfinite(p.noise) else 0.0
            sigma[p.name] = max(st[p.name]['rms'], floor, 1e-9 * max(p.signal_rms, 1e-300))
            tau[p.name] = st[p.name]['tau']
        return sigma, tau

    def _weights(self, preps, sigma, tau):
        """Data row weights 1/(sigma sqrt(tau)): the residuals are correlated over
        tau samples, so each sample is worth 1/tau of an independent one (this
        keeps the data and the nuisance priors in proportion)."""
        return {p.name: 1.0 / (sigma[p.name] * math.sqrt(max(tau.get(p.name, 1.0), 1.0))) for p in preps}

    def _chi2_eff(self, preps, stats, sigma, theta):
        _, prior = self._layout(preps)
        data = sum(st['rss'] / (sigma[name] ** 2 * st['tau']) for name, st in stats.items())
        rp, _ = self._prior_rows(theta, prior)
        return data + float(rp @ rp)

    def _default_tau(self, preps) -> Dict[str, float]:
        # first guess of the residuals' correlation time: the common low-pass
        # correlates about rate / cutoff samples (the velocity more)
        return {p.name: max(1.0, (2.0 if self.domain == 'velocity' else 1.0) * self.analysis_rate_hz
                            / (p.lag_step * self.analysis_rate_hz / max(self.analysis_rate_hz, 1.0))
                            / self.lowpass_hz) for p in preps}

    def _refine(self, preps, sigma0, theta0, counter, tau0=None, reweight=None, max_iter: int = 40,
                first_max_iter: Optional[int] = None):
        """Weighted fit from theta0 with weights 1/(sigma sqrt(tau)), then up to
        ``reweight`` (default ``reweight_iterations``) feasible-WLS passes:
        sigma_s reset to the sensor's residual rms (floored at its noise),
        tau_s to its residual correlation time, and the fit repeated unless no
        weight moved by more than ``reweight_ratio``. ``first_max_iter`` caps
        the first pass (its weights are provisional); a capped pass is always
        followed by another."""
        sigma = dict(sigma0)
        tau: Dict[str, float] = dict(tau0) if tau0 is not None else self._default_tau(preps)
        n_rew = self.reweight_iterations if reweight is None else reweight
        capped = first_max_iter is not None and n_rew > 0
        res = self._solve(preps, self._weights(preps, sigma, tau), theta0, counter,
                          min(first_max_iter, max_iter) if capped else max_iter)
        stats = self._stats(preps, res.theta, res.pieces)
        force = capped and res.status == 0
        for _ in range(n_rew):
            change = 1.0
            for p in preps:
                floor = p.noise if math.isfinite(p.noise) else 0.0
                new = max(stats[p.name]['rms'], floor, 1e-9 * max(p.signal_rms, 1e-300))
                old_w = sigma[p.name] ** 2 * tau.get(p.name, 1.0)
                new_w = new ** 2 * stats[p.name]['tau']
                change = max(change, math.sqrt(new_w / old_w), math.sqrt(old_w / new_w))
                sigma[p.name] = new
                tau[p.name] = stats[p.name]['tau']
            if change < self.reweight_ratio and not force:
                break   # weights barely moved: the estimate would not (the covariance does not use them)
            force = False
            res = self._solve(preps, self._weights(preps, sigma, tau), res.theta, counter, max_iter)
            stats = self._stats(preps, res.theta, res.pieces)
        return res, sigma, stats

    def _consistency(self, preps, joint_stats, theta, counter):
        """Refit with each sensor alone, from the joint solution: when the
        sensors disagree on location or speed by more than their own
        uncertainties allow, the model describes them differently wrong -- a
        systematic error the joint covariance does not contain. Returns the
        excess variance (mean over the sensors that constrain the parameter of
        max(0, d^2 - sigma_alone^2)) and whether any disagreement exceeds
        3 sigma. Each refit is one weighted fit with the joint solution's
        weights for that sensor (its residual rms and correlation time there),
        started at the joint solution, at most ``consistency_max_iter``
        iterations: the single-sensor optimum is near the joint one, and the
        residual statistics that set the single-sensor sigmas do not depend on
        the weights."""
        if len(preps) < 2:
            return {}
        ns = len(preps)
        lo, hi = self.bounds_location_m
        excess = [[], []]
        inconsistent = False
        for i, p in enumerate(preps):
            sub = np.concatenate([theta[:5], theta[[5 + i, 5 + ns + i, 5 + 2 * ns]]])
            st_j = joint_stats[p.name]
            floor = p.noise if math.isfinite(p.noise) else 0.0
            sig_j = max(st_j['rms'], floor, 1e-9 * max(p.signal_rms, 1e-300))
            try:
                res, sig_p, stats = self._refine([p], {p.name: sig_j}, sub, counter, tau0={p.name: st_j['tau']},
                                                 reweight=0, max_iter=self.consistency_max_iter)
            except Exception:  # noqa: BLE001 - a failed check adds nothing
                continue
            full = self._covariance([p], sub, stats, model_error=False, unfitted=math.inf)[0]
            for k, limit in ((0, 0.25 * (hi - lo)), (1, 0.25 * max(theta[1], 1e-9))):
                sk = math.sqrt(full[k, k]) if np.isfinite(full[k, k]) and full[k, k] >= 0 else math.inf
                if not sk < limit:
                    continue   # this sensor alone does not constrain the parameter
                d = float(res.theta[k] - theta[k])
                excess[k].append(max(0.0, d * d - sk * sk))
                if abs(d) > 3.0 * sk:
                    inconsistent = True
        return dict(systematic_var=[float(np.mean(e)) if e else 0.0 for e in excess], inconsistent=inconsistent)

    def _nuisance_report(self, preps: List[_Prep], theta: np.ndarray, cov_all: np.ndarray,
                         prior: Dict[int, float], flags: List[str]) -> Dict[str, float]:
        """``Estimate.nuisance``: each fitted nuisance and its sigma (the sensors' gains and
        modal scales as factors with the sigma of their log); a value fitted beyond 2.5 prior
        sigmas -- the model does not describe this sensor's response: a frame hit, a loose
        mount, a wrong racket -- adds ``<name>_off_prior[:<sensor>]`` to ``flags``."""
        def sd(k: int) -> float:
            return float(math.sqrt(cov_all[k, k])) if np.isfinite(cov_all[k, k]) else math.inf

        ns = len(preps)
        out: Dict[str, float] = {}
        if self.fit_time_scale:
            out['time_scale'], out['time_scale_sigma'] = float(theta[3]), sd(3)
        if 4 in prior:
            out['contact_time_scale'], out['contact_time_scale_sigma'] = float(theta[4]), sd(4)
        for i, p in enumerate(preps):
            for k, label in ((5 + i, 'gain'), (5 + ns + i, 'modal_scale')):
                if k in prior:
                    out[f'{label}:{p.name}'], out[f'ln_{label}_sigma:{p.name}'] = float(math.exp(theta[k])), sd(k)
                    if abs(theta[k]) > 2.5 * prior[k]:
                        flags.append(f'{label}_off_prior:{p.name}')
        k = 5 + 2 * ns
        if k in prior:
            out['modal_location_shift_m'], out['modal_location_shift_sigma_m'] = float(theta[k]), sd(k)
            if abs(theta[k]) > 2.5 * prior[k]:
                flags.append('modal_location_shift_off_prior')
        return out

    def _covariance(self, preps: List[_Prep], theta: np.ndarray, stats, model_error: bool = True,
                    unfitted: float = math.nan) -> tuple:
        """Covariance over every free parameter (data + nuisance priors; ``unfitted`` for the
        fixed ones), its (location, speed, shift) 3x3 block, which includes the nuisances'
        uncertainty, and whether the information was singular and its condition number.
        model_error: each sensor's variance also holds the model's own error (a fraction
        ``model_error_fraction``, at least 3x the surrogate's, of its model rms); the
        consistency check's single-sensor fits leave it out."""
        free, prior = self._layout(preps)
        floor = 0.0 if not model_error else max(
            self.model_error_fraction, 3.0 * self.surrogate_error if math.isfinite(self.surrogate_error) else 0.0)
        info = np.zeros((theta.size, theta.size))
        for st in stats.values():
            n = st['jac'].shape[0]
            var_eff = st['rss'] / st['dof'] * st['tau'] + n * (floor * st['model_rms']) ** 2
            info += st['jac'].T @ st['jac'] / max(var_eff, 1e-300)
        for k, sk in prior.items():
            info[k, k] += 1.0 / sk ** 2
        cov_free, singular, cond = invert_info(info[np.ix_(free, free)])
        cov_all = np.full((theta.size, theta.size), unfitted)
        cov_all[np.ix_(free, free)] = cov_free
        return cov_all, cov_all[:3, :3].copy(), singular, cond

    def _fit(self, preps: List[_Prep], flags: List[str], start: float,
             on_solution: Optional[SolutionCallback] = None) -> Estimate:
        """Grid start, reweighted refinement, the runner-up's challenge, covariance (with the
        consistency check's systematic part) and quality flags; ``start`` is the
        ``time.perf_counter()`` the estimate began at."""
        sigma0 = {p.name: self._initial_sigma(p) for p in preps}
        if all(math.isfinite(p.noise) and p.noise > 0 and p.signal_rms < 3.0 * p.noise for p in preps):
            flags.append('low_snr')
        starts = self._grid_starts(preps, sigma0)
        if not starts.amplitude_ok:
            flags.append('low_snr')
        counter = [0]
        # start weights: each sensor's residual at the grid's best point (the
        # grid's own weights, noise + mismatch_fraction x signal, are a guess
        # that is often 10x off for the model's real mismatch; starting from the
        # residuals makes the reweighted fit a short polish, not a second fit)
        sigma_start, tau_start = self._start_weights(preps, starts.theta, counter)
        res, sigma, stats = self._refine(preps, sigma_start, starts.theta, counter, tau0=tau_start,
                                         first_max_iter=self.first_pass_max_iter)
        res, sigma, stats, alternatives, told = self._challenge(preps, starts, res, sigma, stats, counter,
                                                                on_solution, flags)
        theta = res.theta
        cov_all, statistical, singular, cond = self._covariance(preps, theta, stats)
        cov = statistical.copy()
        if on_solution is not None and res is not told:
            on_solution(float(theta[0]), float(theta[1]), statistical.copy())
        consistency = self._consistency(preps, stats, theta, counter) if self.consistency_check else {}
        if consistency:
            # systematic part: the sensors alone disagree beyond their statistics
            # (the forward model describes them differently wrong): add the excess
            # scatter to the variances
            sys_var = consistency['systematic_var']
            for k in range(2):
                if np.isfinite(cov[k, k]):
                    cov[k, k] += sys_var[k]
            if consistency['inconsistent']:
                flags.append('inconsistent_sensors')
        sig = np.sqrt(np.diag(cov))
        converged = self._quality_flags(res, stats, sig, statistical, singular or cond > 1e10, flags)
        nuisance = self._nuisance_report(preps, theta, cov_all, self._layout(preps)[1], flags)
        dof_tot = sum(st['dof'] for st in stats.values())
        chi2 = sum(st['rss'] / sigma[n] ** 2 for n, st in stats.items()) / max(dof_tot, 1)
        residual_rms = {s: math.nan for s in self.sensors}
        residual_rms.update({n: st['rms'] for n, st in stats.items()})
        return Estimate(
            location_m=float(theta[0]), location_sigma_m=float(sig[0]),
            relative_speed_mps=float(theta[1]), relative_speed_sigma_mps=float(sig[1]),
            onset_shift_s=float(theta[2]), onset_shift_sigma_s=float(sig[2]),
            residual_rms_mps2=residual_rms, covariance=cov, converged=converged,
            n_evaluations=counter[0], method=self.method, flags=tuple(dict.fromkeys(flags)),
            relative_residual={n: st['rel'] for n, st in stats.items()},
            sensors_used=tuple(p.name for p in preps), alternatives=tuple(alternatives),
            chi2_per_dof=float(chi2), correlation_time_samples={n: st['tau'] for n, st in stats.items()},
            elapsed_s=time.perf_counter() - start, nuisance=nuisance, statistical_covariance=statistical)

    def _grid_starts(self, preps: List[_Prep], sigma0: Dict[str, float]) -> _Starts:
        """The grid's best point and, when there is one, the best local minimum of its
        location profile at least ``ambiguity_separation_m`` away, as full parameter vectors."""
        cost, xg, shifts, speed, _, alphas = self._grid(preps, sigma0)
        vlo, vhi = self.bounds_speed_mps
        ngain = 2 * len(preps)

        def start_point(ia, iv, ig, isft):
            th = np.zeros(6 + ngain)
            th[:5] = [xg[ig], float(np.clip(speed[ia, iv, ig, isft], vlo, vhi)), shifts[isft], alphas[ia], 1.0]
            if not speed[ia, iv, ig, isft] > 0:
                th[1] = math.sqrt(vlo * vhi)
            return th

        ia, iv, ig, isft = np.unravel_index(int(np.argmin(cost)), cost.shape)
        prof = cost.min(axis=(0, 1, 3))
        locmin = [g for g in range(prof.size)
                  if (g == 0 or prof[g] <= prof[g - 1]) and (g == prof.size - 1 or prof[g] <= prof[g + 1])]
        far = [g for g in locmin if abs(xg[g] - xg[ig]) >= self.ambiguity_separation_m]
        second = None
        if far:
            g2 = min(far, key=lambda g: prof[g])
            sub = cost[:, :, g2, :]
            ia2, iv2, is2 = np.unravel_index(int(np.argmin(sub)), sub.shape)
            second = start_point(ia2, iv2, g2, is2)
            second_cost = float(prof[g2])
        return _Starts(start_point(ia, iv, ig, isft), bool(speed[ia, iv, ig, isft] > 0), float(prof[ig]),
                       second, second_cost if second is not None else math.nan)

    def _challenge(self, preps: List[_Prep], starts: _Starts, res: LMResult, sigma: Dict[str, float], stats,
                   counter: list, on_solution: Optional[SolutionCallback], flags: List[str]):
        """The runner-up start refined when the grid says it could compete; it replaces the
        best fit when its chi^2 is lower, and is reported as an alternative ('multimodal')
        when it lies apart and within ``ambiguity_chi2``. Returns (fit, sigma, stats,
        alternatives, the fit on_solution was already given or None)."""
        if starts.second is None:
            return res, sigma, stats, [], None
        # grid cost difference in tau-inflated units of the first fit's weights
        tau_mean = float(np.mean([st['tau'] for st in stats.values()]))
        dof_tot = sum(st['dof'] for st in stats.values())
        s2 = max(starts.best_cost / dof_tot, 1e-300)
        if (starts.second_cost - starts.best_cost) / (s2 * tau_mean) >= 4.0 * self.ambiguity_chi2 + 10.0:
            return res, sigma, stats, [], None
        told = None
        if on_solution is not None:
            # the best fit stands unless the runner-up beats it (about two times in three):
            # the caller's work on it starts now, beside the runner-up's refit
            told = res
            on_solution(float(res.theta[0]), float(res.theta[1]), self._covariance(preps, res.theta, stats)[1])
        chi_best = self._chi2_eff(preps, stats, sigma, res.theta)
        # the runner-up with the best's final weights (one fit), so that the two costs compare directly
        tau_best = {n: st['tau'] for n, st in stats.items()}
        res2, _, stats2 = self._refine(preps, sigma, starts.second, counter, tau0=tau_best, reweight=0)
        chi2_alt = self._chi2_eff(preps, stats2, sigma, res2.theta)
        if chi2_alt < chi_best:
            # the runner-up wins: reweight it on its own residuals
            res, sigma, stats, res2 = (*self._refine(preps, sigma, res2.theta, counter,
                                                     tau0={n: st['tau'] for n, st in stats2.items()}), res)
            chi_best = self._chi2_eff(preps, stats, sigma, res.theta)
            chi2_alt = self._chi2_eff(preps, self._stats(preps, res2.theta, res2.pieces), sigma, res2.theta)
        delta = chi2_alt - chi_best
        alternatives = []
        if abs(res2.theta[0] - res.theta[0]) >= 0.5 * self.ambiguity_separation_m and delta < self.ambiguity_chi2:
            flags.append('multimodal')
            alternatives.append(dict(location_m=float(res2.theta[0]), relative_speed_mps=float(res2.theta[1]),
                                     onset_shift_s=float(res2.theta[2]), delta_chi2=float(delta)))
        return res, sigma, stats, alternatives, told

    def _quality_flags(self, res: LMResult, stats, sig: np.ndarray, statistical: np.ndarray, degenerate: bool,
                       flags: List[str]) -> bool:
        """Append the fit's flags: parameters at their bounds, its conditioning
        (``conditioning_flag``), not converged, and each sensor's high residual; returns
        whether it converged."""
        theta = res.theta
        lo, hi = self.bounds_location_m
        vlo, vhi = self.bounds_speed_mps
        span_x = hi - lo
        tolx = 1e-3 * span_x
        at_bound = bool(theta[0] <= lo + tolx or theta[0] >= hi - tolx
                        or theta[1] <= vlo * (1 + 1e-3) or theta[1] >= vhi * (1 - 1e-3))
        shift_at_bound = bool(self.max_onset_shift_s > 0 and abs(theta[2]) >= self.max_onset_shift_s * (1 - 1e-3))
        flags.extend(name for name, on in (('at_bound', at_bound), ('shift_at_bound', shift_at_bound)) if on)
        conditioning = conditioning_flag(degenerate, sig[:2], np.sqrt(np.diag(statistical)[:2]),
                                         float(theta[1]), span_x, pinned=at_bound or shift_at_bound)
        if conditioning:
            flags.append(conditioning)
        converged = bool(res.success and res.status > 0 and np.all(np.isfinite(theta)))
        if not converged:
            flags.append('not_converged')
        for name, st in stats.items():
            if st['rel'] > self.high_residual_fraction:
                flags += ['high_residual', f'high_residual:{name}']
        return converged


def rigid_part_of(forward: Any) -> Optional[Callable[[float, float, np.ndarray], Dict[str, np.ndarray]]]:
    """The rigid-body part of ``forward`` when it is the ``waveforms`` method of
    a Kawazoe predictor (an object with public ``shock_state(x, v)`` giving the
    half-sine contact and ``rigid_accel_per_force(x)``), else None: the grip's
    response is the half-sine force times the rigid-body acceleration per
    newton, plus the modal part (Eq 27-30). Only the grip uses it by default:
    a tissue-filtered wrist is not 'pulse x constant + modes'."""
    owner = getattr(forward, '__self__', None)
    if owner is None or getattr(forward, '__name__', '') != 'waveforms':
        return None
    shock_state = getattr(owner, 'shock_state', None)
    per_force = getattr(owner, 'rigid_accel_per_force', None)
    if not (callable(shock_state) and callable(per_force)):
        return None

    def rigid(x: float, v: float, t: np.ndarray) -> Dict[str, np.ndarray]:
        state = shock_state(x, v)
        t_c, s0 = float(state.contact.contact_time_s), float(state.peak_force_n)
        pulse = np.where((t >= 0.0) & (t <= t_c), s0 * np.sin(np.pi * np.clip(t, 0.0, t_c) / t_c), 0.0)
        return {name: pulse * float(k) for name, k in per_force(x).items()}

    return rigid


def make_estimator(predictor: Any, bounds_location_m: Optional[Tuple[float, float]] = None,
                   **kwargs: Any) -> ImpactEstimator:
    """An ImpactEstimator on ``predictor.waveforms`` (a
    ``racket_impact_ros.model.predictor.Predictor`` or anything with the same
    ``waveforms(location_m, relative_speed_mps, t_s)`` method). Location
    bounds default to the racket face along the long axis
    (face centre +- face half length, from ``predictor.racket``).

    The surrogate tables are cached on disk under ``predictor_cache_key``
    (unless ``cache_key`` is given, ``cache=False`` or
    ``RACKET_IMPACT_CACHE=0``; see ``ImpactEstimator``)."""
    if 'cache_key' not in kwargs:
        kwargs['cache_key'] = predictor_cache_key(predictor)
    if bounds_location_m is None:
        racket = getattr(predictor, 'racket', None)
        if racket is None:
            raise ValueError('make_estimator: give bounds_location_m (the predictor has no .racket)')
        centre = float(racket.face_centre_from_grip_end_m)
        half = float(racket.face_half_length_m)
        bounds_location_m = (centre - half, min(centre + half, float(racket.length_m)))
    return ImpactEstimator(predictor.waveforms, bounds_location_m, **kwargs)
