"""The one impact pipeline shared by the live nodes and offline analysis.

window (from the detector) -> measured metrics -> inverse estimate of impact
location and speed -> Kawazoe prediction at the estimate (and at the truth
when the simulator's ground truth is known) -> event record (JSON-ready dict,
schema ``racket_impact/event`` v1) + aligned predicted/measured waveforms.

Two stages, so that a live consumer can start the costly part early: the
inverse estimate and the prediction at it (:meth:`ImpactPipeline.estimate_window`,
with the prediction at the truth when its record is known by then) read only the
estimator's sensors up to its ``input_post_s_at(rate)`` after the onset (22.1 ms at
20 kHz), and can run on the detector's early window (of those sensors only, so a
lagging elbow stream does not hold it back) while the rest of the window is still
being recorded; :meth:`ImpactPipeline.process` then finishes the record from the whole window, reusing that stage only when its input samples are
exactly the whole window's (otherwise it estimates again), so both routes
give the same record.

No ROS imports: the impact node calls :meth:`ImpactPipeline.process` for each
window it detects; ``racket-impact analyze`` does the same over a bag.
"""
from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from racket_impact_ros import config, jsonutil
from racket_impact_ros.model.bending_wave import NYQUIST_FRACTION, WaveTravel
from racket_impact_ros.model.predictor import Predictor
from racket_impact_ros.model.reduced_mass import roll_compliance_per_kg
from racket_impact_ros.model.properties import Racket, SensorLayout
from racket_impact_ros.prediction_points import (PointValues, SigmaPlan, SigmaPoints, difference_point, prediction_at,
                                                 prediction_record, sigma_of, sigma_points, sigma_steps)
from racket_impact_ros.signal.detect import (DetectorConfig, EarlyWindow, ImpactDetector, ImpactWindow, SensorWindow,
                                             stream_blocks)
from racket_impact_ros.signal.inverse import Estimate, make_estimator
from racket_impact_ros.signal.orientation import mounted_shock_axes
from racket_impact_ros.signal.roll import (RollCorrection, corrected_estimate, roll_compliance_of, roll_correction,
                                          speed_scaled)
from racket_impact_ros.signal.stamp_delay import stamp_delays_s
from racket_impact_ros.signal.velocity_step import StepEstimator
from racket_impact_ros.signal.window_math import sampled_band_limited
from racket_impact_ros.streams import SENSORS, SHOCK_AXIS, SensorStream

EVENT_SCHEMA = 'racket_impact/event'
EVENT_VERSION = 1
#: Sample rate below which the contact (~4-5 ms) is not resolved for prediction.
MIN_FIDELITY_RATE_HZ = 5000.0
TRUTH_MATCH_S = 0.005
#: ... or this many sample periods of the window's slowest sensor, if longer: a slow sensor's
#: detected onset is good to a few samples only (at 500 Hz a zero-phase anti-alias filter
#: spreads the pulse up to ~13 ms ahead of the contact); strokes are seconds apart. At most
#: TRUTH_MATCH_MAX_S (a sensor claiming a wildly wrong rate must not widen it to seconds)
TRUTH_MATCH_SAMPLES = 8
TRUTH_MATCH_MAX_S = 0.05
#: The synthetic impact of ``ImpactPipeline.warm_up``: relative speed (m/s) and sample rate (Hz).
WARM_UP_SPEED_MPS = 30.0
WARM_UP_RATE_HZ = 20000.0
#: Early windows reach this far (s) past the estimator's input horizon (float-rounding room: two
#: samples at 20 kHz; a window that falls short anyway is estimated again from the whole window).
EARLY_WINDOW_MARGIN_S = 0.0001


@dataclass(frozen=True)
class PresetNames:
    """Names (or YAML files) of the presets the pipeline runs with."""

    racket: str = 'seed_graphite'
    ball: str = 'itf_standard'
    strings: str = 'nylon'
    arm: str = 'adult_male'
    layout: str = 'paper_layout'

    def resolve(self) -> dict:
        """The validated preset objects, keyed like Predictor's arguments."""
        return {kind: config.resolve(kind, getattr(self, kind)) for kind in ('racket', 'ball', 'strings', 'arm', 'layout')}


