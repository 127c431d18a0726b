"""Streaming impact detection (pure numpy/scipy, no ROS imports).

One code path serves the live node and offline analysis::

    det = ImpactDetector(DetectorConfig())
    for block in blocks:            # any sensor, any block length, arrival order
        det.push(block)
        for impact in det.poll():   # live: poll after each message or on a timer
            ...
    rest = det.flush()              # end of stream

:func:`detect_offline` pushes a whole recording through exactly that path.

Method (per primary-capable sensor: ``primary`` and its ``fallback``; steps 1-5 are
:class:`racket_impact_ros.signal.trigger.BandEnergyTrigger`):

1. Causal band-pass (Butterworth, ``filter_order`` per edge, second-order
   sections, state kept across blocks) of all three axes, ``band_low_hz`` to
   ``band_high_hz`` (the upper edge is capped at 0.4 fs; with no room left it
   becomes a high-pass).  This removes gravity and swing accelerations (below
   ~30 Hz: attenuation > 70 dB at 20 Hz for 60 Hz / 4th order) and most of the
   broadband noise, while keeping the 4-5 ms contact pulse (most energy
   100-300 Hz) and the frame modes.
2. Short-time energy: sum of squares of the three band-passed axes, smoothed
   by a one-pole low-pass of time constant ``envelope_tau_s``.
3. Adaptive noise floor: median of the mean energy over frames of
   ``floor_frame_s``, over the last ``floor_window_s`` (robust to the impacts
   themselves, to ringing, and to slow noise changes).
4. Trigger when energy > max(threshold_ratio^2 * floor, min_trigger_mps2^2),
   i.e. band RMS above ``threshold_ratio`` times the floor RMS and above an
   absolute minimum.  Hysteresis: re-armed only once the refractory time has
   elapsed *and* the energy has stayed below release_ratio^2 * floor for
   ``release_hold_s``.
   Triggers are suppressed for ``settle_s`` after a stream start or a reset
   (gap longer than 4 periods: the filters restart from the first new sample).
5. Score: peak energy over floor within ``score_window_s`` after the trigger.
6. Onset refinement backwards from the trigger on the raw shock axis
   (:mod:`racket_impact_ros.signal.onset`): kink (baseline + ramp) fit,
   sub-sample.
7. Windows ``[onset - pre_trigger_s, onset + post_trigger_s]`` cut from every
   sensor's buffer on that sensor's own stamps, once the sensor's data covers
   the window end, or it is stale / never seen, or ``max_wait_s`` has passed
   on the session clock (then flagged).

Every step is a function of the committed sample sequence only, so the output
does not depend on block sizes or poll timing (exception: the timeout path
when one sensor's data arrives more than ``max_wait_s`` late).

The fallback sensor (wrist) runs the same front-end; its triggers are used
only when the primary has no valid samples around the trigger time (primary
missing, stopped or in a dropout) and no primary trigger lies within the
refractory time.

Clock used for timeouts and staleness: the newest committed stamp over all
sensors, or the ``now_ns`` given to :meth:`ImpactDetector.poll` if later.
"""
from __future__ import annotations

import dataclasses
import math
import time
from collections import deque
from dataclasses import dataclass, field, fields
from typing import Deque, Dict, List, Optional, Tuple

import numpy as np

from racket_impact_ros.model.bending_wave import WaveTravel
from racket_impact_ros.signal.onset import FRONT_METHODS, OnsetEstimate, pick_onset
from racket_impact_ros.signal.orientation import SHOCK_AXIS_CHOICES, racket_from_sensor
from racket_impact_ros.signal.ring_buffer import FLAG_GAP_BEFORE, FLAG_NONFINITE, FLAG_SATURATED, SensorBuffer
from racket_impact_ros.signal.stamp_delay import MAX_STAMP_DELAY_S, corrected, in_ns
from racket_impact_ros.signal.trigger import BandEnergyTrigger
from racket_impact_ros.streams import SENSORS, SHOCK_AXIS, SampleBlock, SensorStream

WINDOW_FLAGS = ('saturated', 'partial_window', 'missing', 'low_sample_rate', 'gap_in_window',
                'nan_in_window', 'out_of_order_input')

