"""freeze_startup_objects: what is alive at start-up leaves the collector's passes,
garbage created later is still collected."""
import gc
import weakref

import pytest

from racket_impact_ros.gc_freeze import freeze_startup_objects


class _Node:
    pass


@pytest.fixture
def unfreeze():
    yield
    gc.unfreeze()


def _cycle():
    a, b = _Node(), _Node()
    a.other, b.other = b, a
    return weakref.ref(a)


def test_startup_objects_are_frozen_and_later_garbage_is_collected(unfreeze):
    kept = [_Node() for _ in range(100)]
    frozen = freeze_startup_objects()
    assert frozen >= len(kept)
    dead = _cycle()        # a reference cycle made after start-up, then dropped
    gc.collect()
    assert dead() is None
    # the frozen objects are not among those a full pass walks
    walked = {id(o) for o in gc.get_objects(generation=2)}
    assert not any(id(k) in walked for k in kept)