@dataclass
class ImpactResult:
    """One processed impact: the event record and its aligned waveforms.

    waveforms[sensor] = {'t_s': onset-relative times (s), 'measured': m/s^2,
    'predicted': m/s^2} on the shock axis; window_start_ns = first sample.
    """

    event: dict
    waveforms: Dict[str, Dict[str, np.ndarray]] = field(default_factory=dict)
    #: the event as JSON (``jsonutil.dumps``) when whoever made the result encoded it already
    #: (the live node's pipeline child does, off the node's interpreter lock); None: not yet
    encoded_event: Optional[str] = None

    def event_json(self) -> str:
        """The event record as JSON text."""
        return self.encoded_event if self.encoded_event is not None else jsonutil.dumps(self.event)


@dataclass
class WindowEstimate:
    """The estimate stage of one impact (:meth:`ImpactPipeline.estimate_window`).

    estimate: the inverse estimate, its own flags only; prediction / prediction_sigma:
    the predictor at the estimate and the propagated 1-sigma (None when the estimate is
    unusable); inputs: the samples it read, per sensor the estimator fits (times s after
    the onset, shock-axis m/s^2, rate Hz); elapsed_s: wall time of the stage (s);
    truth / prediction_at_truth: the truth record known when the stage ran and the
    predictor at it (None: none was known); cpu_s: CPU time of the thread that ran the
    stage (s; a prediction helper's work is not in it).
    """

    estimate: Estimate
    prediction: Optional[dict]
    prediction_sigma: Optional[dict]
    inputs: Dict[str, tuple]
    elapsed_s: float
    truth: Optional[dict] = None
    prediction_at_truth: Optional[dict] = None
    cpu_s: float = 0.0

    def read_the_same(self, inputs: Dict[str, tuple]) -> bool:
        """Whether ``inputs`` (same layout) hold exactly the samples this stage read."""
        if inputs.keys() != self.inputs.keys():
            return False
        return all(mine[2] == theirs[2] and np.array_equal(mine[0], theirs[0], equal_nan=True)
                   and np.array_equal(mine[1], theirs[1], equal_nan=True)
                   for mine, theirs in ((self.inputs[s], inputs[s]) for s in inputs))


class StageClock:
    """Wall time (``time.perf_counter``) and CPU time of the calling thread
    (``time.thread_time``) since it was made, both in s; the CPU clock is read inside
    the wall interval, so the CPU time never exceeds the wall time."""

    def __init__(self) -> None:
        self._wall0, self._cpu0 = time.perf_counter(), time.thread_time()

    def include(self, wall_s: float, cpu_s: float) -> None:
        """Count an earlier stage's wall and CPU time (s) as part of this interval."""
        self._wall0 -= wall_s
        self._cpu0 -= cpu_s

    def elapsed(self) -> Tuple[float, float]:
        """(wall s, CPU s) so far."""
        cpu = time.thread_time() - self._cpu0
        return time.perf_counter() - self._wall0, cpu


def _finite_or_none(value) -> Optional[float]:
    value = float(value)
    return value if np.isfinite(value) else None


#: Truth record fields the prediction at the truth and the report's errors read (racket_impact/truth v1).
TRUTH_NUMBERS = ('impact_time_ns', 'location_from_grip_end_m', 'relative_speed_mps', 'ball_speed_in_mps',
                 'racket_speed_mps')


def truth_usable(record: object) -> bool:
    """Whether a truth record has every number the pipeline and the report use."""
    try:
        return isinstance(record, dict) and all(np.isfinite(float(record[key])) for key in TRUTH_NUMBERS)
    except (KeyError, TypeError, ValueError):
        return False


