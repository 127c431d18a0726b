"""Sensor messages whose driver leaves ``header.stamp`` at zero, stamped on receipt (no ROS imports).

Some accelerometer drivers (a microcontroller bridge, a quick script) publish
Imu or block messages without stamping them: every ``header.stamp`` is 0.
Aligned on those stamps, a stream would be one instant, every sample a
duplicate. The only time such a message carries is when it was received,
the bag's receive time. ``Restamper`` stamps such messages from it, through
an ``ArrivalClock`` (``bag.reader``). The live node does not: its callback
times carry its own scheduling, and on a loaded machine the clock then
reported a stroke twice (README, "Unstamped sensors"); it names such a
sensor in its diagnostics instead.

A message is never received before its samples were taken, and a sensor
samples at a steady rate. So for the k-th sample of a stream (counted from
the start of a stretch) and its message's receive time r (the time of the
message's last sample, the moment it could go out),

    offset = r - k T          (T the sample period)

is the clock offset plus that message's transport delay, and its least value
over a running window (``WINDOW_S``, causal) is the offset plus the shortest
delay. The clock places each message's samples at that least offset + k T:
on a steady clock again, late by the shortest delay seen (the same for every
sensor received the same way). When that least delay changes (a shorter one
arrives, or the window's least one leaves it), the clock slews towards it by
at most ``SLEW`` of a sample period per message instead of jumping, so no
message overlaps the previous one (its samples would be dropped as out of
order) and none leaves a gap; a change beyond ``JUMP_S`` (a stream's first
messages delivered in a burst) is taken at once.

An offset that stays more than ``JUMP_S`` or half a message's length above
the least one for ``LOSS_RUN`` messages in a row, without falling, means
messages were lost: a new stretch starts there (a gap in the samples, as
there was in the data; the run's own messages are placed as if nothing was
lost); one raised by ``RESTART_S`` or more starts it at once (a driver that
paused or restarted). Messages held up and delivered in a burst (a busy
receiver) are raised too, but their offsets fall by about a message's
length each, and the clock places them where they belong; the least offset
ages out of the window only for one within ``JUMP_S`` of it, so a stall
longer than the window does not make the held-up messages' delay the
clock's.

T comes from a block's own ``t`` offsets; a per-sample Imu carries none, so
its clock first learns T from the receive times over ``LEARN_S`` of
messages, stamping them on receipt (never going back) until then.

A stamp of exactly 0 on one message is not proof of a missing stamp: a
session clock that starts at zero stamps its first message 0 (the
simulator's sessions do). So a stream counts as unstamped once two of its
messages are stamped 0; the first is held until the second decides.
"""
from __future__ import annotations

import math
from collections import deque
from typing import Deque, List, Optional, Tuple

import numpy as np

from racket_impact_ros.bag.encodings import EncodingError, decode_block, peek_stamp_ns, stamp_bytes

#: length (s) of the running window whose least offset the arrival clock takes
WINDOW_S = 0.5
#: an offset this far (s) above the window's least (or half a message's length, if more), LOSS_RUN
#: messages in a row, is a loss; a least offset that changes by more is taken at once, not slewed
JUMP_S = 0.002
#: receive intervals (s of messages) an Imu stream's clock learns its sample period from
LEARN_S = 1.0
#: the most the clock moves (fraction of a sample period) per message towards a changed least delay
SLEW = 0.25
#: messages in a row whose raised, not falling offset means messages were lost
LOSS_RUN = 5
#: an offset raised this much (s) is a driver that paused or restarted: a new stretch at once
RESTART_S = 1.0
_STAMP_OFFSET = 4          # after the CDR encapsulation header


def with_stamp(raw: bytes, stamp_ns: int) -> bytes:
    """``raw`` (a little-endian CDR message starting with a std_msgs/Header) with its
    header.stamp set to ``stamp_ns`` (ns); EncodingError outside the int32 seconds range."""
    stamp = stamp_bytes(stamp_ns)
    return raw[:_STAMP_OFFSET] + stamp + raw[_STAMP_OFFSET + len(stamp):]


