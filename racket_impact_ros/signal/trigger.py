"""Band-pass energy trigger of one sensor stream: steps 1-5 of
``racket_impact_ros.signal.detect`` (pure numpy/scipy, no ROS imports).

1. Causal band-pass (Butterworth, second-order sections, state kept across
   blocks) of the three axes; a stream too slow for the band's lower edge
   never triggers.
2. Short-time energy: sum of squares of the band-passed axes, smoothed by a
   one-pole low-pass (``envelope_tau_s``).
3. Adaptive noise floor: median of the frame means (``floor_frame_s``) over
   the last ``floor_window_s``.
4. Trigger above max(threshold_ratio^2 floor, min_trigger_mps2^2), re-armed
   after the refractory time once the energy has stayed below release_ratio^2
   floor for ``release_hold_s`` (a ringing tail dips below it at every zero
   crossing, where the envelope is shorter than the ring's period, as at low
   rates; a single sample below would re-arm on it); suppressed for
   ``settle_s`` after a restart (a gap longer than 4 periods; gaps up to
   ``bridge_gap_s`` are bridged by interpolated samples fed to the filters only).
5. Score: peak energy over floor within ``score_window_s`` of the trigger.

Every step is a function of the committed sample sequence only (not of block
sizes): the filter, envelope and floor states carry over between blocks.
"""
from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING, List, Optional, Tuple

import numpy as np
from scipy import signal as sps

from racket_impact_ros.signal.ring_buffer import FLAG_NONFINITE, Committed, SensorBuffer

if TYPE_CHECKING:   # detect imports this module
    from racket_impact_ros.signal.detect import DetectorConfig


def below_runs(below: np.ndarray, carried: int = 0) -> np.ndarray:
    """Length of the run of True ending at each sample of ``below`` (0 where False); a run
    from the first sample continues the ``carried`` samples of the previous chunk."""
    idx = np.arange(below.shape[0])
    last_false = np.maximum.accumulate(np.where(below, -1, idx)) if below.shape[0] else idx
    return np.where(below, idx - last_false + np.where(last_false < 0, carried, 0), 0)


