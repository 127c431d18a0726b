"""SensorBuffer: ordering, duplicates, gaps, NaN, saturation, clock jumps, stats."""
import numpy as np
import pytest

from racket_impact_ros.signal.ring_buffer import FLAG_GAP_BEFORE, FLAG_NONFINITE, FLAG_SATURATED, SensorBuffer
from racket_impact_ros.streams import SampleBlock

FS = 20000.0
T0 = 10**18


def blk(i0, n, fs=FS, acc=None, sensor='grip'):
    t = np.arange(n) / fs
    a = np.zeros((n, 3), np.float32) if acc is None else np.asarray(acc, np.float32)
    return SampleBlock(sensor, 'f', T0 + int(round(i0 / fs * 1e9)), t.astype(np.float32), a)


def test_in_order_blocks_rate_fill_and_stats():
    b = SensorBuffer('grip', capacity_s=0.5, reorder_s=0.0)
    for k in range(50):
        b.push(blk(200 * k, 200))
        b.commit()
    st = b.stats(now_ns=b.last_ns)
    assert st.samples_committed == 10000
    assert st.nominal_rate_hz == pytest.approx(FS, rel=1e-6)
    assert st.rate_hz == pytest.approx(FS, rel=1e-3)
    assert st.gaps == 0 and st.duplicates == 0 and st.out_of_order_dropped == 0
    assert 0.0 < st.fill_fraction <= 1.0
    assert not st.stale
    assert b.stats(now_ns=b.last_ns + int(1e9)).stale
    t, a, f = b.window(T0, T0 + int(0.1e9))
    assert t[0] >= T0 + int(0.5e9) - int(0.6e9)  # older samples rolled out of the 0.5 s ring


def test_single_sample_imu_blocks_rate_estimate():
    b = SensorBuffer('wrist', reorder_s=0.0)
    rng = np.random.default_rng(0)
    for k in range(2000):
        jit = int(rng.normal(0, 20_000))
        b.push(SampleBlock('wrist', 'f', T0 + k * 1_000_000 + jit, np.zeros(1, np.float32),
                           np.ones((1, 3), np.float32)))
    b.commit()
    assert b.nominal_rate_hz == pytest.approx(1000.0, rel=0.05)
    assert b.stats().samples_committed == 2000


def test_duplicates_dropped_and_counted():
    b = SensorBuffer('grip', reorder_s=0.0)
    b.push(blk(0, 200))
    b.commit()
    b.push(blk(0, 200))          # whole block re-sent
    b.push(blk(200, 200))
    b.commit()
    st = b.stats()
    assert st.duplicates == 200
    assert st.samples_committed == 400
    assert st.out_of_order_blocks == 0


def test_out_of_order_inserted_within_reorder_window():
    b = SensorBuffer('grip', reorder_s=0.02)
    b.push(blk(0, 200))
    b.push(blk(400, 200))
    b.push(blk(200, 200))        # late, but within 20 ms
    b.commit(final=True)
    t, _, _ = b.valid()
    assert np.all(np.diff(t) > 0) and t.shape[0] == 600
    st = b.stats()
    assert st.out_of_order_blocks == 1 and st.out_of_order_dropped == 0 and st.gaps == 0


def test_contiguous_blocks_committed_at_once_a_gap_held_for_the_late_block():
    """reorder_s only holds what follows a gap: in-order data are committed on arrival
    (no added latency), a block after a missing one waits, and the missing block that
    arrives within reorder_s is still inserted."""
    b = SensorBuffer('grip', reorder_s=0.02)
    b.push(blk(0, 200))
    b.commit()                   # no rate known yet: held like before
    b.push(blk(200, 200))
    b.commit()
    assert b.samples_committed == 0
    b.push(blk(400, 200))        # newest 29.95 ms: what is 20 ms older goes (rate now known)
    b.commit()
    first = b.samples_committed
    assert 0 < first < 600
    b.push(blk(600, 200))        # continues the committed samples without a gap
    c = b.commit()
    assert b.samples_committed == 800 and b.pending == 0
    assert int(c.times_ns[-1]) == T0 + int(round(799 / FS * 1e9))
    b.push(blk(1000, 200))       # block 800..999 missing: held
    b.commit()
    assert b.samples_committed == 800 and b.pending == 200
    b.push(blk(800, 200))        # the late block, within 20 ms: both committed, in order
    b.commit()
    t, _, _ = b.valid()
    assert b.samples_committed == 1200 and np.all(np.diff(t) > 0)
    st = b.stats()
    assert st.gaps == 0 and st.out_of_order_dropped == 0 and st.out_of_order_blocks == 1


def test_out_of_order_beyond_window_dropped_and_counted():
    b = SensorBuffer('grip', reorder_s=0.0)
    b.push(blk(0, 200))
    b.push(blk(400, 200))
    b.commit()
    b.push(blk(200, 200))        # too late: dropped
    b.commit()
    st = b.stats()
    assert st.out_of_order_dropped == 200 and st.out_of_order_blocks == 1
    assert st.gaps == 1 and st.missing_samples == 200
    assert b.out_of_order_in(T0 + int(0.0105e9), T0 + int(0.011e9))
    assert not b.out_of_order_in(T0 + int(0.025e9), T0 + int(0.03e9))


