"""Record JSON (``jsonutil.dumps``): numpy values converted, non-finite numbers written as
null, and the direct encoding the same text as the copy through ``json_safe``."""
import json

import numpy as np

from racket_impact_ros.jsonutil import dumps, json_safe


def record(nan: bool) -> dict:
    return {'impact_id': np.int64(7), 'ok': np.bool_(True), 'x': np.float64(0.525), 'plain': 1.5,
            'flags': ('a', 'b'), 'cov': np.arange(4.0).reshape(2, 2), 'nested': [{'v': np.float32(2.5)}],
            2: 'int key', True: 'bool key', None: 'none key',
            'sigma': np.float64('nan') if nan else np.float64(0.1)}


def test_finite_record_direct_encoding_matches_the_safe_copy():
    text = dumps(record(nan=False))
    assert text == json.dumps(json_safe(record(nan=False)), allow_nan=False, separators=(',', ':'))
    back = json.loads(text)
    assert back['impact_id'] == 7 and back['ok'] is True and back['cov'] == [[0.0, 1.0], [2.0, 3.0]]
    assert back['2'] == 'int key' and back['true'] == 'bool key' and back['null'] == 'none key'


def test_non_finite_numbers_become_null():
    text = dumps(record(nan=True))
    back = json.loads(text)
    assert back['sigma'] is None
    assert 'NaN' not in text
    assert dumps({'a': np.array([1.0, np.inf])}) == '{"a":[1.0,null]}'