# field -> (low, high) inclusive ranges checked by DetectorConfig
_RANGES = {
    'pre_trigger_s': (0.0, 0.5),
    'post_trigger_s': (0.001, 2.0),
    'refractory_s': (0.005, 10.0),
    'band_low_hz': (1.0, 5000.0),
    'band_high_hz': (10.0, 1e5),
    'filter_order': (1, 8),
    'threshold_ratio': (1.5, 1e4),
    'release_ratio': (1.0, 1e4),
    'release_hold_s': (0.0, 1.0),
    'min_trigger_mps2': (0.0, 1e6),
    'envelope_tau_s': (1e-5, 0.05),
    'floor_window_s': (0.05, 30.0),
    'floor_frame_s': (1e-4, 0.1),
    'settle_s': (0.0, 1.0),
    'score_window_s': (0.0005, 0.1),
    'max_wait_s': (0.0, 5.0),
    'stale_after_s': (0.01, 60.0),
    'watermark_lag_s': (0.05, 60.0),
    'buffer_s': (0.1, 60.0),
    'reorder_s': (0.0, 1.0),
    'clock_jump_s': (0.01, 1e6),
    'low_sample_rate_hz': (0.0, 1e6),
    'onset_template_rate_hz': (0.0, 1e6),
    'flat_run': (2, 1000),
    'flat_min_mps2': (0.0, 1e6),
    'onset_fit_fraction': (0.05, 0.9),
    'onset_search_s': (0.001, 0.05),
    'onset_lookahead_s': (0.0005, 0.02),
    'contact_time_s': (0.0005, 0.05),
    'process_interval_s': (0.0, 1.0),
    'idle_process_interval_s': (0.0, 1.0),
    'bridge_gap_s': (0.0, 1.0),
    'early_post_s': (0.0, 2.0),
}


