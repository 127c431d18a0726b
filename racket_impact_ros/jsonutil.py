"""JSON for records: numpy scalars and arrays converted, NaN/inf -> null."""
from __future__ import annotations

import json
import math
from typing import Any, Iterable

import numpy as np


def lookup(record: Any, path: Iterable[str]) -> Any:
    """The value at ``path`` (keys, outermost first) in nested dicts; None where a level is missing."""
    value = record
    for key in path:
        if not isinstance(value, dict):
            return None
        value = value.get(key)
    return value


def _key(key: Any) -> str:
    """A dict key as JSON writes it (true / false / null for booleans and None, str otherwise)."""
    if key is None:
        return 'null'
    if isinstance(key, (bool, np.bool_)):
        return 'true' if key else 'false'
    return str(key)


def json_safe(value: Any) -> Any:
    """A copy of ``value`` that ``json.dumps(..., allow_nan=False)`` accepts."""
    if isinstance(value, dict):
        return {_key(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return [json_safe(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def _numpy_default(value: Any) -> Any:
    """``json.dumps``'s fallback for the numpy values ``json_safe`` converts (arrays, scalars)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    raise TypeError(f'{type(value).__name__} is not JSON serializable')


def dumps(value: Any) -> str:
    """Strict JSON text of a record: the text of ``json_safe(value)``. A record without
    non-finite numbers or odd keys is encoded directly (the C encoder, numpy values through
    ``_numpy_default``: the same text at about half the cost of copying the record first);
    one with them (NaN, inf -> null) goes through ``json_safe``."""
    try:
        return json.dumps(value, allow_nan=False, separators=(',', ':'), default=_numpy_default)
    except (ValueError, TypeError):
        return json.dumps(json_safe(value), allow_nan=False, separators=(',', ':'))