class TruthIndex:
    """Ground-truth strokes looked up by impact time (simulated sessions)."""

    def __init__(self, records: Sequence[dict] = ()):
        self._records: List[dict] = []
        self.rejected = 0
        for record in records:
            self.add(record)

    def add(self, record: dict) -> bool:
        """Remember one truth record (schema racket_impact/truth); incomplete ones are counted and skipped."""
        if not truth_usable(record):
            self.rejected += 1
            return False
        self._records.append(record)
        return True

    def match(self, onset_ns: int, tolerance_s: float = TRUTH_MATCH_S) -> Optional[dict]:
        """The stroke whose impact time is nearest ``onset_ns`` within tolerance (s)."""
        best, best_dt = None, tolerance_s * 1e9
        for record in self._records:
            dt = abs(int(record['impact_time_ns']) - int(onset_ns))
            if dt <= best_dt:
                best, best_dt = record, dt
        return best

    def match_window(self, window: Union[ImpactWindow, EarlyWindow]) -> Optional[dict]:
        """The stroke of a detected window (ImpactWindow or EarlyWindow): nearest its onset within
        ``truth_tolerance_s``."""
        return self.match(window.onset_ns, truth_tolerance_s(window))


def truth_tolerance_s(window: Union[ImpactWindow, EarlyWindow]) -> float:
    """How far (s) a detected onset may lie from its stroke's impact time: ``TRUTH_MATCH_S``, or
    ``TRUTH_MATCH_SAMPLES`` periods of the window's slowest sensor if longer (at most
    ``TRUTH_MATCH_MAX_S``)."""
    windows = getattr(window, 'windows', None) or {}
    rates = [w.sample_rate_hz for w in windows.values() if w is not None and w.sample_rate_hz]
    if not rates:
        return TRUTH_MATCH_S
    return min(max(TRUTH_MATCH_S, TRUTH_MATCH_SAMPLES / min(rates)), TRUTH_MATCH_MAX_S)


def grip_wave_travel(racket: Racket, layout: SensorLayout) -> WaveTravel:
    """Bending-wave front travel from the face centre to the grip sensor (impacts spread over the face)."""
    return WaveTravel.for_racket(racket.flexural_rigidity_nm2, racket.mass_kg, racket.length_m,
                                 racket.face_centre_from_grip_end_m, layout.grip_sensor_from_grip_end_m,
                                 racket.face_half_length_m, layout.grip_sensor_bandwidth_hz)


def detector_config_for(objects: Dict[str, Any], cfg: Optional[DetectorConfig] = None) -> DetectorConfig:
    """``cfg`` (default ``DetectorConfig()``) with what the resolved presets ``objects`` (racket,
    layout: ``PresetNames.resolve()``) say and it leaves unset: the grip's bending-wave travel,
    the sensors' mounting axes and their stamp delays. The detector of an offline tool that
    needs no estimate (``racket-impact modes``) is the pipeline's with this."""
    cfg = cfg or DetectorConfig()
    layout = objects['layout']
    from_layout = {}
    if cfg.primary_wave is None and cfg.primary == 'grip':
        from_layout['primary_wave'] = grip_wave_travel(objects['racket'], layout)
    if not cfg.shock_axes:
        from_layout['shock_axes'] = mounted_shock_axes(layout)
    if not cfg.stamp_delays_s:
        from_layout['stamp_delays_s'] = stamp_delays_s(layout)
    return dataclasses.replace(cfg, **from_layout) if from_layout else cfg