@dataclass
class DetectorConfig:
    """Detector parameters (SI units).  Invalid values raise ValueError naming the field."""

    sensors: Tuple[str, ...] = SENSORS
    primary: str = 'grip'
    fallback: Tuple[str, ...] = ('wrist',)
    #: 'newest': decisions (waits, staleness) on the newest stamp of any sensor (offline, in-order input);
    #: 'watermark': on the oldest newest-stamp of the sensors still delivering (live topics, whose
    #: arrival order across sensors is not guaranteed); a sensor counts as gone once its newest
    #: block is watermark_lag_s of wall-clock time older than the newest block of any sensor.
    clock: str = 'newest'
    watermark_lag_s: float = 2.0
    pre_trigger_s: float = 0.010
    post_trigger_s: float = 0.050
    refractory_s: float = 0.3
    band_low_hz: float = 60.0
    band_high_hz: float = 2000.0
    filter_order: int = 4
    threshold_ratio: float = 8.0
    release_ratio: float = 3.0
    #: how long the energy must stay below the release level to re-arm (s): about a period of
    #: the band's lower edge, so that a ringing tail's zero crossings do not re-arm the trigger
    release_hold_s: float = 0.02
    min_trigger_mps2: float = 15.0
    envelope_tau_s: float = 0.001
    floor_window_s: float = 1.0
    floor_frame_s: float = 0.005
    settle_s: float = 0.02
    score_window_s: float = 0.005
    max_wait_s: float = 0.25
    stale_after_s: float = 0.5
    buffer_s: float = 2.0
    reorder_s: float = 0.01
    clock_jump_s: float = 1.0
    low_sample_rate_hz: float = 5000.0
    #: below this rate (Hz) the onset is a half-sine template fitted to the first lobe, above it
    #: the kink fit (``signal.onset``): the lobe's rise, about half the 4-5 ms contact, then holds
    #: fewer than about 3 samples. The template assumes the handle's first lobe is the force's
    #: half-sine; a held frame's lobe is broader and later (on the lab simulator at 2-4 kHz the
    #: template's onsets came 1.1 ms late, the kink fit's within 0.45 ms on average)
    onset_template_rate_hz: float = 1500.0
    saturation_mps2: Dict[str, float] = field(default_factory=dict)
    flat_run: int = 3
    flat_min_mps2: float = 50.0
    expected_rates_hz: Dict[str, float] = field(default_factory=dict)
    onset_fit_fraction: float = 0.3
    onset_search_s: float = 0.006
    onset_lookahead_s: float = 0.003
    contact_time_s: float = 0.0045
    process_interval_s: float = 0.01
    #: the same while no impact is pending (no trigger being resolved): a trigger is then found at
    #: most about this long after its sample arrived, which with 10 ms blocks is still before an
    #: early window's horizon (``early_post_s``, 22.55 ms in the node); below process_interval_s
    #: counts as process_interval_s
    idle_process_interval_s: float = 0.02
    bridge_gap_s: float = 0.1
    #: > 0: also hand out early windows, [onset - pre_trigger_s, onset + early_post_s], as soon as
    #: every sensor's data reach their end (``ImpactDetector.take_early``); 0: none
    early_post_s: float = 0.0
    #: the sensors the early windows hold and wait for (those the early consumer reads, e.g. the
    #: estimator's); empty: every sensor. A lagging or absent sensor outside them holds back only
    #: the whole window, not the early one.
    early_sensors: Tuple[str, ...] = ()
    #: {sensor: its signed axis on the shock axis} for sensors not mounted with +z there
    #: (``signal.orientation``): their blocks are turned into the racket convention at push
    shock_axes: Dict[str, str] = field(default_factory=dict)
    #: {sensor: how late its stamps are (s)} for sensors with a known stamp delay
    #: (``signal.stamp_delay``): their blocks are moved back onto the racket clock at push
    stamp_delays_s: Dict[str, float] = field(default_factory=dict)
    #: bending-wave front travel from the impact to the primary sensor: the kink fit's onset
    #: (the front's arrival) is moved back by its delay to the contact start; None: no correction
    primary_wave: Optional[WaveTravel] = None

    def __post_init__(self):
        for f in fields(self):
            if f.name not in _RANGES:
                continue
            v = getattr(self, f.name)
            lo, hi = _RANGES[f.name]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
                raise ValueError(f'DetectorConfig.{f.name} must be a number in [{lo}, {hi}], got {v!r}')
        if self.band_high_hz <= self.band_low_hz:
            raise ValueError(f'DetectorConfig.band_high_hz must be > band_low_hz ({self.band_low_hz}), '
                             f'got {self.band_high_hz}')
        if self.early_post_s >= self.post_trigger_s:
            raise ValueError(f'DetectorConfig.early_post_s must be below post_trigger_s ({self.post_trigger_s}) '
                             f'or 0, got {self.early_post_s}')
        if self.release_ratio > self.threshold_ratio:
            raise ValueError(f'DetectorConfig.release_ratio must be in [1, threshold_ratio={self.threshold_ratio}], '
                             f'got {self.release_ratio}')
        if self.clock not in ('newest', 'watermark'):
            raise ValueError(f"DetectorConfig.clock must be 'newest' or 'watermark', got {self.clock!r}")
        if self.primary_wave is not None and not isinstance(self.primary_wave, WaveTravel):
            raise ValueError(f'DetectorConfig.primary_wave must be a WaveTravel or None, got {self.primary_wave!r}')
        self.sensors = tuple(self.sensors)
        self.fallback = tuple(self.fallback)
        if not self.sensors or len(set(self.sensors)) != len(self.sensors):
            raise ValueError(f'DetectorConfig.sensors must be non-empty and unique, got {self.sensors!r}')
        if self.primary not in self.sensors:
            raise ValueError(f'DetectorConfig.primary must be one of {self.sensors}, got {self.primary!r}')
        for s in self.fallback:
            if s not in self.sensors or s == self.primary:
                raise ValueError(f'DetectorConfig.fallback entries must be sensors other than the primary, got {s!r}')
        self.early_sensors = tuple(self.early_sensors)
        self.shock_axes = dict(self.shock_axes)
        for s, axis in self.shock_axes.items():
            if s not in self.sensors or axis not in SHOCK_AXIS_CHOICES:
                raise ValueError(f'DetectorConfig.shock_axes must map sensors of {self.sensors} to one of '
                                 f'{SHOCK_AXIS_CHOICES}, got {s!r}: {axis!r}')
        self.stamp_delays_s = dict(self.stamp_delays_s)
        for s, delay in self.stamp_delays_s.items():
            if s not in self.sensors or isinstance(delay, bool) or not isinstance(delay, (int, float)) \
                    or not abs(delay) <= MAX_STAMP_DELAY_S:
                raise ValueError(f'DetectorConfig.stamp_delays_s must map sensors of {self.sensors} to delays '
                                 f'within +-{MAX_STAMP_DELAY_S} s, got {s!r}: {delay!r}')
        if any(s not in self.sensors for s in self.early_sensors):
            raise ValueError(f'DetectorConfig.early_sensors must name sensors of {self.sensors}, '
                             f'got {self.early_sensors!r}')
        need = self.pre_trigger_s + self.post_trigger_s + self.max_wait_s + 0.1
        if self.buffer_s < need:
            raise ValueError(f'DetectorConfig.buffer_s must be >= pre + post + max_wait + 0.1 = {need:.3f} s, '
                             f'got {self.buffer_s}')
        for name, d in (('saturation_mps2', self.saturation_mps2), ('expected_rates_hz', self.expected_rates_hz)):
            lo, hi = (1.0, 1e7) if name == 'saturation_mps2' else (1.0, 1e6)
            for s, v in dict(d).items():
                if s not in self.sensors:
                    raise ValueError(f'DetectorConfig.{name} has unknown sensor {s!r} (sensors: {self.sensors})')
                if not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
                    raise ValueError(f'DetectorConfig.{name}[{s!r}] must be in [{lo}, {hi}], got {v!r}')