def test_gaps_nan_and_flags():
    b = SensorBuffer('grip', reorder_s=0.0)
    a = np.zeros((200, 3), np.float32)
    a[10] = np.nan
    a[11, 2] = np.inf
    b.push(blk(0, 200, acc=a))
    b.push(blk(250, 200))        # 50 samples missing
    b.commit()
    st = b.stats()
    assert st.nonfinite == 2
    assert st.gaps == 1 and st.missing_samples == 50
    t, acc, f = b.valid()
    assert np.isnan(acc[11]).all() and (f[10] & FLAG_NONFINITE) and (f[11] & FLAG_NONFINITE)
    assert f[200] & FLAG_GAP_BEFORE


def test_saturation_configured_range_and_flat_top():
    b = SensorBuffer('grip', saturation_mps2=490.0, reorder_s=0.0)
    a = np.zeros((200, 3), np.float32)
    a[50:55, 2] = 490.0
    b.push(blk(0, 200, acc=a))
    b.commit()
    assert b.stats().saturated == 5
    # no configured range: a flat-topped run at the running maximum
    b2 = SensorBuffer('grip', reorder_s=0.0)
    rng = np.random.default_rng(1)
    a = rng.normal(0, 1, (400, 3)).astype(np.float32)
    a[100:130, 2] = np.linspace(0, 600, 30)
    a[130:140, 2] = 612.5          # clipped
    a[140:170, 2] = np.linspace(600, 0, 30)
    b2.push(blk(0, 400, acc=a))
    b2.commit()
    _, _, f = b2.valid()
    sat = np.flatnonzero(f & FLAG_SATURATED)
    assert sat.min() >= 130 and sat.max() <= 139 and sat.shape[0] >= 8
    # a smooth large swing signal is not saturation
    b3 = SensorBuffer('grip', reorder_s=0.0)
    a = np.zeros((4000, 3), np.float32)
    a[:, 0] = 200 * np.sin(np.arange(4000) / 4000 * np.pi) + rng.normal(0, 0.5, 4000)
    b3.push(blk(0, 4000, acc=a))
    b3.commit()
    assert b3.stats().saturated == 0


def test_a_slow_quantised_axis_at_500_hz_is_not_saturation_across_blocks():
    """The swing's centripetal acceleration at 500 Hz: a 16-bit sensor's level (0.3 m/s^2 steps)
    held for several samples at its running maximum, the hold crossing a block boundary. Only a
    run entered by a steep step is clipped; a clipped shock at 500 Hz still is."""
    fs, lsb = 500.0, 0.2993
    t = np.arange(400) / fs
    level = -190.0 * np.sin(np.pi * t / t[-1]) ** 2            # the swing's omega^2 R, its maximum mid-way
    x = np.round(level / lsb) * lsb
    run = np.flatnonzero(x == x[np.argmax(np.abs(x))])
    assert run.size >= 3                                        # a flat run at the maximum
    a = np.zeros((400, 3), np.float32)
    a[:, 0] = x
    b = SensorBuffer('grip', reorder_s=0.0)
    cut = int(run[3])                          # a block boundary three samples into the run
    for i0, i1 in ((0, cut), (cut, 400)):
        b.push(SampleBlock('grip', 'f', T0 + int(round(i0 / fs * 1e9)), (t[i0:i1] - t[i0]).astype(np.float32),
                           a[i0:i1]))
        b.commit()
    assert b.stats().saturated == 0
    a[200:203, 2] = 1500.0                                      # a shock clipped on three samples
    a[199, 2], a[203, 2] = 400.0, 300.0
    b2 = SensorBuffer('grip', reorder_s=0.0)
    for i0, i1 in ((0, 201), (201, 400)):
        b2.push(SampleBlock('grip', 'f', T0 + int(round(i0 / fs * 1e9)), (t[i0:i1] - t[i0]).astype(np.float32),
                            a[i0:i1]))
        b2.commit()
    _, _, f = b2.valid()
    flagged = set(np.flatnonzero(f & FLAG_SATURATED).tolist())
    assert {201, 202} <= flagged <= {200, 201, 202}       # a committed block's samples are not re-flagged


def test_clock_jumps_forward_and_backward():
    b = SensorBuffer('grip', reorder_s=0.0, clock_jump_s=1.0)
    b.push(blk(0, 200))
    b.commit()
    b.push(blk(200 + int(5 * FS), 200))      # +5 s
    b.commit()
    st = b.stats()
    assert st.clock_jumps == 1 and st.missing_samples == 0
    e0 = b.epoch
    b.push(blk(0, 200))                       # driver restarted: time went back 5 s
    b.commit()
    assert b.epoch == e0 + 1 and b.stats().clock_jumps == 2
    assert b.stats().samples_committed == 600


def test_malformed_block_rejected():
    b = SensorBuffer('grip')
    with pytest.raises(ValueError):
        b.push(SampleBlock('grip', 'f', T0, np.zeros(3, np.float32), np.zeros((2, 3), np.float32)))
    assert b.stats().invalid_blocks == 1
