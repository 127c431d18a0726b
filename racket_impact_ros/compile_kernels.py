"""Compile the inverse estimate's numba kernels into their on-disk cache, once per install.

``make setup`` runs this (``python -m racket_impact_ros.compile_kernels``): the first process
that estimates an impact would otherwise compile them itself, about 25 s on a 2-core
machine, which a node starting under a launch timeout or a test cannot afford. It builds
the default pipeline (and with it the surrogate's disk cache) and runs both of its stages
once on a synthetic impact (``ImpactPipeline.warm_up``): the fits over two sensors and the
consistency refits over one, every kernel signature the live and offline paths use.
"""
from __future__ import annotations

import sys
import time


def main() -> int:
    """Build and warm the default pipeline; print how long it took (s)."""
    from racket_impact_ros.pipeline import ImpactPipeline
    started = time.perf_counter()
    ImpactPipeline(early_windows=True).warm_up()
    print(f'racket_impact_ros: inverse-estimate kernels compiled and cached in {time.perf_counter() - started:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