@dataclass
class SensorWindow:
    """One sensor's samples around an impact, on that sensor's own stamps.

    times_s: (N,) seconds relative to the impact onset; accel: (N, 3) m/s^2 in
    the sensor frame, NaN where the input was non-finite (see ``valid``).
    """

    sensor: str
    times_s: np.ndarray
    accel: np.ndarray
    sample_rate_hz: Optional[float]
    flags: List[str]
    start_ns: int
    end_ns: int

    @property
    def valid(self) -> np.ndarray:
        """(N,) bool: True where all three axes of ``accel`` are finite."""
        return np.isfinite(self.accel).all(axis=1)

    def __len__(self) -> int:
        return int(self.times_s.shape[0])


@dataclass
class ImpactWindow:
    """One detected impact with the aligned windows of every sensor."""

    impact_id: int
    onset_ns: int
    onset_uncertainty_s: float
    trigger_ns: int
    score: float
    primary_sensor: str
    windows: Dict[str, SensorWindow]
    flags: List[str]
    onset_method: str = 'ramp_fit'
    peak_band_mps2: float = 0.0


@dataclass
class EarlyWindow:
    """The first part of an impact's windows, [onset - pre_trigger_s, onset + early_post_s] on
    the early sensors (``DetectorConfig.early_sensors``, default every sensor), handed out
    before the whole window has closed (no impact id yet: the ImpactWindow emitted later has
    the same ``onset_ns``). Lets a consumer start work that
    reads only this part (the inverse estimate) while the rest of the window is recorded."""

    onset_ns: int
    windows: Dict[str, SensorWindow]


# --------------------------------------------------------------------------- detector
class _Candidate:
    __slots__ = ('sensor', 'info', 'trigger_ns', 'promoted', 'onset', 'windows', 'dropped', 'early_done')

    def __init__(self, sensor: str, info: dict, promoted: bool):
        self.sensor = sensor
        self.info = info
        self.trigger_ns = info['trigger_ns']
        self.promoted = promoted      # False for an undecided fallback trigger
        self.onset: Optional[OnsetEstimate] = None
        self.windows: Dict[str, SensorWindow] = {}
        self.dropped = False
        self.early_done = False


_FAR = 1 << 62