class ArrivalClock:
    """The sample times of one steadily sampled stream from its messages' receive times
    (module docstring). ``losses`` counts the stretches started after lost messages."""

    def __init__(self) -> None:
        self.losses = 0
        self._origin: Optional[int] = None      # receive time (ns) the offsets are relative to
        self._count = 0                         # samples so far in this stretch
        self._mins: Deque[Tuple[float, float]] = deque()   # (receive ns rel., offset ns), offsets rising
        self._next = -math.inf                  # the next sample's time (ns rel.) on the present clock
        self._period: Optional[float] = None    # ns, learned (Imu) or given (block)
        self._learn: List[float] = []           # an Imu stream's first receive times (ns rel.)
        self._raised: List[float] = []          # offsets (ns) of the present run of raised messages

    def first_sample_ns(self, receive_ns: int, n_samples: int, period_ns: Optional[float]) -> int:
        """The time (ns) of the first of a message's ``n_samples`` samples, received at
        ``receive_ns``; ``period_ns``: the sample period if the message holds it (a block),
        None to learn it (Imu)."""
        if self._origin is None:
            self._origin = int(receive_ns)
        r = float(int(receive_ns) - self._origin)
        n = max(int(n_samples), 1)
        period = self._period if period_ns is None else float(period_ns)
        if period is None:
            period = self._learned(r)
        if period is None or not period > 0:
            first = max(r, self._next)           # on receipt, never going back
            self._next = first + 1.0
            return self._origin + int(round(first))
        self._period = period
        offset = r - (self._count + n - 1) * period
        fresh = not math.isfinite(self._next)   # the stream's first message: nothing to slew from
        if self._lost(offset, max(JUMP_S * 1e9, 0.5 * n * period)):
            self.losses += 1
            self._mins.clear()
            self._count = 0
            offset = r - (n - 1) * period
            fresh = True
        while self._mins and self._mins[-1][1] >= offset:
            self._mins.pop()
        self._mins.append((r, offset))
        self._expire(r)
        first = self._mins[0][1] + self._count * period
        if not fresh and abs(first - self._next) <= JUMP_S * 1e9:
            first = min(max(first, self._next - SLEW * period), self._next + SLEW * period)
        self._count += n
        self._next = first + n * period
        return self._origin + int(round(first))

    def _expire(self, r: float) -> None:
        """Drop the least offsets older than ``WINDOW_S``, but only for one at most ``JUMP_S``
        above it: a raised successor after a stall longer than the window (messages held up)
        must not become the clock's least delay; messages really lost end the stretch instead
        (``_lost``)."""
        while len(self._mins) > 1 and r - self._mins[0][0] > WINDOW_S * 1e9 \
                and self._mins[1][1] - self._mins[0][1] <= JUMP_S * 1e9:
            self._mins.popleft()

    def _lost(self, offset: float, threshold: float) -> bool:
        """Whether ``offset`` (ns) ends a run of ``LOSS_RUN`` raised offsets (beyond ``threshold``
        ns above the window's least) that did not fall over the run (a burst's fall by about a
        message each), or is raised by ``RESTART_S`` or more (the driver paused or restarted)."""
        if not self._mins or offset - self._mins[0][1] <= threshold:
            self._raised = []
            return False
        if offset - self._mins[0][1] >= RESTART_S * 1e9:
            self._raised = []
            return True
        self._raised.append(offset)
        if len(self._raised) < LOSS_RUN:
            return False
        flat = self._raised[-1] >= self._raised[0] - 0.5 * threshold
        self._raised = [] if flat else self._raised[1:]
        return flat

    def _learned(self, r: float) -> Optional[float]:
        """An Imu stream's period (ns) once ``LEARN_S`` of receive times are in, else None:
        the slope between the least-delayed messages of the first and the last quarter of
        them (the mean interval is off by the two end messages' delay difference over the
        span; the least delays of many messages scatter far less)."""
        self._learn.append(r)
        n = len(self._learn)
        if n < 8 or self._learn[-1] - self._learn[0] < LEARN_S * 1e9:
            return None
        times = np.asarray(self._learn)
        index = np.arange(n, dtype=np.float64)
        mean = (times[-1] - times[0]) / (n - 1)
        excess = times - index * mean
        quarter = n // 4
        i0 = int(np.argmin(excess[:quarter]))
        i1 = n - quarter + int(np.argmin(excess[n - quarter:]))
        period = mean + (excess[i1] - excess[i0]) / (i1 - i0)
        self._learn = []
        self._count = 0      # the clock's stretch starts at this message
        self._mins.clear()
        return period


