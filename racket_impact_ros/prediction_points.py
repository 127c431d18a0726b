"""The predictor at an inverse estimate, and the 1-sigma of its scalars (ROS-free).

The record's ``prediction`` is the predictor at the estimated (location, relative speed);
``prediction_sigma`` propagates the estimate's 2x2 covariance linearly through the
predictor by central differences: four more predictions, half a sigma away in location
and in speed. :func:`sigma_points` makes the five predictions (all that depends on the
predictor) and :func:`sigma_of` combines them with a covariance, so that the predictions
can be made elsewhere while the estimate is being finished (``prediction_helper``): the
difference steps are set by the fit's statistical covariance, known before the
estimator's consistency refits, and the result does not depend on where they ran.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from racket_impact_ros.model.predictor import DEFAULT_DURATION_S, Prediction, Predictor

#: the perturbed predictions search their peaks up to the last lobe of the central
#: prediction reaching this fraction of its peak (a step of half a sigma cannot double a
#: lobe), times PEAK_HORIZON_FACTOR plus PEAK_HORIZON_MARGIN_S (s); see peak_horizon_s
PEAK_RIVAL_FRACTION = 0.5
PEAK_HORIZON_FACTOR = 1.25
PEAK_HORIZON_MARGIN_S = 0.003
#: Prediction scalars whose uncertainty is propagated from the estimate.
SIGMA_KEYS = ('cor_e_r', 'rebound_power_coefficient_e', 'ball_speed_out_mps', 'contact_time_s', 'peak_force_N',
              'reduced_mass_kg', 'grip_peak_accel_mps2', 'wrist_peak_accel_mps2', 'elbow_peak_accel_mps2')
#: Smallest difference steps: location (m), relative speed (m/s).
MIN_STEPS = (1e-3, 0.05)


@dataclass
class SigmaPoints:
    """The five predictions of ``prediction_sigma``.

    location_m, relative_speed_mps: where (m from the grip end, m/s); centre: the record's
    prediction there; steps: difference steps (location m, speed m/s), None when the
    covariance was not finite (no sigma); values: per key of SIGMA_KEYS the predictions'
    values at +x, -x, +v, -v (None where a prediction lacks it); speed_span_mps: relative
    speed of the +v prediction minus that of the -v one; roll_compliance_per_kg: the off-axis
    hit's roll compliance every prediction was made with (1/kg, ``Predictor.predict``).
    """

    location_m: float
    relative_speed_mps: float
    centre: dict
    steps: Optional[Tuple[float, float]] = None
    values: Optional[Dict[str, Tuple[Optional[float], ...]]] = None
    speed_span_mps: float = 0.0
    roll_compliance_per_kg: float = 0.0


def prediction_record(prediction: Prediction) -> dict:
    """The event's ``prediction`` object from a Prediction (inputs dropped, speeds named)."""
    record = prediction.to_dict(include_inputs=False)
    record['ball_speed_in_mps'] = prediction.ball_speed_in_mps
    record['racket_speed_mps'] = prediction.racket_speed_mps
    record['racket_speed_source'] = 'swing_model'
    return record


def peak_horizon_s(prediction: Prediction) -> float:
    """How long after contact (s) a slightly perturbed prediction's peaks can lie: every lobe
    that could become a peak (at least ``PEAK_RIVAL_FRACTION`` of the peak of ``prediction``,
    made with waveforms, on any sensor) lies before it, with a margin; at most the
    prediction's own duration."""
    t = prediction.t_s
    last = max(float(t[np.flatnonzero(np.abs(w) >= PEAK_RIVAL_FRACTION * np.max(np.abs(w)))[-1]])
               for w in prediction.waveforms.values())
    return min(prediction.duration_s, PEAK_HORIZON_FACTOR * last + PEAK_HORIZON_MARGIN_S)


def prediction_at(predictor: Predictor, support: str, location_m: float, relative_speed_mps: float,
                  duration_s: float = DEFAULT_DURATION_S, waveforms: bool = False,
                  roll_compliance_per_kg: float = 0.0) -> Prediction:
    """Predictor output for a stroke at ``location_m`` (m from the grip end) with relative speed
    ``relative_speed_mps`` (m/s): the racket speed at the point from the swing model, the ball
    the rest; peaks over ``duration_s`` (s) after contact; rebound numbers for ``support``;
    ``roll_compliance_per_kg`` for an off-axis hit (1/kg, ``Predictor.predict``)."""
    racket_speed = float(predictor.swing_speed_mps(np.asarray(location_m)))
    ball_speed = max(relative_speed_mps - racket_speed, 0.0)
    if ball_speed == 0.0:
        racket_speed = relative_speed_mps
    return predictor.predict(ball_speed_in_mps=ball_speed, racket_speed_mps=racket_speed, location_m=location_m,
                             support=support, duration_s=duration_s, waveforms=waveforms,
                             roll_compliance_per_kg=roll_compliance_per_kg)


def sigma_steps(covariance: np.ndarray) -> Optional[Tuple[float, float]]:
    """Difference steps (location m, speed m/s): half the 1-sigma of the 2x2 (location,
    speed) block of ``covariance``, at least MIN_STEPS; None when it is not finite."""
    cov = np.asarray(covariance, dtype=float)[:2, :2]
    if not np.all(np.isfinite(cov)):
        return None
    return (max(MIN_STEPS[0], 0.5 * float(np.sqrt(max(cov[0, 0], 0.0)))),
            max(MIN_STEPS[1], 0.5 * float(np.sqrt(max(cov[1, 1], 0.0)))))


