"""SimMessageSource: the next chunk is simulated ahead, in a background thread, and the
messages are those of the session plan, in publishing order."""
import os
import threading

import numpy as np

from racket_impact_ros import sources
from racket_impact_ros.bag import encodings
from racket_impact_ros.sim.session import iter_session_chunks


def test_the_next_chunk_is_simulated_while_the_current_one_is_published():
    settings = sources.SimSettings(strokes=2, seed=4)
    source = sources.SimMessageSource(settings)
    try:
        first = source.next()
        assert first is not None
        # without another call, the following chunk is (being) simulated in the background
        ahead = source._next_chunk.result(timeout=120)
        assert ahead and ahead[0].time_ns > source._queue[-1].time_ns
        # at a low priority (Linux: threads have their own nice value; the publishing thread keeps its)
        worker = next(t for t in threading.enumerate() if t.name.startswith('sim_ahead'))
        assert os.getpriority(os.PRIO_PROCESS, worker.native_id) >= sources.SIM_AHEAD_NICE
        messages = [first]
        while (message := source.next()) is not None:
            messages.append(message)
    finally:
        source.close()
    stamps = [m.time_ns for m in messages]
    assert stamps == sorted(stamps)
    # the same samples as the simulator's own chunks
    grip = [encodings.decode_block(m.raw, 'grip') for m in messages if m.key == 'grip']
    got = np.concatenate([b.accel for b in grip])
    chunks = list(iter_session_chunks(source.plan, racket=settings.racket, ball=settings.ball,
                                      strings=settings.strings, arm=settings.arm, layout=settings.layout,
                                      chunk_s=0.5))
    want = np.concatenate([c.streams['grip'].accel for c in chunks]).astype(np.float32)
    np.testing.assert_array_equal(got, want)
    assert sum(m.key == 'truth' for m in messages) == sum(len(c.truth) for c in chunks) == 2
