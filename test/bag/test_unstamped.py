"""Sensor streams whose driver leaves header.stamp at 0 (bag.unstamped): stamped on receipt,
offline from the bag's receive times, so a session recorded that way is read back on the
recorder's clock with its transport jitter and its impacts are still found."""
from __future__ import annotations

import numpy as np
import pytest

from racket_impact_ros.bag.encodings import (EncodingError, decode_block, decode_imu, encode_block, encode_imu,
                                             peek_stamp_ns)
from racket_impact_ros.bag.reader import open_bag
from racket_impact_ros.bag.unstamped import LOSS_RUN, ArrivalClock, Restamper, with_stamp
from racket_impact_ros.bag.writer import BagWriter
from racket_impact_ros.streams import SENSOR_TOPICS, SampleBlock


def block(stamp_ns: int, n: int = 200, rate_hz: float = 20000.0) -> bytes:
    offsets = (np.arange(n) / rate_hz).astype(np.float32)
    return encode_block(SampleBlock('grip', 'grip_accel_link', stamp_ns, offsets, np.ones((n, 3))))


def test_a_stamped_stream_passes_and_a_first_zero_stamp_is_kept():
    """A session clock starting at 0 stamps its first message 0: that is not a missing stamp.
    The zero-stamped first message is held until the next message shows a stamp."""
    stamper = Restamper('block')
    first, second = block(0), block(10_000_000)
    assert stamper(first, 9_950_000) == []
    assert stamper(second, 19_950_000) == [first, second]
    assert stamper(block(20_000_000), 29_950_000) == [block(20_000_000)]
    assert stamper.restamped == 0 and not stamper.unstamped
    alone = Restamper('imu')
    raw = encode_imu('wrist', 'wrist_accel_link', 0, (0.0, 0.0, 1.0))
    assert alone(raw, 5) == [] and alone.flush() == [raw] and alone.flush() == []


def test_zero_stamped_blocks_get_the_receive_time_of_their_last_sample():
    stamper = Restamper('block')
    assert stamper(block(0), 5_000_000_000) == []
    out = stamper(block(0), 7_000_000_000)
    assert stamper.unstamped and stamper.restamped == 2
    last = 9_950_000                                          # 199 samples at 20 kHz
    # each on its receipt less the last offset (float32 offsets: to 100 ns); the second's
    # delay is the first's, so the clock keeps it
    stamps = [decode_block(r).stamp_ns for r in out]
    np.testing.assert_allclose(stamps, [5_000_000_000 - last, 7_000_000_000 - last], atol=100)
    np.testing.assert_array_equal(decode_block(out[1]).accel, np.ones((200, 3)))


def test_zero_stamped_imu_messages_get_their_receive_time():
    stamper = Restamper('imu')
    raws = [encode_imu('wrist', 'wrist_accel_link', 0, (0.0, 0.0, float(k))) for k in range(3)]
    out = [r for k, raw in enumerate(raws) for r in stamper(raw, 1_700_000_000_000_000_000 + k * 1_000_000)]
    assert [peek_stamp_ns(r) for r in out] == [1_700_000_000_000_000_000 + k * 1_000_000 for k in range(3)]
    assert [decode_imu(r).accel[0, 2] for r in out] == [0.0, 1.0, 2.0]


def test_unreadable_messages_pass_through_for_their_decoder_to_report():
    stamper = Restamper('block')
    assert stamper(b'\x00', 1) == [b'\x00']
    stamper(block(0), 1)
    truncated = block(0)[:40]
    out = stamper(truncated, 2)
    assert out[-1] == truncated and len(out) == 2
    with pytest.raises(EncodingError, match='int32'):
        with_stamp(block(0), 2 ** 31 * 1_000_000_000)
    with pytest.raises(ValueError, match='encoding'):
        Restamper('string')


def arrival_times(clock, received, n, period_ns):
    """First-sample times the clock gives messages of ``n`` samples received at ``received``."""
    return np.array([clock.first_sample_ns(int(r), n, period_ns) for r in received], dtype=np.int64)


def test_the_arrival_clock_is_the_steady_clock_one_least_delay_late():
    """Blocks of a steady 20 kHz clock received 0.2-1.2 ms late (uniform), one block lost: the
    clock puts every block back on the steady clock, late by the least delay seen in its
    window once it has slewed there (a quarter period per block at most: no block overlaps
    the previous one or leaves a gap), and starts afresh after the loss (the lost block's
    samples missing, not closed up)."""
    rate, n, count = 20000.0, 200, 300
    period = 1e9 / rate
    rng = np.random.default_rng(7)
    first = 1_000_000_000 + np.round(np.arange(count) * n * period).astype(np.int64)
    keep = np.arange(count) != 150                                 # a block the recorder lost
    delays = rng.uniform(200_000, 1_200_000, count).astype(np.int64)
    received = (first + round((n - 1) * period) + delays)[keep]
    clock = ArrivalClock()
    got = arrival_times(clock, received, n, period)
    late = got - first[keep]
    assert clock.losses == 1
    steps = np.diff(got) - n * period
    jump = int(np.argmax(steps))                                   # the loss stays a gap, found
    assert 149 <= jump <= 149 + LOSS_RUN and steps[jump] >= n * period - 1_200_000   # LOSS_RUN blocks on
    others = np.delete(steps, jump)
    assert np.all(np.abs(others) <= 0.25 * period + 1)             # slewed: no overlap, no gap
    settled = np.r_[np.arange(100, 149), np.arange(250, count - 1)]  # 1 s after each start
    assert late[settled].min() >= 200_000 and late[settled].max() <= 320_000