class ImpactDetector:
    """Streaming impact detector over the configured sensors (see module doc)."""

    def __init__(self, config: Optional[DetectorConfig] = None):
        self.cfg = cfg = config or DetectorConfig()
        self.buffers: Dict[str, SensorBuffer] = {
            s: SensorBuffer(s, capacity_s=cfg.buffer_s, expected_rate_hz=cfg.expected_rates_hz.get(s),
                            saturation_mps2=cfg.saturation_mps2.get(s), reorder_s=cfg.reorder_s,
                            clock_jump_s=cfg.clock_jump_s, stale_after_s=cfg.stale_after_s,
                            flat_run=cfg.flat_run, flat_min_mps2=cfg.flat_min_mps2)
            for s in cfg.sensors}
        self.frontends: Dict[str, BandEnergyTrigger] = {cfg.primary: BandEnergyTrigger(cfg.primary, cfg)}
        for s in cfg.fallback:
            # fallback triggers are only used after the primary's timeout: batch them
            self.frontends[s] = BandEnergyTrigger(s, cfg, batch_s=min(0.1, cfg.post_trigger_s + cfg.max_wait_s))
        self._cands: List[_Candidate] = []
        self._ready: List[ImpactWindow] = []
        self._early_ready: List[EarlyWindow] = []
        self._next_id = 0
        self._clock: Optional[int] = None
        self._arrival: Dict[str, float] = {}
        self._first_arrival: Optional[float] = None
        self._pending_limit = 4096
        self._primary_triggers: Deque[int] = deque(maxlen=64)
        self._newest_pushed: Optional[int] = None
        self._pushed: Dict[str, int] = {}            # newest stamp pushed per sensor
        self._processed_at: Optional[Tuple[int, int]] = None   # (newest, lowest) pushed at the last processing
        # 90 %: block stamps jitter, a 10 ms block may advance the input by a hair less than 10 ms
        self._interval = int(round(0.9 * cfg.process_interval_s * 1e9))
        self._idle_interval = max(self._interval, int(round(0.9 * cfg.idle_process_interval_s * 1e9)))
        self.processing_passes = 0
        self.unknown_sensor_blocks = 0
        self.invalid_blocks = 0
        self.fallback_used = 0
        self.fallback_suppressed = 0
        self.late_primary_suppressed = 0
        self._fallback_emitted: Deque[int] = deque(maxlen=64)
        self.emitted = 0
        self._pre = int(round(cfg.pre_trigger_s * 1e9))
        self._post = int(round(cfg.post_trigger_s * 1e9))
        self._wait = int(round(cfg.max_wait_s * 1e9))
        self._refr = int(round(cfg.refractory_s * 1e9))
        self._early = int(round(cfg.early_post_s * 1e9))
        #: the buffers the early windows wait for and hold
        self._early_buffers = {s: b for s, b in self.buffers.items() if not cfg.early_sensors or s in cfg.early_sensors}
        self._mounting = {s: racket_from_sensor(axis) for s, axis in cfg.shock_axes.items() if axis != '+z'}
        self._stamp_delays_ns = in_ns(cfg.stamp_delays_s)

    # ------------------------------------------------------------------ API
    def push(self, block: SampleBlock) -> None:
        """Queue one block (cheap); processing happens in poll()/flush() or when much is queued."""
        buf = self.buffers.get(block.sensor)
        if buf is None:
            self.unknown_sensor_blocks += 1
            return
        if self.cfg.clock == 'watermark':
            self._arrival[block.sensor] = time.monotonic()
            if self._first_arrival is None:
                self._first_arrival = self._arrival[block.sensor]
        mounting = self._mounting.get(block.sensor)
        if mounting is not None:
            block = self._to_racket_frame(block, *mounting)
        delay_ns = self._stamp_delays_ns.get(block.sensor)
        if delay_ns is not None:
            block = corrected(block, delay_ns)
        try:
            buf.push(block)
        except ValueError:
            self.invalid_blocks += 1
            return
        newest = buf._newest_seen
        if newest is not None:
            self._pushed[block.sensor] = newest
            if self._newest_pushed is None or newest > self._newest_pushed:
                self._newest_pushed = newest
        if buf.pending > self._pending_limit:
            self._process(False)

    @staticmethod
    def _to_racket_frame(block: SampleBlock, index: np.ndarray, sign: np.ndarray) -> SampleBlock:
        """``block`` with its acceleration turned from the sensor's mounting into the racket
        convention (a malformed array is passed on as it is, for the buffer to reject)."""
        accel = block.accel
        if not (isinstance(accel, np.ndarray) and accel.ndim == 2 and accel.shape[1] == 3):
            return block
        return dataclasses.replace(block, accel=(accel[:, index] * sign).astype(np.float32, copy=False))

    def poll(self, now_ns: Optional[int] = None) -> List[ImpactWindow]:
        """Impacts whose windows have closed on every present sensor (or timed out).

        New samples are processed once the input has advanced by about
        ``process_interval_s`` since the last processing (``idle_process_interval_s``
        while no impact is pending), on its newest sensor or on its most lagging one
        (bounds the per-message cost of 1-sample Imu streams, and of 10 ms blocks between
        impacts; the lagging sensor's block is the one that completes a window, so it is
        processed when it arrives, not a block later).
        """
        interval = self._interval if self._cands else self._idle_interval
        if self._newest_pushed is not None and (
                self._processed_at is None or now_ns is not None or
                self._newest_pushed - self._processed_at[0] >= interval or
                not 0 <= min(self._pushed.values()) - self._processed_at[1] < interval):
            self._process(False)
        if self._ready or self._cands:
            self._advance(now_ns)
        out, self._ready = self._ready, []
        return out

    def take_early(self) -> List[EarlyWindow]:
        """Early windows found by the last poll()s (``early_post_s`` > 0), oldest first.

        One per impact at most, and only when every sensor's data covered its end before the
        whole window did (otherwise the ImpactWindow is the first the consumer sees of it).
        """
        out, self._early_ready = self._early_ready, []
        return out

    def flush(self) -> List[ImpactWindow]:
        """End of stream: commit everything, resolve every pending impact."""
        self._process(True)
        for fe in self.frontends.values():
            fe.close_scores()
        self._advance(None, final=True)
        out, self._ready = self._ready, []
        return out

    def stats(self, now_ns: Optional[int] = None) -> dict:
        """Diagnostics as a plain dict: per-sensor buffer stats, impact and processing counters, and
        the detector clock ``clock_ns`` (ns: ``now_ns`` if given, but not before the newest committed
        stamp; otherwise the stream or watermark clock)."""
        clock = self._now(now_ns)
        return {
            'sensors': {s: b.stats(clock).as_dict() for s, b in self.buffers.items()},
            'impacts_emitted': self.emitted,
            'impacts_pending': sum(1 for c in self._cands if not c.dropped),
            'processing_passes': self.processing_passes,
            'fallback_used': self.fallback_used,
            'fallback_suppressed': self.fallback_suppressed,
            'late_primary_suppressed': self.late_primary_suppressed,
            'unknown_sensor_blocks': self.unknown_sensor_blocks,
            'invalid_blocks': self.invalid_blocks,
            'filter_restarts': {s: fe.n_resets for s, fe in self.frontends.items()},
            'too_slow_to_detect': sorted(s for s, fe in self.frontends.items() if not fe.usable),
            'clock_ns': clock,
            'primary_active': not self.buffers[self.cfg.primary].is_stale(clock),
        }

    # ------------------------------------------------------------------ internals
    def _now(self, now_ns: Optional[int]) -> Optional[int]:
        if now_ns is None:
            return self._watermark() if self.cfg.clock == 'watermark' else self._clock
        return now_ns if self._clock is None else max(now_ns, self._clock)

    def _delivering(self, sensor: str) -> bool:
        """A sensor still delivering (watermark mode): its last block is at most watermark_lag_s of
        wall time older than the newest block of any sensor. Arrival gaps that every sensor shares
        (the node busy, or the whole stream paused) do not make a sensor stale; a sensor never seen
        counts as delivering until the others have delivered for watermark_lag_s."""
        if not self._arrival:
            return True
        latest = max(self._arrival.values())
        arrived = self._arrival.get(sensor, self._first_arrival)
        return latest - arrived <= self.cfg.watermark_lag_s

    def _watermark(self) -> Optional[int]:
        """Oldest newest-committed stamp over the sensors still delivering (None while one has none)."""
        if self._clock is None:
            return None
        lasts = []
        for sensor, buf in self.buffers.items():
            if not self._delivering(sensor):
                continue
            if buf.last_ns is None:
                return None  # a sensor about to deliver its first block: wait for it
            lasts.append(buf.last_ns)
        return min(lasts) if lasts else self._clock

    def _process(self, final: bool) -> None:
        self.processing_passes += 1
        if self._newest_pushed is not None:
            self._processed_at = (self._newest_pushed, min(self._pushed.values()))
        for s, buf in self.buffers.items():
            c = buf.commit(final)
            if len(c):
                last = int(c.times_ns[-1])
                self._clock = last if self._clock is None else max(self._clock, last)
            fe = self.frontends.get(s)
            if fe is None:
                continue
            for info in fe.process(c, buf, final):
                cand = _Candidate(s, info, promoted=(s == self.cfg.primary))
                if s == self.cfg.primary:
                    self._primary_triggers.append(cand.trigger_ns)
                    if self._covered_by_fallback(cand.trigger_ns):
                        continue  # this impact already went out from the fallback sensor: once only
                # keep candidates sorted by trigger time
                k = len(self._cands)
                while k > 0 and self._cands[k - 1].trigger_ns > cand.trigger_ns:
                    k -= 1
                self._cands.insert(k, cand)

    def _advance(self, now_ns: Optional[int], final: bool = False) -> None:
        clock = _FAR if final else self._now(now_ns)
        if clock is None:
            return
        cfg = self.cfg
        pbuf = self.buffers[cfg.primary]
        for cand in self._cands:
            if cand.dropped:
                continue
            if not cand.promoted:
                self._decide_fallback(cand, pbuf, clock)
                if not cand.promoted:
                    continue
            buf = self.buffers[cand.sensor]
            if cand.onset is None:
                if (buf.last_ns is not None and buf.last_ns >= cand.trigger_ns + int(cfg.onset_lookahead_s * 1e9)) \
                        or clock >= cand.trigger_ns + self._post + self._wait or final:
                    cand.onset = self._pick(cand, buf)
                else:
                    continue
            onset = cand.onset.onset_ns
            t0, t1 = onset - self._pre, onset + self._post
            if self._early and not cand.early_done and not final:
                self._cut_early(cand, onset, t0, t1)
            for s, b in self.buffers.items():
                if s in cand.windows:
                    continue
                if (b.last_ns is not None and b.last_ns >= t1) or b.last_ns is None or b.is_stale(clock) \
                        or clock >= t1 + self._wait or final:
                    cand.windows[s] = self._cut(b, s, onset, t0, t1)
        # emit the resolved prefix, in trigger order
        while self._cands:
            cand = self._cands[0]
            if cand.dropped:
                self._cands.pop(0)
                continue
            if not cand.promoted or cand.onset is None or len(cand.windows) < len(self.buffers):
                break
            if not cand.info['score_done'] and not final:
                break
            self._cands.pop(0)
            self._ready.append(self._emit(cand))

    def _decide_fallback(self, cand: _Candidate, pbuf: SensorBuffer, clock: int) -> None:
        T = cand.trigger_ns
        for other_t in self._primary_triggers:
            if abs(other_t - T) < self._refr:
                cand.dropped = True
                self.fallback_suppressed += 1
                return
        covered = pbuf.last_ns is not None and pbuf.last_ns >= T + self._post
        if covered:
            t, a, _ = pbuf.window(T - int(0.005e9), T + int(0.005e9))
            if t.shape[0] >= 3 and np.isfinite(a).all(axis=1).mean() > 0.5 and \
                    (pbuf.period_ns is None or np.max(np.diff(t)) < 4 * pbuf.period_ns):
                cand.dropped = True        # the primary saw this time and did not trigger
                self.fallback_suppressed += 1
                return
        if covered or pbuf.last_ns is None or pbuf.is_stale(clock) or clock >= T + self._post + self._wait:
            cand.promoted = True
            self.fallback_used += 1

    def _pick(self, cand: _Candidate, buf: SensorBuffer) -> OnsetEstimate:
        cfg = self.cfg
        T = cand.trigger_ns
        t, a, _ = buf.window(T - int(0.06e9), T + int(cfg.onset_lookahead_s * 1e9))
        fs = buf.nominal_rate_hz or 1000.0
        est = None
        if t.shape[0] >= 6:
            est = pick_onset(t, a[:, SHOCK_AXIS], T, fs, band_low_hz=cfg.band_low_hz,
                             fit_fraction=cfg.onset_fit_fraction, search_s=cfg.onset_search_s,
                             lookahead_s=cfg.onset_lookahead_s, low_rate_hz=cfg.onset_template_rate_hz,
                             contact_time_s=cfg.contact_time_s)
        if est is None:
            est = OnsetEstimate(T, max(2.0 / fs, cfg.onset_search_s / 2), 'trigger', 0.0, 0.0)
        if est.method in FRONT_METHODS and cand.sensor == cfg.primary and cfg.primary_wave is not None:
            est = dataclasses.replace(est, onset_ns=est.onset_ns - int(round(cfg.primary_wave.delay_s(fs) * 1e9)),
                                      uncertainty_s=math.hypot(est.uncertainty_s, cfg.primary_wave.sigma_s(fs)))
        return est

    def _cut_early(self, cand: _Candidate, onset: int, t0: int, t1: int) -> None:
        """Cut the early windows of the early sensors (``early_sensors``, default all) once
        their committed data reach onset + early_post_s, unless the whole window is complete
        by now anyway."""
        te = onset + self._early
        early = self._early_buffers
        if cand.windows or not early or any(b.last_ns is None or b.last_ns < te for b in early.values()):
            return
        cand.early_done = True
        if all(b.last_ns is not None and b.last_ns >= t1 for b in self.buffers.values()):
            return
        self._early_ready.append(EarlyWindow(int(onset), {s: self._cut(b, s, onset, t0, te) for s, b in early.items()}))

    def _cut(self, b: SensorBuffer, s: str, onset: int, t0: int, t1: int) -> SensorWindow:
        t, a, f = b.window(t0, t1)
        flags: List[str] = []
        fs = b.nominal_rate_hz
        if t.shape[0] == 0:
            flags.append('missing')
        else:
            if fs is None and t.shape[0] > 2:
                fs = float(1e9 / np.median(np.diff(t)))
            per = 1e9 / fs if fs else 0.0
            if t[0] > t0 + 1.5 * per or t[-1] < t1 - 1.5 * per:
                flags.append('partial_window')
            if t.shape[0] > 1 and (np.any(f[1:] & FLAG_GAP_BEFORE) or
                                   (per and np.max(np.diff(t)) > 1.5 * per)):
                flags.append('gap_in_window')
            if np.any(f & FLAG_NONFINITE):
                flags.append('nan_in_window')
            if np.any(f & FLAG_SATURATED):
                flags.append('saturated')
            if fs is not None and fs < 0.99 * self.cfg.low_sample_rate_hz:
                flags.append('low_sample_rate')
        if b.out_of_order_in(t0, t1):
            flags.append('out_of_order_input')
        return SensorWindow(s, (t - onset).astype(np.float64) * 1e-9, a.astype(np.float64), fs, flags, t0, t1)

    def _covered_by_fallback(self, trigger_ns: int) -> bool:
        """A primary trigger within the refractory time of an impact already emitted from a fallback
        sensor (the primary's data came too late for it): suppressed, counted."""
        if any(abs(trigger_ns - onset) < self._refr for onset in self._fallback_emitted):
            self.late_primary_suppressed += 1
            return True
        return False

    def _emit(self, cand: _Candidate) -> ImpactWindow:
        if cand.sensor != self.cfg.primary:
            self._fallback_emitted.append(int(cand.onset.onset_ns))
        flags = set()
        for s, w in cand.windows.items():
            # out-of-order drops noticed after the window was cut
            if 'out_of_order_input' not in w.flags and self.buffers[s].out_of_order_in(w.start_ns, w.end_ns):
                w.flags.append('out_of_order_input')
        for s, w in cand.windows.items():
            for fl in w.flags:
                if fl == 'missing':
                    flags.add(f'missing_sensor:{s}')
                else:
                    flags.add(fl)
        if 'missing' in cand.windows[cand.sensor].flags:
            flags.add(f'missing_sensor:{cand.sensor}')
        if cand.sensor != self.cfg.primary:
            flags.add(f'missing_sensor:{self.cfg.primary}')
        order = {k: i for i, k in enumerate(WINDOW_FLAGS)}
        flist = sorted(flags, key=lambda x: (order.get(x.split(':')[0], 99), x))
        iw = ImpactWindow(impact_id=self._next_id, onset_ns=int(cand.onset.onset_ns),
                          onset_uncertainty_s=float(cand.onset.uncertainty_s), trigger_ns=cand.trigger_ns,
                          score=float(cand.info['score']), primary_sensor=cand.sensor, windows=cand.windows,
                          flags=flist, onset_method=cand.onset.method,
                          peak_band_mps2=float(math.sqrt(max(cand.info['peak_env'], 0.0))))
        self._next_id += 1
        self.emitted += 1
        return iw


