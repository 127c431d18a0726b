"""Per-sensor ring buffer with input-quality bookkeeping (pure numpy).

A :class:`SensorBuffer` receives :class:`~racket_impact_ros.streams.SampleBlock`
objects of any length (1-sample Imu messages or 200-sample PointCloud2 blocks),
stages them, and *commits* them in time order into a fixed-capacity ring of
int64 ns stamps, (N, 3) float32 accelerations and per-sample uint8 flags.

Policy for imperfect input (chosen and documented here):

- **Re-ordering window** ``reorder_s`` (default 0.01 s): staged samples that
  continue the committed sequence without a gap (no interval longer than 1.5
  nominal periods since the last committed stamp) are committed at once: no
  block can be missing before them, so waiting would only add latency.  What
  follows a gap is held in the staging area until the newest stamp seen is
  ``reorder_s`` past it (the missing block may still arrive), then committed
  sorted; before the nominal rate is known everything is held that way.  A
  block that arrives late but within that window is *inserted* in place.
  Samples older than the last committed stamp are *dropped* and counted
  (``out_of_order_dropped``); their time span is remembered so that impact
  windows overlapping it are flagged ``out_of_order_input``.  Dropping
  (rather than inserting after commit) keeps the causal filters downstream
  exact: a committed sample is never revised.  ``reorder_s = 0`` commits
  everything at once (a late block is then always dropped).
- **Duplicates**: a stamp within ``dup_tol_ns`` of an earlier one (committed or
  staged) is dropped and counted; the first arrival wins.
- **Gaps**: the nominal sample period is the median interval of the first
  ``min_rate_samples`` committed samples (or ``expected_rate_hz``), frozen
  after that so that everything downstream is deterministic.  An interval
  longer than 1.5 periods marks the next sample ``FLAG_GAP_BEFORE`` and adds
  ``round(dt / period) - 1`` to ``missing_samples``.
- **Clock jumps**: a forward interval longer than ``clock_jump_s`` counts as a
  clock jump (not as missing samples).  A block more than ``clock_jump_s``
  *older* than the last committed stamp is a backward jump (a restarted
  driver): the buffer is cleared, ``epoch`` is incremented and the new time
  line is accepted.
- **Non-finite samples** (NaN, inf on any axis) are stored as NaN on all three
  axes, flagged ``FLAG_NONFINITE`` and counted.
- **Saturation**: ``FLAG_SATURATED`` when any axis reaches ``saturation_mps2``
  (the sensor's range, if configured) or, without a configured range, when an
  axis sits for ``flat_run`` or more identical samples at its running maximum
  magnitude above ``flat_min_mps2`` (a clipped, flat-topped run).
"""
from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
from typing import Deque, List, Optional, Tuple

import math

import numpy as np

from racket_impact_ros.streams import SampleBlock

FLAG_NONFINITE = np.uint8(1)
FLAG_SATURATED = np.uint8(2)
FLAG_GAP_BEFORE = np.uint8(4)
FLAG_CLOCK_JUMP = np.uint8(8)
#: samples of the previous blocks kept for the flat-run test: a run that began in them is judged by
#: its own entry step, not taken as clipped for want of it (blocks of a 500 Hz sensor hold few samples)
FLAT_TAIL_SAMPLES = 64


@dataclass
class BufferStats:
    """Diagnostics of one sensor's input (all counts since start)."""

    sensor: str
    blocks: int
    samples_received: int
    samples_committed: int
    duplicates: int
    out_of_order_blocks: int
    out_of_order_dropped: int
    gaps: int
    missing_samples: int
    nonfinite: int
    saturated: int
    clock_jumps: int
    invalid_blocks: int
    fill_fraction: float
    rate_hz: Optional[float]
    nominal_rate_hz: Optional[float]
    last_stamp_ns: Optional[int]
    age_s: Optional[float]
    stale: bool

    def as_dict(self) -> dict:
        """These fields as a plain dict (field name to value, same units)."""
        return asdict(self)


@dataclass
class Committed:
    """Samples just committed (in time order): what downstream processes once."""

    times_ns: np.ndarray
    accel: np.ndarray
    flags: np.ndarray
    epoch: int

    def __len__(self) -> int:
        return int(self.times_ns.shape[0])