def test_a_burst_from_a_busy_receiver_is_not_a_loss():
    """The receiver busy for 40 ms every 300 ms, the blocks that came meanwhile handed over
    together: their offsets rise and fall back by a block each, so no stretch restarts and
    every block stays where it belongs (late by the least delay)."""
    rate, n, count = 20000.0, 200, 600
    period = 1e9 / rate
    rng = np.random.default_rng(1)
    first = 1_000_000_000 + np.round(np.arange(count) * n * period).astype(np.int64)
    received = first + round((n - 1) * period) + rng.uniform(100_000, 600_000, count).astype(np.int64)
    for busy in np.arange(1_005_000_000, first[-1], 300_000_000):
        held = (received >= busy) & (received < busy + 40_000_000)
        received[held] = busy + 40_000_000 + np.arange(np.count_nonzero(held)) * 20_000
    clock = ArrivalClock()
    late = arrival_times(clock, received, n, period) - first
    assert clock.losses == 0
    assert late[100:].min() >= 100_000 and late[100:].max() <= 200_000


def test_a_stall_longer_than_the_window_is_not_taken_for_the_delay():
    """The receiver stalls for 0.8 s (longer than the clock's 0.5 s window), then drains
    what came meanwhile at 1 ms a block: the least offset must not age out to the held-up
    blocks' delay (the clock would jump 0.8 s ahead and then overlap its way back). Every
    block stays late by the least delay, on a steady clock, no loss declared."""
    rate, n, count = 20000.0, 200, 800
    period = 1e9 / rate
    rng = np.random.default_rng(1)
    first = 1_000_000_000 + np.round(np.arange(count) * n * period).astype(np.int64)
    received = first + round((n - 1) * period) + rng.uniform(100_000, 600_000, count).astype(np.int64)
    held = np.flatnonzero((received >= 3_000_000_000) & (received < 3_800_000_000))
    received[held] = 3_800_000_000 + np.arange(held.size) * 1_000_000
    received = np.maximum.accumulate(received)                     # nothing overtakes the backlog
    clock = ArrivalClock()
    got = arrival_times(clock, received, n, period)
    assert clock.losses == 0
    assert np.all(np.abs(np.diff(got) - n * period) <= 0.25 * period + 1)
    assert (got - first)[100:].max() <= 250_000                    # near the least of 0.1-0.6 ms


def test_an_imu_clock_learns_its_period_then_keeps_steady():
    """Per-sample messages at 1 kHz received 0-2 ms late: stamped on receipt (never going
    back) while the clock learns the period over its first second, then steady at it, late
    by the least delay of its window."""
    rng = np.random.default_rng(2)
    truth = 5_000_000_000 + np.arange(4000) * 1_000_000
    received = truth + rng.uniform(0, 2_000_000, truth.size).astype(np.int64)
    got = arrival_times(ArrivalClock(), received, 1, None)
    assert np.all(np.diff(got[:1000]) > 0)
    steps = np.diff(got[1600:])
    assert abs(float(np.median(steps)) - 1e6) < 100 and np.percentile(np.abs(steps - 1e6), 99) < 2e4
    late = (got - truth)[1600:]
    assert late.min() >= 0 and late.max() <= 60_000                # 500 draws a window: the least is near 0


def test_an_unstamped_bag_is_read_on_its_receive_times(tmp_path):
    """A 20 kHz grip in 10 ms blocks over 2 s, every header.stamp 0, received 0.2-1.2 ms after
    each block's last sample: read back, no step goes back, after a second the samples sit
    on a steady clock one least delay late, the rate is the sensor's, and the reader says
    what it did."""
    rate, n, blocks = 20000.0, 200, 200
    start = 1_700_000_000_000_000_000
    rng = np.random.default_rng(4)
    delays = rng.uniform(200_000, 1_200_000, blocks).astype(np.int64)
    true_times = start + np.round(np.arange(n * blocks) * 1e9 / rate).astype(np.int64)
    with BagWriter(tmp_path / 'bag', 'mcap') as w:
        w.add_topic(SENSOR_TOPICS['grip'], 'sensor_msgs/PointCloud2')
        for k in range(blocks):
            last = true_times[(k + 1) * n - 1]
            w.write(SENSOR_TOPICS['grip'], int(last + delays[k]), block(0, n, rate))
    with open_bag(tmp_path / 'bag') as bag:
        grip = bag.read_sensor_streams()['grip']
        assert any(f'{blocks} message(s) without a header stamp' in m for m in bag.warnings)
    assert grip.times_ns.shape == true_times.shape
    assert np.all(np.diff(grip.times_ns) > 0.7 / rate * 1e9) and not any('non-increasing' in m for m in bag.warnings)
    late = (grip.times_ns - true_times)[100 * n:]                  # after the first second
    assert late.min() >= delays.min() - 20 and late.max() <= 320_000   # float32 offsets: ns
    assert grip.sample_rate_hz == pytest.approx(rate, rel=1e-6)
