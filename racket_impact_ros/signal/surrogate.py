"""Tabulated surrogate of a forward model's shock-axis waveforms, the inverse
estimate's model (``racket_impact_ros.signal.inverse``). Pure numpy/scipy, no
ROS imports.

The live budget (< 10 ms per estimate) does not allow the hundreds of forward
calls a grid search plus a least-squares fit need when one call solves the
contact problem. The forward model depends on only two parameters, so it is
tabulated: on ``n_speed_nodes`` log-spaced speeds and a location grid of
``location_node_step_m`` spacing, on a uniform master time axis
(``master_rate_hz``). For each speed node and sensor the table (locations x
time, normalised by v) is compressed by an SVD (rank <= ``max_rank``,
relative energy left out < ``rank_tolerance``): a modal model is exactly
low-rank in location (rigid part + one term per mode), so this is a
loss-free compression, not a fit. The SVD's location coefficients are
interpolated by cubic splines (onto a 0.25 mm table, with their derivative),
speeds by cubic Lagrange weights in ln v, times linearly on the master axis
(with a tabulated time derivative). ``relative_error`` measures the
surrogate against the forward model at off-node points. Because filtering is
linear and time invariant it commutes with a time shift, so the common
low-pass is applied to the tabulated time basis once. A *split* sensor's
table holds its rigid-body part and its modal remainder side by side (one
SVD, common location coefficients, two time bases), so that a fit can scale
and time the two bands apart. The tables are laid out time-major (one
gather of the 4 speed nodes x [basis, d basis/dt and their forward
differences] per sample time, both bands of a split sensor in the same
gather), the layout ``surrogate_kernel`` reads.

**On-disk cache**: tabulating costs ~700 forward calls and 40 SVDs (1-3 s
idle, far more on a loaded machine). With a ``cache_key`` (a JSON-able
description of the forward model, e.g. ``predictor_cache_key``) the
tabulated SVD factors are stored as ``surrogate-<sha256>.npz`` in
``cache_dir`` (default ``default_cache_dir()``: ``$RACKET_IMPACT_CACHE_DIR``,
``$XDG_CACHE_HOME/racket_impact_ros`` or ``~/.cache/racket_impact_ros``).
The hash covers the key, every setting the tables depend on,
``CACHE_FORMAT_VERSION``, the package, numpy and scipy versions. Written
atomically (temporary file + ``os.replace``), read with
``allow_pickle=False``; a file that is unreadable, of another key, format or
shape, non-finite, or whose stored two-point forward probe the forward model
no longer reproduces (a code change under the same configuration) is ignored
and rebuilt. ``cache=False`` or ``RACKET_IMPACT_CACHE=0`` switches it off;
``cache_status`` says 'off', 'hit', 'miss' (built and written), 'invalid'
(rebuilt) or 'write_failed'.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Mapping, NamedTuple, Optional, Sequence, Tuple

import numpy as np
from scipy import interpolate, linalg
from scipy import signal as sps

from racket_impact_ros.signal.surrogate_cache import (CACHE_FORMAT_VERSION, cache_enabled_by_env, default_cache_dir,
                                                      jsonable, package_version)
from racket_impact_ros.signal.surrogate_kernel import sensor_bands
from racket_impact_ros.signal.window_math import cumtrapz

#: ``forward(location_m, relative_speed_mps, t_s) -> {sensor: (len(t_s),) array}``: shock-axis
#: acceleration (m/s^2) at times t_s (s) after contact start.
ForwardModel = Callable[[float, float, np.ndarray], Mapping[str, np.ndarray]]

_log = logging.getLogger(__name__)


@dataclass
class SensorTable:
    """Surrogate of one sensor: per speed node, location coefficients x time basis."""

    coef: np.ndarray        # (nv, nf, R) on the fine location table
    basis: np.ndarray       # (nv, R, nt) low-passed time basis (per unit speed)
    rank: np.ndarray        # (nv,) ranks before zero padding
    cd: np.ndarray          # (nf, nv, 2, R): coef and its location derivative (per m), location-major
    grid_table: np.ndarray  # (nt, nv', 2R): basis on every ``grid_speed_stride``-th speed node, its step difference
    gather_all: np.ndarray  # per band (nt * nv, 4R) rows stacked (split sensors: both bands), see _finish_tables
    grid_coef: Any = None   # (key, coef^T, coef (x) coef) on a grid's locations, cached by its user


class SurrogateAxes(NamedTuple):
    """The tables' axes in the order the compiled kernels take them."""

    u_nodes: np.ndarray   # (nv,) ln of the speed nodes (ln m/s)
    lag_den: np.ndarray   # (nv - 3, 4) cubic Lagrange denominators per bracket start
    xf0: float            # first location of the fine table (m)
    dxf: float            # fine table step (m)
    nf: int               # fine table size
    t0: float             # first master time (s, relative to contact start)
    inv_dt: float         # master rate (Hz)
    nt: int               # master time samples