class Restamper:
    """Stamps one stream's zero-stamped messages from their receive times (module docstring).

    encoding: 'block' or 'imu'. A first zero-stamped message is held until the next one
    tells whether the stream is unstamped (then both are stamped from receipt) or stamped (both
    pass as they are); ``flush`` releases it at the stream's end. ``restamped`` counts the
    messages stamped from receipt; ``clock`` is their ArrivalClock."""

    def __init__(self, encoding: str) -> None:
        if encoding not in ('block', 'imu'):
            raise ValueError(f"Restamper: encoding must be 'block' or 'imu', got {encoding!r}")
        self.encoding = encoding
        self.unstamped = False
        self.restamped = 0
        self.clock = ArrivalClock()
        self._held: Optional[Tuple[bytes, int]] = None

    def __call__(self, raw: bytes, receive_ns: int) -> List[bytes]:
        """The messages to pass on after ``raw`` (received at ``receive_ns`` ns): none while a
        first zero-stamped message is held, else it (if held) and ``raw``, each stamped from
        receipt when the stream is unstamped. A message that cannot be read passes as it is
        (its decoder reports it)."""
        stamp = _stamp_or_none(raw)
        if stamp != 0:
            return [*self.flush(), raw]
        if not self.unstamped and self._held is None:
            self._held = (raw, int(receive_ns))
            return []
        self.unstamped = True
        held, self._held = self._held, None
        out = [self._from_receipt(*held)] if held is not None else []
        return [*out, self._from_receipt(raw, int(receive_ns))]

    def flush(self) -> List[bytes]:
        """The held message, if any, as it is (no second zero stamp came to say it lacks one)."""
        held, self._held = self._held, None
        return [held[0]] if held is not None else []

    def _from_receipt(self, raw: bytes, receive_ns: int) -> bytes:
        """``raw`` stamped by the arrival clock: its first sample's time (the header's)."""
        try:
            if self.encoding == 'block':
                offsets = decode_block(raw).t_offset_s.astype(np.float64)
                n = int(offsets.shape[0])
                period = _block_period_ns(offsets)
                first = self.clock.first_sample_ns(receive_ns, n, period)
                stamp = first - int(round(float(offsets[0]) * 1e9)) if n else first
            else:
                stamp = self.clock.first_sample_ns(receive_ns, 1, None)
            fixed = with_stamp(raw, stamp)
        except EncodingError:
            return raw
        self.restamped += 1
        return fixed


def _block_period_ns(offsets_s: np.ndarray) -> Optional[float]:
    """A block's sample period (ns) from its ``t`` offsets (s): the span over the intervals
    (float32 offsets: the median interval is only good to about 1 ns, which adds up over a
    stream), or the median interval where the block is not evenly spaced; None below 2."""
    if offsets_s.shape[0] < 2:
        return None
    median = float(np.median(np.diff(offsets_s)))
    mean = float(offsets_s[-1] - offsets_s[0]) / (offsets_s.shape[0] - 1)
    return (mean if abs(mean - median) <= 0.01 * abs(median) else median) * 1e9


def _stamp_or_none(raw: bytes) -> Optional[int]:
    """header.stamp (ns), or None when the message cannot be read."""
    try:
        return peek_stamp_ns(raw)
    except EncodingError:
        return None
