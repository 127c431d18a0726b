"""Message sources for the stream node, free of ROS: the lab simulator
streamed chunk by chunk, or a recorded bag replayed from its raw bytes.

A source yields :class:`OutMessage` in session-time order: the time at which
the message exists (a block exists once its last sample is measured), the
key it goes out on ('grip', 'wrist', 'elbow' or 'truth') and its CDR bytes.
"""
from __future__ import annotations

import json
import os
import threading
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Dict, Iterator, List, Mapping, Optional

import numpy as np

from racket_impact_ros.bag import encodings
from racket_impact_ros.bag.reader import open_bag
from racket_impact_ros.streams import SENSORS, TRUTH_TOPIC, SampleBlock


@dataclass(frozen=True)
class OutMessage:
    """One message to publish at session time ``time_ns``."""

    time_ns: int
    key: str
    raw: bytes


class MessageSource:
    """Interface: ``encodings`` (key -> 'block' | 'imu' | 'string'), ``next()``, ``close()``."""

    encodings: Dict[str, str]

    def next(self) -> Optional[OutMessage]:
        """The next message, or None when exhausted."""
        raise NotImplementedError

    def describe(self) -> str:
        """One line for the log."""
        raise NotImplementedError

    def close(self) -> None:
        """Release files."""


class BagMessageSource(MessageSource):
    """Replays a bag's sensor topics (and truth) from their raw CDR bytes.

    Times are the bag's receive times shifted so the first replayed message
    is at 0; with ``loop`` each pass is appended after the previous one.
    """

    def __init__(self, path: str, mapping: Optional[Mapping[str, str]] = None, start_offset_s: float = 0.0,
                 duration_s: float = 0.0, loop: bool = False):
        self.path = path
        self.bag = open_bag(path)
        self.topics = self.bag.sensor_topics(mapping)
        self.key_of = {topic: sensor for sensor, topic in self.topics.items()}
        if TRUTH_TOPIC in self.bag.topics:
            self.key_of[TRUTH_TOPIC] = 'truth'
        self.encodings = {key: (self.bag.topics[topic].encoding if key != 'truth' else 'string')
                          for topic, key in self.key_of.items()}
        begin = self.bag.start_ns or 0
        self.start_ns = begin + int(start_offset_s * 1e9)
        self.end_ns = self.start_ns + int(duration_s * 1e9) if duration_s > 0 else None
        self.loop = loop
        self._pass = 0
        self._pass_span_ns = 0
        self._iter = self._messages()

    def _messages(self) -> Iterator[OutMessage]:
        while True:
            last = self.start_ns
            offset = self._pass * self._pass_span_ns
            for topic, _type, stamp, raw in self.bag.iter_raw(list(self.key_of), self.start_ns, self.end_ns):
                last = stamp
                yield OutMessage(stamp - self.start_ns + offset, self.key_of[topic], raw)
            if not self.loop:
                return
            self._pass_span_ns = max(self._pass_span_ns, last - self.start_ns + 10_000_000)
            self._pass += 1

    def next(self) -> Optional[OutMessage]:
        """The next replayed message (time in ns from the first one), or None when the bag is exhausted."""
        return next(self._iter, None)

    def describe(self) -> str:
        """One line for the log: the bag path and which topic feeds which key."""
        return f'bag {self.path}: ' + ', '.join(f'{k}<-{t}' for t, k in self.key_of.items())

    def close(self) -> None:
        """Close the bag's files."""
        self.bag.close()


@dataclass
class SimSettings:
    """What the stream node asks of the simulator."""

    strokes: int = 20
    duration_s: float = 0.0
    seed: int = 1
    sample_rate_hz: float = 20000.0
    block_duration_s: float = 0.01
    sensor_set: str = 'lab'
    session_preset: str = 'default_lab'
    racket: str = 'seed_graphite'
    ball: str = 'itf_standard'
    strings: str = 'nylon'
    arm: str = 'adult_male'
    layout: str = 'paper_layout'
    encodings: Dict[str, str] = field(default_factory=lambda: {s: 'block' for s in SENSORS})


def encode_stream_chunk(sensor: str, frame_id: str, times_ns: np.ndarray, accel: np.ndarray, encoding: str,
                        samples_per_block: int) -> List[OutMessage]:
    """Encode one sensor's consecutive samples as block or per-sample Imu messages."""
    if len(times_ns) == 0:
        return []
    if encoding == 'imu':
        raws = encodings.encode_imu_many(frame_id, times_ns, accel)
        return [OutMessage(int(t), sensor, raw) for t, raw in zip(times_ns, raws)]
    out = []
    for start in range(0, len(times_ns), samples_per_block):
        times = times_ns[start:start + samples_per_block]
        stamp = int(times[0])
        block = SampleBlock(sensor, frame_id, stamp, ((times - stamp) * 1e-9).astype(np.float32),
                            np.ascontiguousarray(accel[start:start + samples_per_block], dtype=np.float32))
        out.append(OutMessage(int(times[-1]), sensor, encodings.encode_block(block)))
    return out