# --------------------------------------------------------------------------- offline
def stream_blocks(streams: Dict[str, SensorStream], block_s: float = 0.01) -> List[SampleBlock]:
    """Split streams into ~block_s blocks and merge them in stamp order (as a bag would hold them)."""
    heads = []
    for s, st in streams.items():
        if len(st.times_ns) == 0:
            continue
        rate = st.sample_rate_hz if st.sample_rate_hz and st.sample_rate_hz > 0 else 1000.0
        n = max(1, int(round(block_s * rate)))
        for k, b in enumerate(st.blocks(n)):
            # order by the time the block is complete (last sample)
            heads.append((int(b.stamp_ns + round(float(b.t_offset_s[-1]) * 1e9)), s, k, b))
    heads.sort(key=lambda h: (h[0], h[1], h[2]))
    return [h[3] for h in heads]


def detect_offline(streams: Dict[str, SensorStream], config: Optional[DetectorConfig] = None,
                   block_s: float = 0.01) -> List[ImpactWindow]:
    """Run the streaming detector over whole recordings (same code path as live)."""
    det = ImpactDetector(config)
    out: List[ImpactWindow] = []
    for i, b in enumerate(stream_blocks(streams, block_s)):
        det.push(b)
        if i % 16 == 15:
            out.extend(det.poll())
    out.extend(det.poll())
    out.extend(det.flush())
    return out
