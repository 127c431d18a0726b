"""On-disk cache of the inverse estimate's surrogate tables: where it lives, whether it is on,
and the exact JSON form of the configuration its file names hash (``ImpactEstimator``,
``racket_impact_ros.signal.inverse``, docstring item 1). No ROS imports."""
from __future__ import annotations

import dataclasses
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any, Dict, Mapping, Optional

import numpy as np

#: Version of the on-disk surrogate cache layout (and of the tabulation
#: method): bump it whenever ``WaveformSurrogate._tabulate`` or the stored arrays change.
CACHE_FORMAT_VERSION = 1

def default_cache_dir() -> Path:
    """``$RACKET_IMPACT_CACHE_DIR``, else ``$XDG_CACHE_HOME/racket_impact_ros``,
    else ``~/.cache/racket_impact_ros``."""
    explicit = os.environ.get('RACKET_IMPACT_CACHE_DIR')
    if explicit:
        return Path(explicit).expanduser()
    xdg = os.environ.get('XDG_CACHE_HOME')
    base = Path(xdg).expanduser() if xdg else Path.home() / '.cache'
    return base / 'racket_impact_ros'


def cache_enabled_by_env() -> bool:
    """False when ``RACKET_IMPACT_CACHE`` is 0/false/no/off."""
    return os.environ.get('RACKET_IMPACT_CACHE', '1').strip().lower() not in ('0', 'false', 'no', 'off')


def jsonable(obj: Any) -> Any:
    """Exact, order-stable JSON form of configuration values (for hashing)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {'__dataclass__': type(obj).__qualname__, **{k: jsonable(v) for k, v in asdict(obj).items()}}
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return {'__array__': str(obj.dtype), 'shape': list(obj.shape), 'data': jsonable(obj.ravel().tolist())}
    if isinstance(obj, (np.floating, float)):
        return repr(float(obj))     # exact (repr round-trips), NaN/inf safe
    if isinstance(obj, (np.integer, int, bool, str)) or obj is None:
        return obj.item() if isinstance(obj, np.generic) else obj
    if isinstance(obj, Path):
        return str(obj)
    return repr(obj)


def package_version() -> str:
    """Installed version of ``racket-impact-ros``, or ``'unknown'`` when not installed (source tree)."""
    try:
        from importlib.metadata import version
        return version('racket-impact-ros')
    except Exception:  # noqa: BLE001 - not installed: source tree
        return 'unknown'


#: fields the forward model does not read: labels, and the sensor layout's fields that only
#: align the streams (the detector's)
NOT_IN_KEY = ('name', 'description')
ALIGNMENT_ONLY_SUFFIXES = ('_shock_axis', '_stamp_delay_s', '_frame_id')


def predictor_cache_key(predictor: Any) -> Optional[Dict[str, Any]]:
    """Cache key of a ``racket_impact_ros.model.predictor.Predictor``'s forward
    model: its class and its racket/ball/strings/arm/layout dataclasses (and
    the contact table's force range), without their labels and the layout's
    alignment-only fields (``NOT_IN_KEY``, ``ALIGNMENT_ONLY_SUFFIXES``: presets of the
    same physics, and a remounted or delayed sensor, share the tables); None if the
    object does not look like one (then no cache is used)."""
    parts: Dict[str, Any] = {'class': f'{type(predictor).__module__}.{type(predictor).__qualname__}'}
    for name in ('racket', 'ball', 'strings', 'arm', 'layout'):
        obj = getattr(predictor, name, None)
        if obj is None or not dataclasses.is_dataclass(obj):
            return None
        parts[name] = {k: v for k, v in asdict(obj).items()
                       if k not in NOT_IN_KEY and not k.endswith(ALIGNMENT_ONLY_SUFFIXES)}
    table = getattr(predictor, 'table', None)
    max_force = getattr(table, 'max_force_n', None)
    if max_force is not None:
        parts['table_max_force_n'] = float(max_force)
    return parts