def _empty_committed(epoch: int) -> Committed:
    return Committed(np.zeros(0, np.int64), np.zeros((0, 3), np.float32), np.zeros(0, np.uint8), epoch)


class SensorBuffer:
    """Fixed-capacity, time-ordered sample store of one sensor (see module doc)."""

    def __init__(self, sensor: str, capacity_s: float = 2.0, expected_rate_hz: Optional[float] = None,
                 saturation_mps2: Optional[float] = None, reorder_s: float = 0.01,
                 clock_jump_s: float = 1.0, stale_after_s: float = 0.5, flat_run: int = 3,
                 flat_min_mps2: float = 50.0, min_rate_samples: int = 32, dup_tol_ns: int = 1000):
        if capacity_s <= 0:
            raise ValueError(f'capacity_s must be > 0 s, got {capacity_s}')
        if expected_rate_hz is not None and not (1.0 <= expected_rate_hz <= 1e6):
            raise ValueError(f'expected_rate_hz must be in [1, 1e6] Hz, got {expected_rate_hz}')
        self.sensor = sensor
        self.capacity_s = float(capacity_s)
        self.saturation_mps2 = None if saturation_mps2 is None else float(saturation_mps2)
        self.reorder_ns = int(round(reorder_s * 1e9))
        self.clock_jump_ns = int(round(clock_jump_s * 1e9))
        self.stale_after_ns = int(round(stale_after_s * 1e9))
        self.flat_run = int(flat_run)
        self.flat_min = float(flat_min_mps2)
        self.min_rate_samples = int(min_rate_samples)
        self.dup_tol_ns = int(dup_tol_ns)
        self.nominal_rate_hz: Optional[float] = expected_rate_hz
        self._period_ns: Optional[float] = None if expected_rate_hz is None else 1e9 / expected_rate_hz
        cap = int(np.ceil(capacity_s * expected_rate_hz * 1.1)) if expected_rate_hz else 4096
        self._alloc(max(cap, 64))
        self.epoch = 0
        self._reset_state()
        # counters survive clock resets
        self.blocks = 0
        self.samples_received = 0
        self.samples_committed = 0
        self.duplicates = 0
        self.out_of_order_blocks = 0
        self.out_of_order_dropped = 0
        self.gaps = 0
        self.missing_samples = 0
        self.nonfinite = 0
        self.saturated = 0
        self.clock_jumps = 0
        self.invalid_blocks = 0
        self._ooo_spans: Deque[Tuple[int, int]] = deque(maxlen=256)
        self._recent_blocks: dict = {}

    # ------------------------------------------------------------------ storage
    def _alloc(self, cap: int) -> None:
        self._cap = cap
        self._t = np.zeros(2 * cap, np.int64)
        self._a = np.zeros((2 * cap, 3), np.float32)
        self._f = np.zeros(2 * cap, np.uint8)

    def _reset_state(self) -> None:
        self._n_total = 0          # samples ever written in this epoch
        self._n_valid = 0
        self._last_ns: Optional[int] = None
        self._newest_seen: Optional[int] = None
        self._last_block_end: Optional[int] = None
        self._stage_t: List[np.ndarray] = []
        self._stage_a: List[np.ndarray] = []
        self._stage_n = 0
        self._stage_unsorted = False
        self._absmax = np.zeros(3, np.float32)
        self._tail = np.zeros((0, 3), np.float32)
        self._rate_probe: List[np.ndarray] = []

    def _write(self, t: np.ndarray, a: np.ndarray, f: np.ndarray) -> None:
        n = t.shape[0]
        if n == 0:
            return
        cap = self._cap
        if n > cap:
            t, a, f = t[-cap:], a[-cap:], f[-cap:]
            self._n_total += n - cap
            n = cap
        p0 = self._n_total % cap
        m = min(n, cap - p0)
        for off in (0, cap):
            self._t[p0 + off:p0 + off + m] = t[:m]
            self._a[p0 + off:p0 + off + m] = a[:m]
            self._f[p0 + off:p0 + off + m] = f[:m]
        if m < n:
            for off in (0, cap):
                self._t[off:off + n - m] = t[m:]
                self._a[off:off + n - m] = a[m:]
                self._f[off:off + n - m] = f[m:]
        self._n_total += n
        self._n_valid = min(self._n_valid + n, cap)

    def _grow(self, cap: int) -> None:
        t, a, f = self.valid()
        n_total = self._n_total
        self._alloc(cap)
        self._n_total = n_total - t.shape[0]
        self._n_valid = 0
        self._write(t, a, f)

    def valid(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Views of every sample held (times, accel, flags), oldest first."""
        s = (self._n_total - self._n_valid) % self._cap
        e = s + self._n_valid
        return self._t[s:e], self._a[s:e], self._f[s:e]

    # ------------------------------------------------------------------ input
    def push(self, block: SampleBlock) -> None:
        """Stage one block (raises ValueError for a malformed block, counted)."""
        try:
            acc = block.accel
            if not (isinstance(acc, np.ndarray) and acc.dtype == np.float32):
                acc = np.asarray(acc, dtype=np.float32)
            t_off = block.t_offset_s
            if not isinstance(t_off, np.ndarray):
                t_off = np.asarray(t_off, dtype=np.float64)
            t_off = t_off.reshape(-1)
            if acc.ndim != 2 or acc.shape[1] != 3 or acc.shape[0] != t_off.shape[0]:
                raise ValueError(f'{self.sensor}: accel must be (N, 3) with N = len(t_offset_s); '
                                 f'got {acc.shape} and {t_off.shape}')
            if t_off.shape[0] == 1:
                off = float(t_off[0])
                if not math.isfinite(off):
                    raise ValueError(f'{self.sensor}: non-finite sample time offsets')
                times = np.array([int(block.stamp_ns) + int(round(off * 1e9))], np.int64)
            else:
                t_off = t_off.astype(np.float64)
                if not np.isfinite(t_off).all():
                    raise ValueError(f'{self.sensor}: non-finite sample time offsets')
                times = int(block.stamp_ns) + np.round(t_off * 1e9).astype(np.int64)
        except (TypeError, ValueError, OverflowError, AttributeError) as exc:
            self.invalid_blocks += 1
            raise ValueError(str(exc)) from exc
        n = times.shape[0]
        self.blocks += 1
        if n == 0:
            return
        self.samples_received += n
        if n == 1:
            t_min = t_max = int(times[0])
        else:
            t_min, t_max = int(times.min()), int(times.max())
        if self._last_block_end is not None and t_min < self._last_block_end - self.dup_tol_ns:
            if t_max < self._last_block_end - self.clock_jump_ns:
                # backward clock jump: commit what we have is pointless, restart
                self.clock_jumps += 1
                self.epoch += 1
                self._reset_state()
            elif (int(times[0]), n) not in self._recent_blocks:
                self.out_of_order_blocks += 1
        key = (int(times[0]), n)
        if key not in self._recent_blocks:
            self._recent_blocks[key] = None
            if len(self._recent_blocks) > 256:
                self._recent_blocks.pop(next(iter(self._recent_blocks)))
        self._last_block_end = t_max if self._last_block_end is None else max(self._last_block_end, t_max)
        self._newest_seen = t_max if self._newest_seen is None else max(self._newest_seen, t_max)
        if n > 1 and not self._stage_unsorted and np.any(times[1:] < times[:-1]):
            self._stage_unsorted = True
        self._stage_t.append(times)
        self._stage_a.append(acc)
        self._stage_n += n

    @property
    def pending(self) -> int:
        """Number of samples staged but not yet committed."""
        return self._stage_n

    def commit(self, final: bool = False) -> Committed:
        """Commit staged samples older than ``newest - reorder_s`` (all if final): sorted,
        duplicates and samples older than the committed ones dropped (counted), flagged
        (non-finite, gap before, clock jump, saturated), written to the ring."""
        taken = self._take_staged(final)
        if taken is None:
            return _empty_committed(self.epoch)
        t, a = self._drop_repeated(*taken)
        n = t.shape[0]
        if n == 0:
            return _empty_committed(self.epoch)
        f = np.zeros(n, np.uint8)
        bad = None if np.isfinite(a).all() else ~np.isfinite(a).all(axis=1)
        if bad is not None:
            a = a.copy()
            a[bad] = np.nan
            f[bad] |= FLAG_NONFINITE
            self.nonfinite += int(np.count_nonzero(bad))
        if self._period_ns is None:
            self._learn_rate(t)
        self._flag_gaps(t, f)
        sat = self._saturation_flags(a)
        if sat is not None:
            f |= sat
            self.saturated += int(np.count_nonzero(sat))
        self._write(t, a, f)
        self._last_ns = int(t[-1])
        self.samples_committed += n
        return Committed(t, a, f, self.epoch)

    def _take_staged(self, final: bool) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """The staged samples that may be committed now, in time order (times ns, (k, 3)
        m/s^2), the rest kept staged; None when there are none."""
        if self._stage_n == 0:
            return None
        t = np.concatenate(self._stage_t) if len(self._stage_t) > 1 else self._stage_t[0]
        a = np.concatenate(self._stage_a) if len(self._stage_a) > 1 else self._stage_a[0]
        if t.shape[0] > 1 and (self._stage_unsorted or len(self._stage_t) > 1) and np.any(t[1:] < t[:-1]):
            order = np.argsort(t, kind='stable')
            t, a = t[order], a[order]
        if final or self.reorder_ns == 0:
            k = t.shape[0]
        else:
            k = max(int(np.searchsorted(t, self._newest_seen - self.reorder_ns, side='right')),
                    self._contiguous_prefix(t))
        self._stage_t = [t[k:]] if k < t.shape[0] else []
        self._stage_a = [a[k:]] if k < t.shape[0] else []
        self._stage_n = t.shape[0] - k
        self._stage_unsorted = False
        return (t[:k], a[:k]) if k else None

    def _drop_repeated(self, t: np.ndarray, a: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """t, a without duplicate stamps inside the batch (the first arrival kept: stable sort)
        and without samples at or before the last committed one: duplicates of committed
        samples, or out of order (counted in ``out_of_order_dropped``, their span kept)."""
        k = t.shape[0]
        batchdup = np.zeros(k, bool)
        if k > 1:
            d = t[1:] - t[:-1]
            if d.min() <= self.dup_tol_ns:
                batchdup[1:] = d <= self.dup_tol_ns
        if self._last_ns is not None and t[0] <= self._last_ns + self.dup_tol_ns:
            late = t <= self._last_ns + self.dup_tol_ns
        else:
            late = np.zeros(k, bool)
        self.duplicates += int(np.count_nonzero(batchdup & ~late))
        if np.any(late):
            held, _, _ = self.valid()
            lt = t[late]
            if held.shape[0]:
                i = np.clip(np.searchsorted(held, lt), 0, held.shape[0] - 1)
                near = np.minimum(np.abs(held[i] - lt), np.abs(held[np.maximum(i - 1, 0)] - lt))
                dup = (near <= self.dup_tol_ns) | batchdup[late]
            else:
                dup = batchdup[late]
            self.duplicates += int(np.count_nonzero(dup))
            n_ooo = int(np.count_nonzero(~dup))
            if n_ooo:
                self.out_of_order_dropped += n_ooo
                bad = lt[~dup]
                self._ooo_spans.append((int(bad.min()), int(bad.max())))
        keep = ~(batchdup | late)
        return (t, a) if keep.all() else (t[keep], a[keep])

    def _learn_rate(self, t: np.ndarray) -> None:
        """The nominal rate from the median step of the first ``min_rate_samples`` stamps
        (frozen once known; the ring grown to hold ``capacity_s`` at it)."""
        self._rate_probe.append(t)
        probe = np.concatenate(self._rate_probe)
        if probe.shape[0] <= self.min_rate_samples:
            return
        dts = np.diff(probe[:self.min_rate_samples + 1])
        dts = dts[dts > 0]
        if dts.shape[0]:
            self._period_ns = float(np.median(dts))
            self.nominal_rate_hz = 1e9 / self._period_ns
            self._rate_probe = []
            need = int(np.ceil(self.capacity_s * self.nominal_rate_hz * 1.1))
            if need > self._cap:
                self._grow(need)

    def _flag_gaps(self, t: np.ndarray, f: np.ndarray) -> None:
        """Flag (in f) and count clock jumps (a step above ``clock_jump_s``) and gaps (above
        1.5 nominal periods) before each sample, with the samples the gaps miss."""
        prev = np.empty(t.shape[0], np.int64)
        prev[1:] = t[:-1]
        prev[0] = self._last_ns if self._last_ns is not None else t[0]
        dt = t - prev
        dmax = int(dt.max())
        jump = None
        if dmax > self.clock_jump_ns:
            jump = dt > self.clock_jump_ns
            f[jump] |= FLAG_CLOCK_JUMP | FLAG_GAP_BEFORE
            self.clock_jumps += int(np.count_nonzero(jump))
        if self._period_ns is not None and dmax > 1.5 * self._period_ns:
            gap = dt > 1.5 * self._period_ns
            if jump is not None:
                gap &= ~jump
            if np.any(gap):
                f[gap] |= FLAG_GAP_BEFORE
                self.gaps += int(np.count_nonzero(gap))
                self.missing_samples += int(np.sum(np.round(dt[gap] / self._period_ns) - 1))

    def _contiguous_prefix(self, t: np.ndarray) -> int:
        """How many of the sorted staged stamps ``t`` (ns) continue the committed sequence
        without a gap of more than 1.5 nominal periods (0 before the rate or a first commit
        is known): these can be committed without waiting for a late block."""
        if self._period_ns is None or self._last_ns is None or t.shape[0] == 0:
            return 0
        prev = np.empty_like(t)
        prev[0] = self._last_ns
        prev[1:] = t[:-1]
        gaps = np.flatnonzero(t - prev > 1.5 * self._period_ns)
        return int(gaps[0]) if gaps.shape[0] else int(t.shape[0])

    def _saturation_flags(self, a: np.ndarray) -> Optional[np.ndarray]:
        n = a.shape[0]
        absa = np.abs(a)
        if not np.isfinite(absa).all():
            absa = np.nan_to_num(absa, nan=0.0, posinf=0.0)
        amax = float(absa.max())
        if self.saturation_mps2 is not None:
            if amax < self.saturation_mps2 * (1 - 1e-4):
                return None
            out = np.zeros(n, np.uint8)
            out[(absa >= self.saturation_mps2 * (1 - 1e-4)).any(axis=1)] |= FLAG_SATURATED
            return out
        r = self.flat_run
        if amax < self.flat_min or r < 2:
            self._absmax = np.maximum(self._absmax, absa.max(axis=0))
            if r >= 2:
                self._tail = np.vstack((self._tail, a))[-max(r - 1, FLAT_TAIL_SAMPLES):].copy()
            return None
        out = np.zeros(n, np.uint8)
        runmax = np.maximum.accumulate(np.vstack((self._absmax[None, :], absa)), axis=0)[1:]
        self._absmax = runmax[-1].astype(np.float32)
        ext = np.vstack((self._tail, a))
        m0 = self._tail.shape[0]
        eq = np.zeros(ext.shape, bool)
        eq[1:] = ext[1:] == ext[:-1]
        cand = eq[m0:] & (absa >= self.flat_min) & (absa >= runmax * (1 - 1e-6))
        # a sample ends a flat run if it and its r-2 predecessors equal their predecessor
        eqc = np.vstack((eq[:m0], cand)).astype(np.int32)
        cs = np.cumsum(np.vstack((np.zeros((1, 3), np.int32), eqc)), axis=0)
        win = cs[r - 1:] - cs[:-(r - 1)]          # sums of r-1 consecutive eq flags
        ends = np.zeros(ext.shape, bool)
        ends[r - 2:] = win >= r - 1
        ends &= self._steep_entry(ext, eq)
        ends = ends[m0:].any(axis=1)
        if np.any(ends):
            idx = np.flatnonzero(ends)
            mark = (idx[:, None] - np.arange(r)[None, :]).ravel()
            mark = mark[mark >= 0]
            out[mark] |= FLAG_SATURATED
        self._tail = ext[-max(r - 1, FLAT_TAIL_SAMPLES):].copy()
        return out if out.any() else None

    @staticmethod
    def _steep_entry(ext: np.ndarray, eq: np.ndarray) -> np.ndarray:
        """Per sample and axis: the run of equal samples holding it was entered by a step of at
        least 0.5 % of its level (or began before the data at hand, ``FLAT_TAIL_SAMPLES`` back). A
        clipped shock arrives steeply; a slowly varying axis (the swing's centripetal
        acceleration) sits on one quantisation level for a while without being clipped."""
        index = np.arange(ext.shape[0])[:, None]
        start = np.maximum.accumulate(np.where(eq, 0, index), axis=0)
        before = np.take_along_axis(ext, np.maximum(start - 1, 0), axis=0)
        at = np.take_along_axis(ext, start, axis=0)
        return (start == 0) | (np.abs(at - before) >= 5e-3 * np.abs(ext))

    # ------------------------------------------------------------------ queries
    @property
    def last_ns(self) -> Optional[int]:
        """Stamp (ns) of the newest committed sample, None before the first commit."""
        return self._last_ns

    @property
    def first_ns(self) -> Optional[int]:
        """Stamp (ns) of the oldest sample still held in the ring, None when it is empty."""
        t, _, _ = self.valid()
        return int(t[0]) if t.shape[0] else None

    @property
    def period_ns(self) -> Optional[float]:
        """Nominal sample period (ns), frozen once learned; None while still unknown."""
        return self._period_ns

    def window(self, t0_ns: int, t1_ns: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Copies of the samples with t0 <= t <= t1 (times, accel, flags)."""
        t, a, f = self.valid()
        i0 = int(np.searchsorted(t, t0_ns, side='left'))
        i1 = int(np.searchsorted(t, t1_ns, side='right'))
        return t[i0:i1].copy(), a[i0:i1].copy(), f[i0:i1].copy()

    def out_of_order_in(self, t0_ns: int, t1_ns: int) -> bool:
        """Whether samples dropped as out of order fall in [t0, t1]."""
        return any(lo <= t1_ns and hi >= t0_ns for lo, hi in self._ooo_spans)

    def estimated_rate_hz(self, last_n: int = 512) -> Optional[float]:
        """Sample rate (Hz) from the median interval of the last ``last_n`` held samples; the nominal
        rate (or None) when fewer than 3 samples or no positive interval."""
        t, _, _ = self.valid()
        t = t[-last_n:]
        if t.shape[0] < 3:
            return self.nominal_rate_hz
        dts = np.diff(t)
        dts = dts[dts > 0]
        if dts.shape[0] == 0:
            return self.nominal_rate_hz
        return float(1e9 / np.median(dts))

    def is_stale(self, now_ns: Optional[int]) -> bool:
        """Whether the newest committed sample is more than ``stale_after_s`` older than ``now_ns``
        (ns); True before the first commit, False without a clock (``now_ns`` None)."""
        if self._last_ns is None:
            return True
        if now_ns is None:
            return False
        return now_ns - self._last_ns > self.stale_after_ns

    def stats(self, now_ns: Optional[int] = None) -> BufferStats:
        """Input diagnostics of this sensor; ``age_s`` (s) is measured against ``now_ns`` (ns)."""
        last = self._last_ns
        return BufferStats(
            sensor=self.sensor, blocks=self.blocks, samples_received=self.samples_received,
            samples_committed=self.samples_committed, duplicates=self.duplicates,
            out_of_order_blocks=self.out_of_order_blocks, out_of_order_dropped=self.out_of_order_dropped,
            gaps=self.gaps, missing_samples=self.missing_samples, nonfinite=self.nonfinite,
            saturated=self.saturated, clock_jumps=self.clock_jumps, invalid_blocks=self.invalid_blocks,
            fill_fraction=self._n_valid / self._cap if self._cap else 0.0,
            rate_hz=self.estimated_rate_hz(), nominal_rate_hz=self.nominal_rate_hz,
            last_stamp_ns=last,
            age_s=None if (last is None or now_ns is None) else (now_ns - last) * 1e-9,
            stale=self.is_stale(now_ns))