class BandEnergyTrigger:
    """Causal band-pass energy trigger of one sensor (state kept across blocks; see the
    module docstring). ``cfg`` is the detector's ``DetectorConfig``: its band, envelope,
    floor, threshold, refractory, settle, score and gap-bridging fields are used."""

    def __init__(self, sensor: str, cfg: DetectorConfig, batch_s: float = 0.0):
        self.sensor = sensor
        self.cfg = cfg
        self.batch_ns = int(batch_s * 1e9)
        self._queue: List[Committed] = []
        self.open: List[list] = []
        self.fs: Optional[float] = None
        self._backlog: List[Committed] = []
        self.epoch = 0
        self.n_resets = 0
        self.usable = True

    def _design(self, fs: float) -> None:
        cfg = self.cfg
        self.fs = fs
        # a stream too slow to carry the detection band (lower edge above 0.4 fs) never triggers:
        # its band-pass would be a low-frequency filter whose triggers are swing motion, not impacts
        self.usable = fs >= cfg.band_low_hz / 0.4
        lo = min(cfg.band_low_hz, 0.25 * fs)
        hi = min(cfg.band_high_hz, 0.4 * fs)
        if hi > 1.5 * lo:
            self.sos = sps.butter(cfg.filter_order, [lo, hi], 'bandpass', fs=fs, output='sos')
        else:
            self.sos = sps.butter(cfg.filter_order, lo, 'highpass', fs=fs, output='sos')
        self.zi_unit = sps.sosfilt_zi(self.sos)                 # (n_sec, 2)
        self.alpha = 1.0 - math.exp(-1.0 / (fs * cfg.envelope_tau_s))
        self.L = max(1, int(round(cfg.floor_frame_s * fs)))
        self.K = max(3, int(round(cfg.floor_window_s * fs / self.L)))
        self.period_ns = 1e9 / fs
        self._reset_stream()
        self.cur_floor = float('nan')
        self.hist = np.zeros(0)
        self.carry_sum = 0.0
        self.carry_cnt = 0
        self.g = 0
        self.armed = True
        self.rearm_ns = -(1 << 62)
        self.hold = max(1, int(round(cfg.release_hold_s * fs)))   # samples below release to re-arm
        self.below_run = 0          # consecutive samples below release at the end of the last chunk
        self.open: List[list] = []   # [candidate, until_ns]

    def _reset_stream(self) -> None:
        self.zi = None
        self.ezi = np.zeros(1)
        self.last_t: Optional[int] = None
        self.last_x = np.zeros(3)
        self.settle_until = -(1 << 62)

    def process(self, c: Optional[Committed], buf: SensorBuffer, final: bool = False) -> List[dict]:
        """Feed committed samples; returns new triggers.

        With ``batch_ns`` > 0 (fallback sensors) samples are queued and run in
        batches of that span: same result, fewer calls.
        """
        if self.batch_ns:
            if c is not None and len(c):
                self._queue.append(c)
            if not self._queue:
                return []
            span = int(self._queue[-1].times_ns[-1]) - int(self._queue[0].times_ns[0])
            if not final and span < self.batch_ns:
                return []
            out = []
            q, self._queue = self._queue, []
            # merge consecutive chunks of one epoch
            while q:
                ep = q[0].epoch
                same = [x for x in q if x.epoch == ep]
                q = [x for x in q if x.epoch != ep]
                m = Committed(np.concatenate([x.times_ns for x in same]), np.concatenate([x.accel for x in same]),
                              np.concatenate([x.flags for x in same]), ep)
                out.extend(self._process_one(m, buf))
            return out
        if c is None or len(c) == 0:
            return []
        return self._process_one(c, buf)

    def _process_one(self, c: Committed, buf: SensorBuffer) -> List[dict]:
        if c.epoch != self.epoch:
            self.epoch = c.epoch
            self._backlog = []
            if self.fs is not None:
                self._reset_stream()
        if self.fs is None:
            self._backlog.append(c)
            if buf.nominal_rate_hz is None:
                return []
            self._design(buf.nominal_rate_hz)
            parts, self._backlog = self._backlog, []
            t = np.concatenate([p.times_ns for p in parts])
            a = np.concatenate([p.accel for p in parts])
            f = np.concatenate([p.flags for p in parts])
            return self._run(t, a, f)
        return self._run(c.times_ns, c.accel, c.flags)

    def _run(self, t: np.ndarray, a: np.ndarray, f: np.ndarray) -> List[dict]:
        """Filter, envelope and floor over one chunk (times ns, (n, 3) m/s^2, ring-buffer
        flags), then its new triggers."""
        if t.shape[0] == 0 or not self.usable:
            return []
        x = self._hold_nonfinite(a.astype(np.float64), f)
        t, x, dt = self._bridge_gaps(t, x)
        env = self._envelope(t, x, dt)
        floor = self._floor(env)
        self.last_t = int(t[-1])
        self.last_x = x[-1].copy()
        return self._triggers(t, env, floor)

    def _hold_nonfinite(self, x: np.ndarray, f: np.ndarray) -> np.ndarray:
        """x with its non-finite samples replaced by the last finite one (vectorised forward
        fill; before the first, the previous chunk's last sample)."""
        bad = (f & FLAG_NONFINITE) != 0 if f.any() else None
        if bad is None or not bad.any():
            return x
        idx = np.where(~bad, np.arange(x.shape[0]), -1)
        np.maximum.accumulate(idx, out=idx)
        first = idx < 0
        x = x[np.maximum(idx, 0)]
        x[first] = self.last_x
        return x

    def _steps(self, t: np.ndarray) -> np.ndarray:
        """Time steps (ns) before each sample, the first from the previous chunk's last."""
        prev = np.empty(t.shape[0], np.int64)
        prev[1:] = t[:-1]
        prev[0] = self.last_t if self.last_t is not None else t[0]
        return t - prev

    def _bridge_gaps(self, t: np.ndarray, x: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gaps up to ``bridge_gap_s`` filled with linearly interpolated samples (fed to the
        filters only), so that a dropout neither restarts the filters nor hides an impact;
        returns times (ns), samples and the time steps (ns) before each sample."""
        dt = self._steps(t)
        if not dt.max() > 1.5 * self.period_ns:
            return t, x, dt
        bridge_max = self.cfg.bridge_gap_s * 1e9
        ins_at, ins_t, ins_x = [], [], []
        for j in np.flatnonzero(dt > 1.5 * self.period_ns):
            if dt[j] > bridge_max or (j == 0 and self.last_t is None):
                continue
            k = int(round(dt[j] / self.period_ns)) - 1
            if k <= 0:
                continue
            xa = self.last_x if j == 0 else x[j - 1]
            w = (np.arange(1, k + 1) / (k + 1))[:, None]
            ins_at.append(np.full(k, j))
            ins_t.append(t[j] - dt[j] + np.round(w[:, 0] * dt[j]).astype(np.int64))
            ins_x.append(xa[None, :] * (1 - w) + x[j][None, :] * w)
        if not ins_at:
            return t, x, dt
        at = np.concatenate(ins_at)
        t = np.insert(t, at, np.concatenate(ins_t))
        return t, np.insert(x, at, np.concatenate(ins_x), axis=0), self._steps(t)

    def _envelope(self, t: np.ndarray, x: np.ndarray, dt: np.ndarray) -> np.ndarray:
        """Band-pass energy of the three axes smoothed by the one-pole envelope ((m/s^2)^2);
        the band-pass restarts from the sample after each gap (``dt``, ns) longer than 4
        periods (and at the stream's start), with ``settle_s`` of suppressed triggers."""
        n = t.shape[0]
        restarts = np.flatnonzero(dt > 4 * self.period_ns) if dt.max() > 4 * self.period_ns else np.zeros(0, np.int64)
        if self.zi is None:
            restarts = np.concatenate(([0], restarts[restarts > 0]))
        bp = np.empty_like(x)
        bounds = list(restarts) + [n]
        if bounds[0] != 0:
            bp[:bounds[0]], self.zi = sps.sosfilt(self.sos, x[:bounds[0]], axis=0, zi=self.zi)
        for k in range(len(bounds) - 1):
            s, e = bounds[k], bounds[k + 1]
            self.zi = self.zi_unit[:, :, None] * x[s][None, None, :]
            self.n_resets += 1
            self.settle_until = int(t[s] + self.cfg.settle_s * 1e9)
            bp[s:e], self.zi = sps.sosfilt(self.sos, x[s:e], axis=0, zi=self.zi)
        e2 = np.einsum('ij,ij->i', bp, bp)
        env, self.ezi = sps.lfilter([self.alpha], [1.0, self.alpha - 1.0], e2, zi=self.ezi)
        return env

    def _triggers(self, t: np.ndarray, env: np.ndarray, floor: np.ndarray) -> List[dict]:
        """New triggers of the chunk: the envelope above max(threshold_ratio^2 floor,
        min_trigger_mps2^2) while armed (re-armed after the refractory time once below
        release_ratio^2 floor for ``hold`` samples running), outside the settle time; open
        candidates' scores updated."""
        cfg = self.cfg
        n = t.shape[0]
        ratio2 = cfg.threshold_ratio ** 2
        rel2 = cfg.release_ratio ** 2
        fl = np.where(np.isfinite(floor), floor, 0.0)
        on = np.maximum(ratio2 * fl, cfg.min_trigger_mps2 ** 2)
        ref = np.where(fl > 1e-12, fl, (cfg.min_trigger_mps2 / cfg.threshold_ratio) ** 2 + 1e-12)
        off_abs = (cfg.min_trigger_mps2 * cfg.release_ratio / cfg.threshold_ratio) ** 2
        # score of still-open candidates
        if self.open:
            self._update_scores(t, env, ref, 0)
        out = []
        i = 0
        refr = int(cfg.refractory_s * 1e9)
        while i < n:
            if not self.armed:
                if t[-1] < self.rearm_ns:
                    break
                j0 = max(i, int(np.searchsorted(t, self.rearm_ns)))
                run = below_runs(env[j0:] < np.maximum(rel2 * fl[j0:], off_abs), self.below_run)
                held = np.flatnonzero(run >= self.hold)
                if held.shape[0] == 0:
                    self.below_run = int(run[-1]) if run.shape[0] else self.below_run
                    break
                i = j0 + int(held[0])
                self.armed = True
                self.below_run = 0
            j0 = i if t[i] >= self.settle_until else max(i, int(np.searchsorted(t, self.settle_until)))
            if j0 >= n:
                break
            hit = np.flatnonzero(env[j0:] > on[j0:])
            if hit.shape[0] == 0:
                break
            j = j0 + int(hit[0])
            cand = {'trigger_ns': int(t[j]), 'floor': float(ref[j]), 'score': 0.0, 'peak_env': 0.0,
                    'score_done': False}
            out.append(cand)
            self.open.append([cand, int(t[j] + cfg.score_window_s * 1e9)])
            self._update_scores(t, env, ref, j, only=cand)
            self.armed = False
            self.rearm_ns = int(t[j]) + refr
            i = j + 1
        return out

    def _update_scores(self, t, env, ref, start, only=None):
        keep = []
        for item in self.open:
            cand, until = item
            if only is not None and cand is not only:
                keep.append(item)
                continue
            i0 = start if only is not None else 0
            i1 = int(np.searchsorted(t, until, side='right'))
            if i1 > i0:
                seg = env[i0:i1]
                k = int(np.argmax(seg))
                if seg[k] > cand['peak_env']:
                    cand['peak_env'] = float(seg[k])
                    cand['score'] = float(seg[k] / ref[i0 + k])
            if i1 < t.shape[0]:
                cand['score_done'] = True
            else:
                keep.append(item)
        self.open = keep

    def close_scores(self) -> None:
        """End of stream: mark every open candidate's score final and close all score windows."""
        for cand, _ in self.open:
            cand['score_done'] = True
        self.open = []

    @staticmethod
    def _frame_floors(allm: np.ndarray, H: int, nf: int, K: int) -> np.ndarray:
        """Floors of frames H..H+nf-1 of allm: median of the K frames before each."""
        if H >= K:
            if nf <= 8:
                # few frames: a partition per frame is cheaper than a batched median
                out = np.empty(nf)
                for j in range(nf):
                    w = allm[H + j - K:H + j]
                    if K % 2:
                        out[j] = np.partition(w, K // 2)[K // 2]
                    else:
                        p = np.partition(w, (K // 2 - 1, K // 2))
                        out[j] = 0.5 * (p[K // 2 - 1] + p[K // 2])
                return out
            win = np.lib.stride_tricks.sliding_window_view(allm[H - K:H - K + nf + K - 1], K)
            return np.median(win, axis=1)
        pad = np.concatenate((np.full(K - H, np.nan), allm))
        win = np.lib.stride_tricks.sliding_window_view(pad[:nf + K - 1], K)
        fr = np.full(nf, np.nan)
        okf = np.isfinite(win).any(axis=1)
        if okf.any():
            with warnings.catch_warnings():
                warnings.simplefilter('ignore', RuntimeWarning)
                fr[okf] = np.nanmedian(win[okf], axis=1)
        return fr

    def _floor(self, env: np.ndarray) -> np.ndarray:
        """Per-sample noise floor: median of the previous K frame means."""
        n = env.shape[0]
        L, K = self.L, self.K
        g0 = self.g
        first = g0 // L
        ids = (g0 + np.arange(n)) // L - first
        nf = int(ids[-1]) + 1
        sums = np.bincount(ids, weights=env, minlength=nf)
        cnts = np.bincount(ids, minlength=nf).astype(np.float64)
        sums[0] += self.carry_sum
        cnts[0] += self.carry_cnt
        completed = (g0 + n) // L - first
        means = sums[:completed] / cnts[:completed]
        if nf == 1 and self.hist.shape[0] >= K:
            fr = np.array([self.cur_floor])
            allm = np.concatenate((self.hist, means)) if completed else self.hist
        else:
            allm = np.concatenate((self.hist, means))
            fr = self._frame_floors(allm, self.hist.shape[0], nf, K)
        if completed:
            # floor of the frame after the last completed one (used by the next chunk)
            nxt = self._frame_floors(allm, allm.shape[0], 1, K) if allm.shape[0] >= 1 else np.array([np.nan])
            self.cur_floor = float(nxt[0])
        self.hist = allm[-K:]
        if completed < nf:
            self.carry_sum = float(sums[nf - 1])
            self.carry_cnt = int(cnts[nf - 1])
        else:
            self.carry_sum, self.carry_cnt = 0.0, 0
        self.g = g0 + n
        return fr[ids]
