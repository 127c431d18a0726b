"""On-disk cache of the inverse estimator's surrogate tables
(racket_impact_ros.signal.inverse): a hit reproduces the tables exactly and
skips the tabulation, a corrupt or stale file is rebuilt, the key follows the
configuration, and the cache can be switched off."""
import dataclasses
import functools
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import inverse_synth as S  # noqa: E402

from racket_impact_ros import config  # noqa: E402
from racket_impact_ros.signal.inverse import ImpactEstimator, predictor_cache_key  # noqa: E402
from racket_impact_ros.signal.surrogate_cache import jsonable  # noqa: E402

#: a coarse surrogate: these tests are about the cache, not the fit
FAST = dict(validate_surrogate=False, n_speed_nodes=6, location_node_step_m=0.04, master_rate_hz=20000.0)
KEY = {'model': 'inverse_synth', 'revision': 1}


class Counting:
    """The synthetic forward model, counting its calls."""

    def __init__(self, **kw):
        self.calls = 0
        self.fn = functools.partial(S.waveforms, **kw)

    def __call__(self, x, v, t):
        self.calls += 1
        return self.fn(x, v, t)


def _tables_equal(a: ImpactEstimator, b: ImpactEstimator) -> bool:
    for s in a.sensors:
        ta, tb = a.surrogate.tables[s], b.surrogate.tables[s]
        arrays = [(ta.coef, tb.coef), (ta.basis, tb.basis),
                  (ta.rank, tb.rank), (ta.cd, tb.cd), (ta.grid_table, tb.grid_table), (ta.gather_all, tb.gather_all)]
        if not all(x.shape == y.shape and np.array_equal(x, y) for x, y in arrays):
            return False
    return True


@pytest.fixture(autouse=True)
def _clean_env(monkeypatch):
    for name in ('RACKET_IMPACT_CACHE', 'RACKET_IMPACT_CACHE_DIR', 'XDG_CACHE_HOME'):
        monkeypatch.delenv(name, raising=False)


def test_miss_then_hit_identical(tmp_path):
    f1 = Counting()
    a = ImpactEstimator(f1, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    assert a.cache_status == 'miss' and a.cache_path.is_file() and a.cache_path.parent == tmp_path
    assert f1.calls > 50
    f2 = Counting()
    b = ImpactEstimator(f2, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    assert b.cache_status == 'hit' and b.cache_path == a.cache_path
    assert f2.calls == 2          # only the probe that checks the forward model still matches
    assert _tables_equal(a, b)
    rng = np.random.default_rng(4)
    data = S.measure(0.55, 30.0, rng)[:3]
    ea, eb = a.estimate(*data), b.estimate(*data)
    assert ea.location_m == eb.location_m and ea.relative_speed_mps == eb.relative_speed_mps
    assert not list(tmp_path.glob('*.tmp'))     # atomic write leaves no temporary file


@pytest.mark.parametrize('damage', ['garbage', 'truncated', 'empty', 'other_shapes'])
def test_corrupt_file_is_rebuilt(tmp_path, damage):
    a = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    path = a.cache_path
    blob = path.read_bytes()
    if damage == 'garbage':
        path.write_bytes(b'not an npz file' * 100)
    elif damage == 'truncated':
        path.write_bytes(blob[:len(blob) // 2])
    elif damage == 'empty':
        path.write_bytes(b'')
    else:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        arrays['0_low'] = arrays['0_low'][:, :, :-5]
        with open(path, 'wb') as fh:
            np.savez(fh, **arrays)
    b = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    assert b.cache_status == 'invalid'
    assert _tables_equal(a, b)
    c = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    assert c.cache_status == 'hit'      # the rebuild rewrote a good file


def test_changed_forward_model_with_the_same_key_is_rebuilt(tmp_path):
    """The key describes the configuration; a code change of the forward model
    that keeps it is caught by the stored probe."""
    ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    other = functools.partial(S.waveforms, modal_scale=1.1 * S.MODAL_SCALE)
    b = ImpactEstimator(other, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    assert b.cache_status == 'invalid'
    fresh = ImpactEstimator(other, S.FACE, **FAST)
    assert fresh.cache_status == 'off'
    assert _tables_equal(b, fresh)


def test_key_follows_the_configuration(tmp_path):
    base = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    paths = {base.cache_path}
    for kw in (dict(cache_key={**KEY, 'revision': 2}), dict(lowpass_hz=800.0), dict(n_speed_nodes=7),
               dict(bounds_speed_mps=(5.0, 70.0)), dict(domain='acceleration'), dict(sensors=('grip',))):
        e = ImpactEstimator(S.waveforms, S.FACE, **{**FAST, 'cache_key': KEY, 'cache_dir': tmp_path, **kw})
        assert e.cache_status == 'miss', kw
        paths.add(e.cache_path)
    assert len(paths) == 7
    # settings the tables do not depend on share the file
    e = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=tmp_path, ambiguity_chi2=4.0, **FAST)
    assert e.cache_status == 'hit' and e.cache_path == base.cache_path


def test_predictor_key_follows_its_dataclasses():
    parts = {k: config.resolve(k) for k in ('racket', 'ball', 'strings', 'arm', 'layout')}
    fake = types.SimpleNamespace(**parts)
    key = predictor_cache_key(fake)
    assert key is not None and predictor_cache_key(types.SimpleNamespace(**parts)) == key
    heavier = dataclasses.replace(parts['racket'], mass_kg=parts['racket'].mass_kg * 1.01)
    assert predictor_cache_key(types.SimpleNamespace(**{**parts, 'racket': heavier})) != key
    assert predictor_cache_key(types.SimpleNamespace(racket=parts['racket'])) is None
    # the hashed form is exact and stable
    text = json.dumps(jsonable(key), sort_keys=True)
    assert text == json.dumps(jsonable(predictor_cache_key(fake)), sort_keys=True)


def test_cache_can_be_disabled(tmp_path, monkeypatch):
    e = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=tmp_path, cache=False, **FAST)
    assert e.cache_status == 'off' and e.cache_path is None
    e = ImpactEstimator(S.waveforms, S.FACE, cache_dir=tmp_path, **FAST)      # no key: a generic callable
    assert e.cache_status == 'off'
    monkeypatch.setenv('RACKET_IMPACT_CACHE', '0')
    e = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=tmp_path, **FAST)
    assert e.cache_status == 'off'
    assert not list(tmp_path.iterdir())


def test_cache_folder_from_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path / 'xdg'))
    e = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, **FAST)
    assert e.cache_path.parent == tmp_path / 'xdg' / 'racket_impact_ros' and e.cache_path.is_file()
    monkeypatch.setenv('RACKET_IMPACT_CACHE_DIR', str(tmp_path / 'explicit'))
    e = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, **FAST)
    assert e.cache_path.parent == tmp_path / 'explicit' and e.cache_status == 'miss'


def test_unwritable_cache_does_not_break_the_estimator(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    e = ImpactEstimator(S.waveforms, S.FACE, cache_key=KEY, cache_dir=blocker / 'sub', **FAST)
    assert e.cache_status == 'write_failed'
    rng = np.random.default_rng(5)
    assert np.isfinite(e.estimate(*S.measure(0.55, 30.0, rng)[:3]).location_m)