class ImpactPipeline:
    """Detection-to-event processing for one racket/ball/strings/arm/layout."""

    def __init__(self, presets: PresetNames = PresetNames(), detector_config: Optional[DetectorConfig] = None,
                 support: str = 'free', early_windows: bool = False):
        """early_windows: have the detector hand out early windows reaching just past the
        estimator's input horizon for sensors at or above ``estimator.full_band_rate_hz``
        (for :meth:`estimate_window` while the window fills; live use), when that is shorter
        than the detector's post-trigger window."""
        self.presets = presets
        #: where the estimate stage's predictions are made while the estimate finishes (a
        #: ``prediction_helper.PredictionHelper``; None: in turn, in this process)
        self.prediction_helper = None
        self.objects = presets.resolve()
        self.predictor = Predictor(**self.objects)
        self.support = support
        racket = self.objects['racket']
        self.detector_config = detector_config_for(self.objects, detector_config)
        self.estimator = make_estimator(
            self.predictor,
            bounds_location_m=(racket.face_centre_from_grip_end_m - racket.face_half_length_m - 0.03,
                               min(racket.length_m - 0.005,
                                   racket.face_centre_from_grip_end_m + racket.face_half_length_m + 0.01)))
        early_post_s = self.estimator.input_post_s_at(self.estimator.full_band_rate_hz) + EARLY_WINDOW_MARGIN_S
        if early_windows and early_post_s < self.detector_config.post_trigger_s:
            self.detector_config = dataclasses.replace(self.detector_config, early_post_s=early_post_s,
                                                       early_sensors=tuple(self.estimator.sensors))

    def new_detector(self) -> ImpactDetector:
        """A fresh streaming detector with this pipeline's settings."""
        return ImpactDetector(self.detector_config)

    def estimate_window(self, window: Union[ImpactWindow, EarlyWindow],
                        truth: Optional[dict] = None) -> Optional[WindowEstimate]:
        """The estimate stage: inverse estimate and prediction at it, from the samples up to
        ``estimator.input_post_s_at(rate)`` after the onset of ``window`` (an ImpactWindow or
        the detector's EarlyWindow), and the prediction at ``truth`` when its record is known
        already. None for an early window that ends before a (slow) sensor's horizon: its
        estimate would not be the whole window's."""
        measured, times, rates = self._measured(window)
        if isinstance(window, EarlyWindow):
            reach = self.detector_config.early_post_s
            if any(self.estimator.input_post_s_at(rate) > reach for rate in rates.values()):
                return None
        return self._estimate_stage(self._estimate_inputs(measured, times, rates), truth,
                                    self._step_input(window, measured, times), self._roll_input(window))

    @functools.cached_property
    def step_estimator(self) -> StepEstimator:
        """The low-fidelity estimate from the grip's velocity step (``signal.velocity_step``),
        for sensors too slow for the inverse fit; built on first use (about 0.1 s)."""
        racket = self.objects['racket']
        return StepEstimator(self.predictor.waveforms, racket.face_centre_from_grip_end_m, racket.face_half_length_m,
                             bounds_speed_mps=self.estimator.bounds_speed_mps,
                             saturation_run=self.estimator.saturation_run)

    @staticmethod
    def _step_input(window, measured, times) -> Optional[tuple]:
        """(times s after the onset, shock-axis m/s^2, whether the detector found it saturated)
        of the grip's whole window, or None."""
        if 'grip' not in measured:
            return None
        return times['grip'], measured['grip'], 'saturated' in window.windows['grip'].flags

    def _roll_input(self, window) -> Optional[tuple]:
        """(times s after the onset, y-axis m/s^2) of the grip's window, for the roll
        correction of off-axis hits (``signal.roll``); None when the racket's roll inertia or
        the sensor's height is not known, or the grip is absent or too slow to resolve the
        contact."""
        data = window.windows.get('grip')
        if (self.objects['racket'].roll_inertia_kgm2 <= 0 or self.objects['layout'].grip_sensor_height_m == 0
                or data is None or len(data.times_s) == 0 or data.sample_rate_hz < MIN_FIDELITY_RATE_HZ):
            return None
        return np.asarray(data.times_s, dtype=np.float64), np.asarray(data.accel[:, 1], dtype=np.float64)

    def _roll_correction(self, roll_input: Optional[tuple], location_m: float,
                         speed_mps: float) -> Optional[RollCorrection]:
        """The roll correction at a fitted (location m, relative speed m/s): the contact's
        duration, impulse and apparent mass from the predictor there, the roll averaged after
        the detected onset plus that duration."""
        if roll_input is None:
            return None
        try:
            contact = self.predictor.shock_state(location_m, speed_mps).contact
        except ValueError:
            return None
        return roll_correction(roll_input[0], roll_input[1], height_m=self.objects['layout'].grip_sensor_height_m,
                               roll_inertia_kgm2=self.objects['racket'].roll_inertia_kgm2,
                               contact_time_s=contact.contact_time_s, impulse_ns=contact.impulse_ns,
                               ball_mass_kg=self.objects['ball'].mass_kg, reduced_mass_kg=contact.reduced_mass_kg,
                               saturation_run=self.estimator.saturation_run,
                               max_offset_m=self.objects['racket'].face_half_width_m)

    def _fallback_estimate(self, estimate: Estimate, step_input: Optional[tuple]) -> Estimate:
        """``estimate``, or, where the inverse fit could not be made because a sensor is too slow
        for it (``low_sample_rate``) and the grip's whole window is at hand, the step
        estimator's low-fidelity estimate (its flags: the fit's rate, missing-sensor and
        saturation flags, ``low_fidelity``, ``location_from_prior``)."""
        if estimate.ok or step_input is None or 'low_sample_rate' not in estimate.flags:
            return estimate
        kept = [f for f in estimate.flags if f in ('low_sample_rate', 'nan_samples') or
                f.startswith(('missing_sensor:', 'saturated:'))]
        return self.step_estimator.estimate(step_input[0], step_input[1], flags=kept, saturated=step_input[2])

    def _estimate_stage(self, inputs: Dict[str, tuple], truth: Optional[dict] = None,
                        step_input: Optional[tuple] = None, roll_input: Optional[tuple] = None) -> WindowEstimate:
        """The estimate stage on the samples ``_estimate_inputs`` selected (and at ``truth``).
        With a ``prediction_helper``, the predictions at the estimate are made there while the
        estimator finishes (its consistency refits) and the prediction at the truth is made here.
        step_input: the grip's whole window (``_step_input``), for ``_fallback_estimate``;
        roll_input: its y axis (``_roll_input``), for the fit's roll correction."""
        clock = StageClock()
        helper = self.prediction_helper
        submitted = []
        rolls: Dict[Tuple[float, float], Optional[RollCorrection]] = {}

        def roll_at(location_m: float, speed_mps: float) -> Optional[RollCorrection]:
            """The roll correction at a fitted (location, speed), made once per point."""
            if (location_m, speed_mps) not in rolls:
                rolls[(location_m, speed_mps)] = self._roll_correction(roll_input, location_m, speed_mps)
            return rolls[(location_m, speed_mps)]

        def start_predictions(location_m: float, speed_mps: float, covariance: np.ndarray) -> None:
            roll = roll_at(location_m, speed_mps)
            factor, compliance = (roll.speed_factor, roll.compliance_per_kg) if roll is not None else (1.0, 0.0)
            submitted.append(helper.submit(location_m, speed_mps * factor,
                                           sigma_steps(speed_scaled(covariance, factor)), compliance))

        estimate = self.estimator.estimate({s: i[0] for s, i in inputs.items()}, {s: i[1] for s, i in inputs.items()},
                                           {s: i[2] for s, i in inputs.items()},
                                           on_solution=start_predictions if helper is not None else None)
        roll = roll_at(estimate.location_m, estimate.relative_speed_mps) if estimate.ok else None
        if roll is not None:
            estimate = corrected_estimate(estimate, roll)
        estimate = self._fallback_estimate(estimate, step_input)
        at_truth = self._predict_at_truth(truth) if truth is not None else None
        points = helper.collect(self._difference_point) if any(submitted) else None
        prediction, sigma = self._predict_with_sigma(estimate, points) if estimate.ok else (None, None)
        wall_s, cpu_s = clock.elapsed()
        return WindowEstimate(estimate, prediction, sigma, inputs, wall_s, truth, at_truth, cpu_s=cpu_s)

    def warm_up(self, rate_hz: float = WARM_UP_RATE_HZ) -> ImpactResult:
        """Run both stages once on a synthetic impact and return its result: the forward
        model's own shock-axis waveforms for a hit at the face centre at ``WARM_UP_SPEED_MPS``,
        sampled at ``rate_hz`` over the detector's window; the estimate stage reads only its
        input horizon of it, as of an early window. A live node calls this before its first impact, which otherwise
        pays the first-call costs of the interpreter and the libraries (its early stage took
        39-54 ms in the node's child process against about 25 ms for the impacts after it)."""
        cfg = self.detector_config
        t = np.arange(-np.floor(cfg.pre_trigger_s * rate_hz), np.ceil(cfg.post_trigger_s * rate_hz) + 1) / rate_hz
        model = self.predictor.waveforms(self.objects['racket'].face_centre_from_grip_end_m, WARM_UP_SPEED_MPS, t)
        windows = {}
        for sensor in (s for s in cfg.sensors if s in model):
            accel = np.zeros((t.size, 3))
            accel[:, SHOCK_AXIS] = model[sensor]
            windows[sensor] = SensorWindow(sensor, t, accel, rate_hz, [], int(round(-cfg.pre_trigger_s * 1e9)),
                                           int(round(cfg.post_trigger_s * 1e9)))
        whole = ImpactWindow(impact_id=0, onset_ns=0, onset_uncertainty_s=0.0, trigger_ns=0, score=0.0,
                             primary_sensor=cfg.primary, flags=[], windows=windows)
        return self.process(whole, None, self.estimate_window(whole))

    def _estimate_inputs(self, measured, times, rates) -> Dict[str, tuple]:
        """Per sensor the estimator fits, (times s, shock-axis m/s^2, rate Hz) of the samples it reads."""
        out = {}
        for sensor in measured:
            if sensor not in self.estimator.sensors:
                continue
            keep = self.estimator.input_mask(times[sensor], rates[sensor])
            out[sensor] = (times[sensor][keep], measured[sensor][keep], rates[sensor])
        return out

    def process(self, window: ImpactWindow, truth: Optional[dict] = None,
                early: Optional[WindowEstimate] = None) -> ImpactResult:
        """Turn one detected window into an event record and waveforms.

        early: the estimate stage already run on this impact's early window; used only when
        it read exactly the samples this window holds up to the estimator's input horizon.
        """
        clock = StageClock()
        flags = list(window.flags)
        measured, times, rates = self._measured(window)
        low_rate = any(rate < MIN_FIDELITY_RATE_HZ for rate in rates.values())
        if low_rate and 'low_sample_rate' not in flags:
            flags.append('low_sample_rate')
        inputs = self._estimate_inputs(measured, times, rates)
        if early is None or not early.read_the_same(inputs):
            early = self._estimate_stage(inputs, truth, self._step_input(window, measured, times),
                                         self._roll_input(window))
        else:
            clock.include(early.elapsed_s, early.cpu_s)   # processing_time_s / processing_cpu_s: both stages
        estimate = dataclasses.replace(early.estimate, flags=tuple(dict.fromkeys([*flags, *early.estimate.flags])))
        flags.extend(f for f in estimate.flags if f not in flags)
        event = {
            'schema': EVENT_SCHEMA,
            'version': EVENT_VERSION,
            'impact_id': int(window.impact_id),
            'onset_ns': int(window.onset_ns),
            'window_start_ns': int(window.onset_ns - round(self.detector_config.pre_trigger_s * 1e9)),
            'pre_trigger_s': self.detector_config.pre_trigger_s,
            'detection': self._detection_json(window, rates),
            'estimate': estimate.to_dict(),
            'presets': dict(vars(self.presets)),
            'prediction': None,
            'prediction_sigma': None,
            'prediction_at_truth': None,
            'truth': truth,
            'measured': self._measured_metrics(window, measured, times),
            'flags': flags,
        }
        waveforms: Dict[str, Dict[str, np.ndarray]] = {}
        if estimate.ok:
            event['prediction'], event['prediction_sigma'] = early.prediction, early.prediction_sigma
            predicted = self._predicted_waveforms(estimate, times, rates)
            for sensor in times:
                waveforms[sensor] = {'t_s': times[sensor], 'measured': measured[sensor],
                                     'predicted': predicted[sensor]}
        else:
            flags.append('no_prediction')
            for sensor in times:
                waveforms[sensor] = {'t_s': times[sensor], 'measured': measured[sensor],
                                     'predicted': np.full_like(measured[sensor], np.nan)}
        event['waveform_stamps_ns'] = {sensor: int(window.onset_ns + round(float(w['t_s'][0]) * 1e9))
                                       for sensor, w in waveforms.items() if len(w['t_s'])}
        if truth is not None:
            event['prediction_at_truth'] = early.prediction_at_truth if early.truth == truth \
                else self._predict_at_truth(truth)
        wall_s, event['processing_cpu_s'] = clock.elapsed()
        event['processing_time_s'] = wall_s
        return ImpactResult(event=event, waveforms=waveforms)

    def _measured(self, window: ImpactWindow):
        """Shock-axis samples, onset-relative times and rates per present sensor."""
        measured, times, rates = {}, {}, {}
        for sensor, data in window.windows.items():
            if data is None or len(data.times_s) == 0:
                continue
            measured[sensor] = np.asarray(data.accel[:, SHOCK_AXIS], dtype=np.float64)
            times[sensor] = np.asarray(data.times_s, dtype=np.float64)
            rates[sensor] = float(data.sample_rate_hz)
        return measured, times, rates

    def _predicted_waveforms(self, estimate: Estimate, times: Dict[str, np.ndarray],
                             rates: Dict[str, float]) -> Dict[str, np.ndarray]:
        """Predicted shock-axis accelerations (m/s^2) at the estimate, at each sensor's sample times
        (s after the detected onset): one forward-model call (it gives every sensor) per distinct
        time axis, so that sensors sampled together (one acquisition clock, the usual case) share
        one call on their uniform axis, which the model evaluates by recurrence
        (``model.exponentials``) rather than one exponential per sample. Below
        ``MIN_FIDELITY_RATE_HZ`` the model is band-limited as the sensor samples it
        (``_model_on_axis``)."""
        axes: List[np.ndarray] = []
        axis_of: Dict[str, int] = {}
        for sensor, t in times.items():
            axis_of[sensor] = next((i for i, a in enumerate(axes) if np.array_equal(a, t)), len(axes))
            if axis_of[sensor] == len(axes):
                axes.append(t)
        slowest = [min(rates[s] for s, i in axis_of.items() if i == k) for k in range(len(axes))]
        models = [self._model_on_axis(estimate, axis, rate) for axis, rate in zip(axes, slowest)]
        return {sensor: models[i][sensor] for sensor, i in axis_of.items()}

    def _model_on_axis(self, estimate: Estimate, axis: np.ndarray, rate_hz: float) -> Dict[str, np.ndarray]:
        """The forward model at the estimate on one time axis (s after the onset) of a sensor
        sampling at ``rate_hz``: sampled directly, or, below ``MIN_FIDELITY_RATE_HZ``, low-passed
        first to the band a sampled sensor passes (``NYQUIST_FRACTION`` of its rate), so that it
        compares with what such a sensor records rather than with the model's aliases."""
        t = axis - estimate.onset_shift_s
        x, v, roll = estimate.location_m, estimate.relative_speed_mps, roll_compliance_of(estimate)
        if not 0.0 < rate_hz < MIN_FIDELITY_RATE_HZ or axis.size < 2:
            return self.predictor.waveforms(x, v, t, roll_compliance_per_kg=roll)
        return sampled_band_limited(lambda tt: self.predictor.waveforms(x, v, tt, roll_compliance_per_kg=roll), t,
                                    rate_hz, NYQUIST_FRACTION)

    @staticmethod
    def _detection_json(window: ImpactWindow, rates: Dict[str, float]) -> dict:
        return {
            'trigger_ns': int(window.trigger_ns),
            'onset_uncertainty_s': float(window.onset_uncertainty_s),
            'score': _finite_or_none(window.score),
            'sample_rate_hz': rates,
            'sensors_present': sorted(rates),
        }

    @staticmethod
    def _measured_metrics(window: ImpactWindow, measured, times) -> dict:
        """Peak (signed, largest magnitude) and its time per sensor after onset."""
        out = {}
        for sensor in SENSORS:
            if sensor not in measured:
                out[sensor] = None
                continue
            after = times[sensor] >= 0.0
            values = np.where(np.isfinite(measured[sensor]), measured[sensor], 0.0)
            if not after.any():
                out[sensor] = None
                continue
            index = int(np.argmax(np.abs(values) * after))
            out[sensor] = {
                'peak_mps2': float(values[index]),
                'abs_peak_mps2': float(abs(values[index])),
                'time_of_peak_s': float(times[sensor][index]),
                'flags': list(window.windows[sensor].flags),
            }
        return out

    def _predict_at(self, location_m: float, relative_speed_mps: float) -> dict:
        """The record's prediction at (location m, relative speed m/s), see ``prediction_points``."""
        return prediction_record(prediction_at(self.predictor, self.support, location_m, relative_speed_mps))

    def _difference_point(self, plan: SigmaPlan, k: int) -> PointValues:
        """This process's share of the prediction helper's work: difference point ``k`` of ``plan``."""
        return difference_point(self.predictor, self.support, plan, k)

    def _predict_with_sigma(self, estimate: Estimate, points: Optional[SigmaPoints] = None) -> tuple:
        """Prediction at the estimate and 1-sigma of its scalars (``prediction_points``): the
        difference steps from the fit's statistical covariance, the sigma from the estimate's
        covariance. points: the five predictions made already (by the prediction helper), used
        when they were made at this estimate with these steps."""
        x, v = float(estimate.location_m), float(estimate.relative_speed_mps)
        roll = roll_compliance_of(estimate)
        fit_cov = estimate.statistical_covariance if estimate.statistical_covariance is not None \
            else estimate.covariance
        steps = sigma_steps(fit_cov)
        if points is None or (points.location_m, points.relative_speed_mps, points.steps,
                              points.roll_compliance_per_kg) != (x, v, steps, roll):
            points = sigma_points(self.predictor, self.support, x, v, steps, roll)
        return points.centre, sigma_of(points, estimate.covariance)

    def _predict_at_truth(self, truth: dict) -> Optional[dict]:
        """Predictor output at the true location and speeds (separates model error); an off-axis
        hit with the roll compliance of the racket's own roll inertia (``roll_compliance_per_kg``)."""
        location = float(truth['location_from_grip_end_m'])
        racket = self.objects['racket']
        if not 0.0 < location < racket.length_m:
            return None
        try:
            prediction = self.predictor.predict(ball_speed_in_mps=float(truth['ball_speed_in_mps']),
                                                racket_speed_mps=float(truth['racket_speed_mps']),
                                                location_m=location, support=self.support, waveforms=False,
                                                roll_compliance_per_kg=roll_compliance_per_kg(
                                                    float(truth.get('lateral_offset_m') or 0.0),
                                                    racket.roll_inertia_kgm2))
        except ValueError:
            return None
        return prediction.to_dict(include_inputs=False)


