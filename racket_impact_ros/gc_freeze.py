"""Keep the garbage collector's full passes short in the long-running processes.

A full (generation 2) collection walks every object the collector tracks: with
the pipeline loaded about 70 000 of them, 21 ms in the pipeline's child process
and 30 ms in ``impact_predictor`` (measured with ``gc.callbacks`` during a
24-stroke live session: one such pass per process in its 43 s). A pass that
falls inside an impact's early stage, or holds up the node while it hands out a
window or publishes a record, adds its whole length to that event's latency.
What is alive at the end of start-up (modules, configuration, the estimator's
tables) lives for the whole run anyway: ``gc.freeze`` takes it out of the
collector's generations, so later full passes walk only what was created since
(0.24 ms measured). Garbage created later is collected as before.
"""
from __future__ import annotations

import gc


def freeze_startup_objects() -> int:
    """Collect once, then exempt every object alive now from later collections;
    returns how many objects are frozen."""
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()