class WaveformSurrogate:
    """SVD surrogate of ``forward`` over a (location, speed) box and a master time span
    (see the module docstring).

    sensors: the forward model's outputs to tabulate; split: those of them tabulated as
    rigid-body part (``rigid_forward``, same signature as ``forward``) and modal remainder.
    time_span_s: (first, last) master time (s, relative to contact start; before it the
    waveforms are zero). domain: 'velocity' (the waveforms integrated) or 'acceleration'.
    lowpass_hz, filter_order: the zero-phase Butterworth low-pass applied to the time bases.
    grid_speed_stride: every how many speed nodes ``SensorTable.grid_table`` keeps.
    cache_key, cache, cache_dir: the on-disk cache (module docstring).
    """

    def __init__(self, forward: ForwardModel, sensors: Sequence[str], bounds_location_m: Tuple[float, float],
                 bounds_speed_mps: Tuple[float, float], time_span_s: Tuple[float, float], *,
                 split: Sequence[str] = (), rigid_forward: Optional[ForwardModel] = None,
                 domain: str = 'velocity', lowpass_hz: float = 1000.0, filter_order: int = 2,
                 location_node_step_m: float = 0.01, n_speed_nodes: int = 20, master_rate_hz: float = 40000.0,
                 max_rank: int = 12, rank_tolerance: float = 1e-7, grid_speed_stride: int = 1,
                 cache_key: Any = None, cache: Optional[bool] = None, cache_dir: Optional[os.PathLike] = None):
        if split and rigid_forward is None:
            raise ValueError('WaveformSurrogate: split sensors need rigid_forward')
        self.forward = forward
        self.rigid_forward = rigid_forward
        self.sensors = tuple(sensors)
        self.split = tuple(s for s in self.sensors if s in set(split))
        self.bounds_location_m = (float(bounds_location_m[0]), float(bounds_location_m[1]))
        self.bounds_speed_mps = (float(bounds_speed_mps[0]), float(bounds_speed_mps[1]))
        self.domain = domain
        self.lowpass_hz = float(lowpass_hz)
        self.filter_order = int(filter_order)
        self.grid_speed_stride = max(1, int(grid_speed_stride))
        lo, hi = self.bounds_location_m
        vlo, vhi = self.bounds_speed_mps
        nx = max(4, int(math.ceil((hi - lo) / location_node_step_m)) + 1)
        self.x_nodes = np.linspace(lo, hi, nx)
        self.u_nodes = np.linspace(math.log(vlo), math.log(vhi), int(n_speed_nodes))
        self.dt = 1.0 / float(master_rate_hz)
        t0, t1 = (float(t) for t in time_span_s)
        self.nt = int(math.ceil((t1 - t0) / self.dt)) + 1
        self.t0 = t0
        self.tm = t0 + self.dt * np.arange(self.nt)
        self.xf0 = lo
        self.dxf = min(2.5e-4, (hi - lo) / 200)
        self.nf = int(math.ceil((hi - lo) / self.dxf)) + 1
        self._sos = sps.butter(self.filter_order, self.lowpass_hz, btype='low', fs=1.0 / self.dt, output='sos')
        self.cache_status = 'off'
        self.cache_path: Optional[Path] = None
        self._cache_hash = ''
        if cache_key is not None and cache is not False and cache_enabled_by_env():
            settings = dict(
                format=CACHE_FORMAT_VERSION, package=package_version(), numpy=np.__version__,
                scipy=__import__('scipy').__version__, forward=cache_key,
                rigid=None if rigid_forward is None else
                f'{getattr(rigid_forward, "__module__", "")}.{getattr(rigid_forward, "__qualname__", "")}',
                sensors=list(self.sensors), split=list(self.split), bounds_location_m=[lo, hi],
                bounds_speed_mps=[vlo, vhi], time_span_s=[t0, t1], lowpass_hz=self.lowpass_hz,
                filter_order=self.filter_order, location_node_step_m=float(location_node_step_m),
                n_speed_nodes=int(n_speed_nodes), master_rate_hz=float(master_rate_hz), max_rank=int(max_rank),
                rank_tolerance=float(rank_tolerance), domain=self.domain)
            text = json.dumps(jsonable(settings), sort_keys=True, allow_nan=True)
            self._cache_hash = hashlib.sha256(text.encode()).hexdigest()
            folder = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
            self.cache_path = folder / f'surrogate-{self._cache_hash[:32]}.npz'
        t_build = time.perf_counter()
        raw = self._load_cache(self.cache_path) if self.cache_path is not None else None
        if raw is not None:
            self.cache_status = 'hit'
        else:
            if self.cache_path is not None and self.cache_status != 'invalid':
                self.cache_status = 'miss'
            raw = self._tabulate(int(max_rank), float(rank_tolerance))
            if self.cache_path is not None:
                self._save_cache(self.cache_path, raw)
        self._finish_tables(raw)
        #: wall time of the construction (s): tabulation or cache load, and the finishing
        self.build_time_s = time.perf_counter() - t_build

    # ------------------------------------------------------------------ evaluation
    def bands(self, s: str, t: np.ndarray, x: float, v: float, shift: float, alpha: float = 1.0,
              beta: float = 1.0, modal_shift: float = 0.0) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Surrogate of sensor ``s`` at times t (s, relative to the detected onset) for a hit
        at x (m) with relative speed v (m/s), per band: (N, 4 nb) with band b's columns
        4b .. 4b+3 = its response m_b, dm_b/dx, c dw/du (so that dm_b/dv = that + m_b / v,
        u = ln v) and dm_b/dtau (model-time derivative). Bands: rigid-body part at model time
        tau = beta (t - shift) (its pulse duration) and modal part at alpha (t - shift) (the
        hand-held frame's modal time constants) for a split sensor; otherwise one band, the
        whole response at alpha (t - shift). A split sensor's modal part is that of a hit at
        x + modal_shift (m). Also returns t - shift (s) and the bands' time scales. Compiled:
        ``surrogate_kernel.sensor_bands``, the fit's own evaluation."""
        tab = self.tables[s]
        return sensor_bands(tab.gather_all, tab.cd, s in self.split, *self.axes,
                            np.ascontiguousarray(t, dtype=float), float(x), float(v), float(shift), float(alpha),
                            float(beta), float(modal_shift))

    def value(self, s: str, t: np.ndarray, x: float, v: float, shift: float = 0.0,
              alpha: float = 1.0) -> np.ndarray:
        """The surrogate's response of sensor ``s`` (sum of its bands) at times t (s), in the
        tables' domain (m/s per velocity, m/s^2 per acceleration)."""
        return self.bands(s, t, x, v, shift, alpha)[0][:, 0::4].sum(axis=1)

    def relative_error(self, t_start_s: float, t_end_s: float, n: int = 6) -> float:
        """Relative RMS error of the surrogate against the low-passed forward model at ``n``
        random off-node (location, speed) points, on a 10 kHz axis from t_start_s to t_end_s
        (s, relative to contact start)."""
        rng = np.random.default_rng(12345)
        lo, hi = self.bounds_location_m
        num = den = 0.0
        t_eval = np.arange(t_start_s, t_end_s, 1.0 / 10000.0)
        for _ in range(n):
            x = rng.uniform(lo, hi)
            v = math.exp(rng.uniform(self.u_nodes[0], self.u_nodes[-1]))
            out = self._call(self.forward, self.sensors, x, v, self.tm)
            for s in self.sensors:
                wave = cumtrapz(out[s], self.dt) if self.domain == 'velocity' else out[s]
                truth = np.interp(t_eval, self.tm, sps.sosfiltfilt(self._sos, wave))
                model = self.value(s, t_eval, x, v)
                num += float(np.sum((model - truth) ** 2))
                den += float(np.sum(truth ** 2))
        return math.sqrt(num / den) if den > 0 else math.nan

    # ------------------------------------------------------------------ tabulation
    @staticmethod
    def _call(fn: ForwardModel, sensors: Sequence[str], x: float, v: float, t: np.ndarray) -> Dict[str, np.ndarray]:
        """``fn(x, v, t)`` checked: a finite waveform per sensor, zero before contact."""
        out = fn(float(x), float(v), t)
        result = {}
        for s in sensors:
            if s not in out:
                raise ValueError(f'WaveformSurrogate: forward model returned no {s!r} waveform (has {sorted(out)})')
            a = np.asarray(out[s], dtype=float).reshape(-1)
            if a.shape != t.shape or not np.all(np.isfinite(a)):
                raise ValueError(f'WaveformSurrogate: forward model {s!r} waveform at x={x:.4f} m, '
                                 f'v={v:.2f} m/s is not a finite array of {t.size} samples')
            result[s] = np.where(t >= 0.0, a, 0.0)
        return result

    def _tabulate(self, max_rank: int, tol: float) -> Dict[str, Dict[str, np.ndarray]]:
        """The expensive part: forward calls on the (location, speed) nodes and
        one SVD per speed node and sensor. Returns per sensor the location
        coefficients on the nodes (nv, nx, R), the low-passed time bases of the
        rigid/whole band and the modal band (nv, R, nt) and the ranks (nv,),
        zero-padded to the sensor's largest rank."""
        nt = self.nt
        nx = self.x_nodes.size
        raw: Dict[str, list] = {s: [] for s in self.sensors}
        pos = self.tm >= 0.0   # the forward model is zero before contact: call it on t >= 0 only
        ipos = np.nonzero(pos)[0]
        for u in self.u_nodes:
            v = math.exp(u)
            tab = {s: np.zeros((nx, 2 * nt if s in self.split else nt)) for s in self.sensors}
            for ix, x in enumerate(self.x_nodes):
                out = self._call(self.forward, self.sensors, x, v, self.tm[pos])
                rig = self._call(self.rigid_forward, self.split, x, v, self.tm[pos]) if self.split else {}
                for s in self.sensors:
                    if s in self.split:
                        # [rigid-body part | modal remainder] side by side: one SVD,
                        # common location coefficients, two time bases
                        tab[s][ix, nt + ipos] = (out[s] - rig[s]) / v
                        tab[s][ix, ipos] = rig[s] / v
                    else:
                        tab[s][ix, ipos] = out[s] / v
            if self.domain == 'velocity':
                for s in self.sensors:
                    tab[s][:, :nt] = cumtrapz(tab[s][:, :nt], self.dt)
                    if s in self.split:
                        tab[s][:, nt:] = cumtrapz(tab[s][:, nt:], self.dt)
            for s in self.sensors:
                uu, sv, vt = linalg.svd(tab[s], full_matrices=False, check_finite=False)
                energy = sv ** 2
                total = energy.sum()
                if total <= 0:
                    rank = 1
                else:
                    left = 1.0 - np.cumsum(energy) / total
                    rank = int(np.searchsorted(-left, -tol) + 1)
                    rank = max(1, min(rank, max_rank, sv.size))
                b = vt[:rank]
                low = sps.sosfiltfilt(self._sos, b[:, :nt], axis=-1)
                high = sps.sosfiltfilt(self._sos, b[:, nt:], axis=-1) if s in self.split else np.zeros_like(low)
                raw[s].append((uu[:, :rank] * sv[:rank], low, high))
        out: Dict[str, Dict[str, np.ndarray]] = {}
        nv = self.u_nodes.size
        for s in self.sensors:
            R = max(c.shape[1] for c, _, _ in raw[s])
            c_nodes = np.zeros((nv, nx, R))
            low = np.zeros((nv, R, nt))
            high = np.zeros((nv, R, nt))
            ranks = np.zeros(nv, dtype=np.int64)
            for iv, (c, lo_b, hi_b) in enumerate(raw[s]):
                r = c.shape[1]
                ranks[iv] = r
                c_nodes[iv, :, :r] = c
                low[iv, :r] = lo_b
                high[iv, :r] = hi_b
            out[s] = dict(c_nodes=c_nodes, low=low, high=high, rank=ranks)
        return out

    def _finish_tables(self, raw: Mapping[str, Mapping[str, np.ndarray]]) -> None:
        """Cheap, deterministic part of the surrogate from the tabulated SVD
        factors: location splines onto the fine table, time derivatives and
        the gather layout the kernels read."""
        nv, nt, nf = self.u_nodes.size, self.nt, self.nf
        xf = self.xf0 + self.dxf * np.arange(nf)
        xf[-1] = min(xf[-1], self.bounds_location_m[1])
        self.tables: Dict[str, SensorTable] = {}
        for s in self.sensors:
            c_nodes, low, high, ranks = (np.asarray(raw[s][k]) for k in ('c_nodes', 'low', 'high', 'rank'))
            R = c_nodes.shape[2]
            coef = np.zeros((nv, nf, R))
            dcoef = np.zeros((nv, nf, R))
            for iv in range(nv):
                r = int(ranks[iv])
                spline = interpolate.CubicSpline(self.x_nodes, c_nodes[iv, :, :r], axis=0, bc_type='not-a-knot')
                coef[iv, :, :r] = spline(xf)
                dcoef[iv, :, :r] = spline(xf, 1)
            basis = low + high
            dbasis = np.gradient(basis, self.dt, axis=-1)
            dlow = np.gradient(low, self.dt, axis=-1)
            dhigh = dbasis - dlow
            gathers = []
            for b, db in ((low, dlow), (high, dhigh)) if s in self.split else ((low, dlow),):
                # time-major rows (nt, nv, 4R): [basis_k, dbasis_k, basis_k+1 - basis_k,
                # dbasis_k+1 - dbasis_k], one gather of 4 rows per sample time
                g = np.zeros((nt, nv, 4 * R))
                g[:, :, :R] = b.transpose(2, 0, 1)
                g[:, :, R:2 * R] = db.transpose(2, 0, 1)
                g[:-1, :, 2 * R:] = g[1:, :, :2 * R] - g[:-1, :, :2 * R]
                gathers.append(g.reshape(nt * nv, 4 * R))
            gather_all = np.concatenate(gathers, axis=0) if len(gathers) > 1 else gathers[0]
            cd = np.ascontiguousarray(np.stack([coef, dcoef], axis=2).transpose(1, 0, 2, 3))  # (nf, nv, 2, R)
            gb = basis[::self.grid_speed_stride].transpose(2, 0, 1)              # (nt, nv', R)
            grid_table = np.zeros((nt, gb.shape[1], 2 * R))                     # [basis_k, basis_k+1 - basis_k]
            grid_table[:, :, :R] = gb
            grid_table[:-1, :, R:] = gb[1:] - gb[:-1]
            self.tables[s] = SensorTable(coef=coef, basis=basis, rank=ranks.astype(int), cd=cd,
                                         grid_table=grid_table, gather_all=gather_all)
        self.inv_dt = 1.0 / self.dt
        # cubic Lagrange denominators per bracket start
        un = [float(u) for u in self.u_nodes]
        self.lag_den = np.array([[1.0 / math.prod(un[i0 + a] - un[i0 + b] for b in range(4) if b != a)
                                  for a in range(4)] for i0 in range(len(un) - 3)])
        #: the axes the compiled kernels take after the tables
        self.axes = SurrogateAxes(self.u_nodes, self.lag_den, self.xf0, self.dxf, self.nf, self.t0, self.inv_dt,
                                  self.nt)

    # ------------------------------------------------------------------ cache
    def _probe(self) -> Dict[str, np.ndarray]:
        """Two forward calls on a coarse time axis: stored with the tables and
        compared on load, so a changed forward model (code, not configuration)
        does not use stale tables."""
        lo, hi = self.bounds_location_m
        vlo, vhi = self.bounds_speed_mps
        t = self.tm[self.tm >= 0.0][::16]
        points = ((lo + 0.3 * (hi - lo), math.sqrt(vlo * vhi)), (hi - 0.2 * (hi - lo), vhi ** 0.8 * vlo ** 0.2))
        out = {}
        for ip, (x, v) in enumerate(points):
            w = self._call(self.forward, self.sensors, x, v, t)
            for s in self.sensors:
                out[f'probe_{ip}_{s}'] = w[s]
        return out

    def _load_cache(self, path: Path) -> Optional[Dict[str, Dict[str, np.ndarray]]]:
        """The tabulated factors from ``path`` if it is a valid file for this
        surrogate's key, else None (missing, corrupt, other key, other shapes,
        or the forward model no longer reproduces the stored probe)."""
        if not path.is_file():
            return None
        nv, nx, nt = self.u_nodes.size, self.x_nodes.size, self.nt
        try:
            with np.load(path, allow_pickle=False) as z:
                if int(z['format']) != CACHE_FORMAT_VERSION or str(z['key']) != self._cache_hash:
                    raise ValueError('other format or key')
                if [str(s) for s in z['sensors']] != list(self.sensors):
                    raise ValueError('other sensors')
                if not (np.array_equal(z['x_nodes'], self.x_nodes) and np.array_equal(z['u_nodes'], self.u_nodes)
                        and np.array_equal(z['time_axis'], [self.t0, self.dt, float(nt)])):
                    raise ValueError('other grid')
                raw = {}
                for i, s in enumerate(self.sensors):
                    c_nodes, low, high = (np.array(z[f'{i}_{k}'], dtype=float) for k in ('c_nodes', 'low', 'high'))
                    rank = np.array(z[f'{i}_rank'], dtype=np.int64)
                    R = c_nodes.shape[2] if c_nodes.ndim == 3 else -1
                    if c_nodes.shape != (nv, nx, R) or low.shape != (nv, R, nt) or high.shape != (nv, R, nt) \
                            or rank.shape != (nv,) or R < 1 or rank.min() < 1 or rank.max() > R:
                        raise ValueError(f'bad table shapes for {s}')
                    if not (np.all(np.isfinite(c_nodes)) and np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
                        raise ValueError(f'non-finite table for {s}')
                    raw[s] = dict(c_nodes=c_nodes, low=low, high=high, rank=rank)
                stored = {k: np.array(z[k], dtype=float) for k in z.files if k.startswith('probe_')}
            probe = self._probe()
            if set(stored) != set(probe):
                raise ValueError('probe missing')
            for k, a in probe.items():
                ref = stored[k]
                atol = 1e-12 * max(1.0, float(np.abs(ref).max()))
                if ref.shape != a.shape or not np.allclose(a, ref, rtol=1e-9, atol=atol):
                    raise ValueError('the forward model no longer matches the stored probe')
        except Exception as exc:  # noqa: BLE001 - any problem: rebuild
            _log.info('surrogate cache %s ignored (%s: %s); rebuilding', path, type(exc).__name__, exc)
            self.cache_status = 'invalid'
            return None
        return raw

    def _save_cache(self, path: Path, raw: Mapping[str, Mapping[str, np.ndarray]]) -> None:
        """Atomic write (temporary file in the same folder + os.replace); a
        failure only costs the next start its build time."""
        tmp = None
        try:
            arrays = dict(format=np.array(CACHE_FORMAT_VERSION), key=np.array(self._cache_hash),
                          sensors=np.array(list(self.sensors)), x_nodes=self.x_nodes, u_nodes=self.u_nodes,
                          time_axis=np.array([self.t0, self.dt, float(self.nt)]), **self._probe())
            for i, s in enumerate(self.sensors):
                for k in ('c_nodes', 'low', 'high', 'rank'):
                    arrays[f'{i}_{k}'] = np.asarray(raw[s][k])
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=path.stem + '.', suffix='.tmp', dir=str(path.parent))
            with os.fdopen(fd, 'wb') as fh:
                np.savez(fh, **arrays)
                fh.flush()
                os.fsync(fh.fileno())
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o644 & ~umask)   # mkstemp's 0600 would hide a shared cache folder's files
            os.replace(tmp, path)
            tmp = None
        except Exception as exc:  # noqa: BLE001
            _log.warning('surrogate cache: could not write %s (%s: %s)', path, type(exc).__name__, exc)
            self.cache_status = 'write_failed'
        finally:
            if tmp is not None:
                try:
                    os.unlink(tmp)
                except OSError:
                    pass