def offline_block_s(config: DetectorConfig) -> float:
    """Block length (s) for pushing whole recordings through the streaming detector.

    Longer blocks cut the detector's per-call overhead (0.1 s blocks analyse
    about 2.6x faster than the 10 ms blocks of a live stream); the detection
    does not depend on the block length beyond float rounding of the sample
    times (onsets agree within ~10 ns) as long as one block is well inside
    ``max_wait_s``, after which a sensor whose block has not arrived yet is
    taken as lagging.
    """
    return min(0.1, max(0.01, 0.5 * config.max_wait_s))


def analyze_streams(pipeline: ImpactPipeline, streams: Dict[str, SensorStream], truth: Sequence[dict] = (),
                    block_s: Optional[float] = None) -> List[ImpactResult]:
    """Offline: the live path over whole recordings (blocks pushed in arrival order, then flushed).

    block_s: length of the pushed blocks (s); default ``offline_block_s``.
    """
    detector = pipeline.new_detector()
    if block_s is None:
        block_s = offline_block_s(pipeline.detector_config)
    index = TruthIndex(truth)
    results: List[ImpactResult] = []
    for block in stream_blocks(streams, block_s):
        detector.push(block)
        for window in detector.poll():
            results.append(pipeline.process(window, index.match_window(window)))
    for window in detector.flush():
        results.append(pipeline.process(window, index.match_window(window)))
    return results
