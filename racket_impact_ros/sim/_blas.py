"""Run small dense linear algebra single-threaded.

The simulator's matrices are ~200x200; OpenBLAS threading on them is slower
than one thread and erratic on a loaded machine (measured 17 ms vs 0.2-4 s for
one eigen-decomposition). No third-party helper is assumed: the loaded
OpenBLAS libraries' own set/get-threads entry points are called via ctypes;
if none is found this is a no-op.
"""
from __future__ import annotations

import contextlib
import ctypes
from typing import Iterator

_SET = ('scipy_openblas_set_num_threads64_', 'scipy_openblas_set_num_threads', 'openblas_set_num_threads64_',
        'openblas_set_num_threads')
_GET = ('scipy_openblas_get_num_threads64_', 'scipy_openblas_get_num_threads', 'openblas_get_num_threads64_',
        'openblas_get_num_threads')
_LIBS = None


def _libraries():
    global _LIBS
    if _LIBS is not None:
        return _LIBS
    found = []
    try:
        import numpy  # noqa: F401  (make sure the BLAS is loaded)
        import scipy.linalg  # noqa: F401
        with open('/proc/self/maps', 'r', encoding='utf-8') as handle:
            paths = sorted({line.split()[-1] for line in handle if 'openblas' in line.lower() and '/' in line})
    except OSError:
        paths = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        setter = next((getattr(lib, s) for s in _SET if hasattr(lib, s)), None)
        getter = next((getattr(lib, g) for g in _GET if hasattr(lib, g)), None)
        if setter is not None and getter is not None:
            setter.argtypes = [ctypes.c_int]
            getter.restype = ctypes.c_int
            found.append((setter, getter))
    _LIBS = found
    return found


@contextlib.contextmanager
def single_threaded() -> Iterator[None]:
    """Context manager: the loaded OpenBLAS libraries run one thread inside, their thread counts are
    restored on exit (a no-op if none is found)."""
    libs = _libraries()
    before = []
    for setter, getter in libs:
        try:
            before.append(getter())
            setter(1)
        except Exception:  # pragma: no cover - defensive: never break the simulation over this
            before.append(None)
    try:
        yield
    finally:
        for (setter, _), n in zip(libs, before):
            if n:
                setter(int(n))