@dataclass
class SigmaPlan:
    """The central prediction of a SigmaPoints and where its four difference points lie.

    location_m, relative_speed_mps: the estimate (m from the grip end, m/s); centre: the
    record's prediction there; steps: difference steps (location m, speed m/s) or None (no
    difference points); points: the four (location m, relative speed m/s) of +x, -x, +v,
    -v; horizon_s: how far after contact (s) they search their peaks (``peak_horizon_s``);
    roll_compliance_per_kg: the off-axis hit's roll compliance of all five (1/kg).
    """

    location_m: float
    relative_speed_mps: float
    centre: dict
    steps: Optional[Tuple[float, float]] = None
    points: Tuple[Tuple[float, float], ...] = ()
    horizon_s: float = DEFAULT_DURATION_S
    roll_compliance_per_kg: float = 0.0


@dataclass
class PointValues:
    """One difference point's SIGMA_KEYS values (None where the prediction lacks one) and
    its relative speed (m/s)."""

    values: Dict[str, Optional[float]]
    relative_speed_mps: float


def sigma_plan(predictor: Predictor, support: str, location_m: float, relative_speed_mps: float,
               steps: Optional[Tuple[float, float]], roll_compliance_per_kg: float = 0.0) -> SigmaPlan:
    """The prediction at (location m, relative speed m/s) and, with ``steps``, the four
    difference points around it (location kept ``steps[0]`` inside the racket) with the
    peak horizon of the central prediction; all with an off-axis hit's roll compliance (1/kg)."""
    x, v, roll = float(location_m), float(relative_speed_mps), float(roll_compliance_per_kg)
    central = prediction_at(predictor, support, x, v, waveforms=True, roll_compliance_per_kg=roll)
    if steps is None:
        return SigmaPlan(x, v, prediction_record(central), roll_compliance_per_kg=roll)
    dx, dv = steps
    xc = min(max(x, dx), predictor.racket.length_m - dx)
    return SigmaPlan(x, v, prediction_record(central), (dx, dv),
                     ((xc + dx, v), (xc - dx, v), (xc, v + dv), (xc, max(v - dv, 0.1))), peak_horizon_s(central),
                     roll)


def difference_point(predictor: Predictor, support: str, plan: SigmaPlan, k: int) -> PointValues:
    """The SIGMA_KEYS values of the plan's difference point ``k`` (0..3: +x, -x, +v, -v),
    peaks searched up to the plan's horizon."""
    x, v = plan.points[k]
    prediction = prediction_at(predictor, support, x, v, plan.horizon_s,
                               roll_compliance_per_kg=plan.roll_compliance_per_kg)
    values: Dict[str, Optional[float]] = {}
    for key in SIGMA_KEYS:
        try:
            values[key] = float(prediction.value(key))
        except (TypeError, AttributeError):
            values[key] = None
    return PointValues(values, prediction.relative_speed_mps)


def assemble(plan: SigmaPlan, points: Sequence[PointValues]) -> SigmaPoints:
    """SigmaPoints from a plan and its four difference points (in plan order)."""
    if plan.steps is None:
        return SigmaPoints(plan.location_m, plan.relative_speed_mps, plan.centre,
                           roll_compliance_per_kg=plan.roll_compliance_per_kg)
    values = {key: None if any(p.values[key] is None for p in points) else tuple(p.values[key] for p in points)
              for key in SIGMA_KEYS}
    return SigmaPoints(plan.location_m, plan.relative_speed_mps, plan.centre, plan.steps, values,
                       points[2].relative_speed_mps - points[3].relative_speed_mps, plan.roll_compliance_per_kg)


def sigma_points(predictor: Predictor, support: str, location_m: float, relative_speed_mps: float,
                 steps: Optional[Tuple[float, float]], roll_compliance_per_kg: float = 0.0) -> SigmaPoints:
    """The prediction at (location m, relative speed m/s) and, with ``steps``, at the four
    difference points around it (``sigma_plan``, ``difference_point``), made in turn; with an
    off-axis hit's roll compliance (1/kg)."""
    plan = sigma_plan(predictor, support, location_m, relative_speed_mps, steps, roll_compliance_per_kg)
    return assemble(plan, [difference_point(predictor, support, plan, k) for k in range(len(plan.points))])


def sigma_of(points: SigmaPoints, covariance: np.ndarray) -> Optional[Dict[str, float]]:
    """1-sigma of the SIGMA_KEYS scalars: gradient from the central differences of ``points``
    through the 2x2 (location, speed) block of ``covariance``; None without steps or
    with a covariance that is not finite."""
    cov = np.asarray(covariance, dtype=float)[:2, :2]
    if points.steps is None or not np.all(np.isfinite(cov)):
        return None
    sigma = {}
    for key, vals in points.values.items():
        if vals is None:
            continue
        plus_x, minus_x, plus_v, minus_v = vals
        jac = np.array([(plus_x - minus_x) / (2 * points.steps[0]), (plus_v - minus_v) / points.speed_span_mps])
        sigma[key] = float(np.sqrt(max(jac @ cov @ jac, 0.0)))
    return sigma
