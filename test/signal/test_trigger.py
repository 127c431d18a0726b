"""The band-pass energy trigger of one stream (racket_impact_ros.signal.trigger): its
noise floor is the band-passed noise power (from the filter's frequency response, not
its time-domain run), a contact pulse triggers within its first millisecond with a
score far above the floor, the refractory time merges pulses closer than it, and the
result does not depend on how the stream is cut into blocks."""
import types

import numpy as np
import pytest
from scipy import signal as sps

from racket_impact_ros.signal.detect import DetectorConfig
from racket_impact_ros.signal.ring_buffer import Committed
from racket_impact_ros.signal.trigger import BandEnergyTrigger

FS = 20000.0        # Hz
SIGMA = 1.0         # m/s^2 white noise per axis
T_C = 0.0045        # s, contact pulse duration
PEAK = 2000.0       # m/s^2, pulse peak on the shock axis


def _session(pulse_times_s, seconds=2.0, seed=3):
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    t = np.arange(n) / FS
    accel = rng.normal(0.0, SIGMA, (n, 3))
    accel[:, 2] += 9.81      # gravity: removed by the band-pass
    for tb in pulse_times_s:
        inside = (t >= tb) & (t < tb + T_C)
        accel[inside, 2] += PEAK * np.sin(np.pi * (t[inside] - tb) / T_C)
    return (t * 1e9).astype(np.int64), accel


def _run(times_ns, accel, block=None, cfg=None):
    trig = BandEnergyTrigger('grip', cfg or DetectorConfig())
    buf = types.SimpleNamespace(nominal_rate_hz=FS)
    flags = np.zeros(times_ns.shape[0], np.uint8)
    step = block or times_ns.shape[0]
    out = []
    for i in range(0, times_ns.shape[0], step):
        out += trig.process(Committed(times_ns[i:i + step], accel[i:i + step], flags[i:i + step], 0), buf)
    trig.close_scores()
    return out


def _band_noise_power(cfg: DetectorConfig) -> float:
    """3 axes x sigma^2 x the band-pass's mean power gain over 0..fs/2 (m^2/s^4)."""
    sos = sps.butter(cfg.filter_order, [cfg.band_low_hz, cfg.band_high_hz], 'bandpass', fs=FS, output='sos')
    _, h = sps.sosfreqz(sos, worN=1 << 16)
    return 3.0 * SIGMA ** 2 * float(np.mean(np.abs(h) ** 2))


def test_floor_is_the_band_noise_power_and_a_pulse_triggers_at_its_start():
    cfg = DetectorConfig()
    t_hit = 1.5
    times, accel = _session([t_hit])
    out = _run(times, accel)
    assert len(out) == 1
    cand = out[0]
    assert cand['floor'] == pytest.approx(_band_noise_power(cfg), rel=0.05)
    assert 0.0 <= cand['trigger_ns'] * 1e-9 - t_hit < 1e-3
    assert cand['score'] > 1e3 and cand['score_done']


def test_refractory_time_merges_close_pulses():
    cfg = DetectorConfig()
    close = _run(*_session([1.2, 1.2 + 0.5 * cfg.refractory_s]))
    apart = _run(*_session([1.2, 1.2 + 1.5 * cfg.refractory_s]))
    assert len(close) == 1
    assert [round(c['trigger_ns'] * 1e-9, 2) for c in apart] == [1.2, round(1.2 + 1.5 * cfg.refractory_s, 2)]


def test_no_trigger_on_noise_and_gravity_alone():
    assert _run(*_session([])) == []


@pytest.mark.parametrize('block', [97, 200, 1999])
def test_blocks_give_the_same_triggers(block):
    times, accel = _session([0.7, 1.6])
    whole = _run(times, accel)
    assert len(whole) == 2
    cut = _run(times, accel, block=block)
    assert [c['trigger_ns'] for c in cut] == [c['trigger_ns'] for c in whole]
    # the floor and score to rounding: numpy's pairwise sums may split a frame differently
    # with the array's alignment (one run in many gave them 1 ulp apart)
    np.testing.assert_allclose([(c['floor'], c['score']) for c in cut], [(c['floor'], c['score']) for c in whole],
                               rtol=1e-12, atol=0.0)


def test_stream_too_slow_for_the_band_never_triggers():
    cfg = DetectorConfig(band_low_hz=300.0)
    trig = BandEnergyTrigger('grip', cfg)
    buf = types.SimpleNamespace(nominal_rate_hz=500.0)   # 0.4 x 500 Hz = 200 Hz < 300 Hz
    n = 1000
    times = (np.arange(n) / 500.0 * 1e9).astype(np.int64)
    accel = np.zeros((n, 3))
    accel[500:503, 2] = 5000.0
    assert trig.process(Committed(times, accel, np.zeros(n, np.uint8), 0), buf) == []
    assert not trig.usable