def truth_message(record: dict) -> OutMessage:
    """A truth record, published at its stroke's impact time."""
    return OutMessage(int(record['impact_time_ns']), 'truth', encodings.encode_string(json.dumps(record)))


#: Nice increment of the simulator's look-ahead thread: it has a chunk's time (0.5 s) of slack,
#: while the impact pipeline on the same cores has milliseconds.
SIM_AHEAD_NICE = 10


def _lower_this_threads_priority() -> None:
    """Linux: raise the calling thread's nice value to SIM_AHEAD_NICE (threads have their own;
    a thread already that low keeps its value). Elsewhere, or refused: no change."""
    try:
        tid = threading.get_native_id()
        if os.getpriority(os.PRIO_PROCESS, tid) < SIM_AHEAD_NICE:
            os.setpriority(os.PRIO_PROCESS, tid, SIM_AHEAD_NICE)
    except (AttributeError, OSError):
        pass


class SimMessageSource(MessageSource):
    """Streams a simulated session chunk by chunk (never the whole session in memory).

    The next chunk is simulated and encoded in a background thread while the current one is
    being published, at a lower priority (``SIM_AHEAD_NICE``): a chunk holding a stroke
    costs ~150 ms of simulation, which computed on demand stalled the stream and then sent
    its first blocks in one burst (an impact's data arriving all at once, unlike a
    sensor's), and which competes for the cores with the impact pipeline the session
    feeds. Chunks come out in order and are the same as without the thread.
    """

    def __init__(self, settings: SimSettings, chunk_s: float = 0.5):
        from racket_impact_ros.sim.session import SessionPlan, iter_session_chunks

        self.settings = settings
        overrides = dict(seed=settings.seed, sample_rate_hz=settings.sample_rate_hz, sensor_set=settings.sensor_set)
        if settings.strokes > 0:
            overrides.update(n_strokes=settings.strokes, duration_s=0.0)
        else:
            overrides.update(duration_s=settings.duration_s)
        self.plan = SessionPlan.from_preset(settings.session_preset, **overrides)
        self.encodings = dict(settings.encodings, truth='string')
        self.samples_per_block = max(1, int(round(settings.block_duration_s * settings.sample_rate_hz)))
        self._chunks = iter_session_chunks(self.plan, racket=settings.racket, ball=settings.ball,
                                           strings=settings.strings, arm=settings.arm, layout=settings.layout,
                                           chunk_s=chunk_s)
        self._queue: List[OutMessage] = []
        self._cursor = 0
        self._ahead = ThreadPoolExecutor(max_workers=1, thread_name_prefix='sim_ahead',
                                         initializer=_lower_this_threads_priority)
        self._next_chunk: Future = self._ahead.submit(self._simulate_next)

    def _simulate_next(self) -> Optional[List[OutMessage]]:
        """The next chunk's messages in publishing order (None at the end of the session)."""
        chunk = next(self._chunks, None)
        if chunk is None:
            return None
        messages = [truth_message(record) for record in chunk.truth]
        for sensor, stream in chunk.streams.items():
            messages.extend(encode_stream_chunk(sensor, stream.frame_id, stream.times_ns, stream.accel,
                                                self.encodings[sensor], self.samples_per_block))
        messages.sort(key=lambda m: (m.time_ns, m.key))
        return messages

    def _refill(self) -> bool:
        messages = self._next_chunk.result()
        if messages is None:
            return False
        self._next_chunk = self._ahead.submit(self._simulate_next)
        self._queue, self._cursor = messages, 0
        return True

    def next(self) -> Optional[OutMessage]:
        """The next simulated message in publishing order, or None at the end of the session."""
        while self._cursor >= len(self._queue):
            if not self._refill():
                return None
        message = self._queue[self._cursor]
        self._cursor += 1
        return message

    def close(self) -> None:
        """Stop simulating ahead (a chunk already being simulated is finished and dropped)."""
        self._ahead.shutdown(wait=False, cancel_futures=True)

    def describe(self) -> str:
        """One line for the log: session size (strokes or s), seed, sample rate (Hz), sensors and racket."""
        plan = self.plan
        size = f'{plan.n_strokes} strokes' if not plan.duration_s else f'{plan.duration_s:g} s'
        return (f'simulated session ({size}, seed {plan.seed}, {self.settings.sample_rate_hz:g} Hz, '
                f'sensors {self.settings.sensor_set}, racket {self.settings.racket})')
