"""Reading rosbag2 bags (sqlite3 or mcap, split files, segmented recordings).

``open_bag(path)`` returns a :class:`BagSource`.  Messages are read from the
storage files directly, matching connections by topic name and type: rosbags'
directory reader also compares the QoS profiles of metadata.yaml with those
stored in the file, and for bags written by older recorders those differ, so
it silently reads 0 messages while the metadata states 20.  Counts read are
always compared with metadata.yaml and differences reported.

Every user-facing failure is a :class:`BagError` whose text is one line.
"""
from __future__ import annotations

import heapq
import json
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import TYPE_CHECKING, Dict, Iterable, Iterator, List, Mapping, Optional, Tuple, Union

import numpy as np
import yaml

from racket_impact_ros.bag.encodings import (
    EncodingError, decode_blocks_arrays, decode_imu_arrays, decode_string, encoding_of_type,
    jazzy_typestore, normalize_typename,
)
from racket_impact_ros.bag.storage import BagError, StorageFile, open_mcap, open_sqlite
from racket_impact_ros.bag.typestore import build_typestore
from racket_impact_ros.bag.unstamped import Restamper
from racket_impact_ros.streams import SENSOR_TOPICS, SENSORS, TRUTH_TOPIC, SensorStream

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = ['BagError', 'TopicInfo', 'BagSource', 'open_bag', 'read_segments', 'SEGMENT_PREFIX']

SEGMENT_PREFIX = 'segment_'
#: Messages of one sensor topic decoded together. 400 blocks at 20 kHz are about 8 MB, small enough for the
#: allocator to reuse the chunk buffers instead of mapping (and page-faulting) fresh memory for each one:
#: a 10-minute 3 x 20 kHz bag decodes in 5.4 s with 400, 10.5 s with 2000 and 7.5 s with 100.
DECODE_CHUNK = 400


@dataclass
class TopicInfo:
    """One topic of a bag.

    count: messages stated by metadata.yaml (None when no metadata states it,
    e.g. the open segment of a recording); stored: messages the storage
    index/table holds; read: messages read so far by a full pass (None before).
    """

    name: str
    type: str
    count: Optional[int]
    encoding: str
    serialization_format: str = 'cdr'
    stored: Optional[int] = None
    read: Optional[int] = None


# --------------------------------------------------------------------------- metadata
def _load_metadata(path: Path) -> dict:
    metafile = path / 'metadata.yaml'
    try:
        doc = yaml.safe_load(metafile.read_text(encoding='utf-8'))
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BagError(f'{metafile}: invalid YAML ({first})') from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BagError(f'{metafile}: cannot read ({exc})') from None
    if not isinstance(doc, dict) or not isinstance(doc.get('rosbag2_bagfile_information'), dict):
        raise BagError(f'{metafile}: not rosbag2 metadata (no rosbag2_bagfile_information)')
    info = doc['rosbag2_bagfile_information']
    for key in ('storage_identifier', 'relative_file_paths', 'topics_with_message_count'):
        if key not in info:
            raise BagError(f'{metafile}: missing key {key!r}')
    return info


def _topics_from_metadata(info: dict, metafile: Path) -> Dict[str, TopicInfo]:
    topics: Dict[str, TopicInfo] = {}
    try:
        for entry in info['topics_with_message_count'] or []:
            tm = entry['topic_metadata']
            name = str(tm['name'])
            typ = normalize_typename(str(tm['type']))
            count = int(entry.get('message_count', 0))
            fmt = str(tm.get('serialization_format', 'cdr'))
            if name in topics:          # same topic twice (type change): add counts
                topics[name].count = (topics[name].count or 0) + count
                continue
            topics[name] = TopicInfo(name, typ, count, encoding_of_type(typ), fmt)
    except (KeyError, TypeError, ValueError) as exc:
        raise BagError(f'{metafile}: malformed topics_with_message_count ({exc!r})') from None
    return topics


# --------------------------------------------------------------------------- the source
class BagSource:
    """An opened bag: topics, raw messages in time order, decoded streams.

    warnings: problems found so far (count mismatches, recovered files,
    undecodable messages); strict=True turns count mismatches into BagError.
    """

    def __init__(self, path: Path, storage_id: str, topics: Dict[str, TopicInfo],
                 storages: List[StorageFile], info: dict, warnings: List[str],
                 tmpdirs: Optional[list] = None, strict: bool = False,
                 compression_mode: str = ''):
        self.path = path
        self.storage_id = storage_id
        self.topics = topics
        self.metadata = info
        self.warnings = warnings
        self.strict = strict
        self._storages = storages
        self._tmpdirs = tmpdirs or []
        self._compression_mode = compression_mode
        self._store = None
        self._type_choice: Dict[str, str] = {}
        self.undecodable = 0    # sensor messages skipped by read_sensor_streams

    @property
    def incomplete(self) -> bool:
        """Messages the metadata states were not all there or not all usable: a topic's storage or a full
        read disagrees with metadata.yaml's count, or sensor messages were undecodable (so far)."""
        return self.undecodable > 0 or any(
            t.count is not None and any(n is not None and n != t.count for n in (t.stored, t.read))
            for t in self.topics.values())

    # ---- basic facts
    @property
    def message_count(self) -> Optional[int]:
        """Messages stated by the metadata (None if any topic's count is unknown)."""
        counts = [t.count for t in self.topics.values()]
        return None if any(c is None for c in counts) else sum(counts)

    @property
    def start_ns(self) -> Optional[int]:
        """Start time stated by the metadata (ns since the epoch; None when unknown)."""
        try:
            v = int(self.metadata['starting_time']['nanoseconds_since_epoch'])
        except (KeyError, TypeError, ValueError):
            return None
        return None if v >= 2**63 - 1 else v

    @property
    def duration_ns(self) -> Optional[int]:
        """Duration stated by the metadata (ns; None when unknown)."""
        try:
            return int(self.metadata['duration']['nanoseconds'])
        except (KeyError, TypeError, ValueError):
            return None

    def close(self) -> None:
        """Close the storage files and remove the temporary copies (decompressed or recovered files)."""
        for s in self._storages:
            s.close()
        for tmp in self._tmpdirs:
            shutil.rmtree(tmp, ignore_errors=True)
        self._tmpdirs = []

    def __enter__(self) -> 'BagSource':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):  # best effort for forgotten temp copies
        try:
            self.close()
        except Exception:  # noqa: BLE001
            pass

    # ---- raw access
    def iter_raw(self, topics: Optional[Iterable[str]] = None, start_ns: Optional[int] = None,
                 end_ns: Optional[int] = None) -> Iterator[Tuple[str, str, int, bytes]]:
        """Yield (topic, typename, stamp_ns, raw CDR bytes) in time order.

        start_ns inclusive, end_ns exclusive (bag receive time).  After a pass
        over whole topics (no time window) the counts read are compared with
        the metadata: a difference is added to ``warnings`` (BagError when strict).
        """
        wanted = None if topics is None else set(topics)
        if wanted is not None:
            unknown = sorted(wanted - set(self.topics))
            if unknown:
                raise BagError(f'{self.path}: topic(s) not in bag: {", ".join(unknown)}')
        readable = {n for n, t in self.topics.items() if t.serialization_format == 'cdr'}
        wanted = readable if wanted is None else wanted & readable
        counts: Dict[str, int] = {n: 0 for n in wanted}
        decompress = None
        if self._compression_mode == 'message':
            from backports import zstd
            decompress = zstd.decompress

        def keyed(storage: StorageFile):
            for seq, (ts, conn, raw) in enumerate(storage.messages(wanted, start_ns, end_ns)):
                yield ts, seq, conn, raw

        streams = [keyed(s) for s in self._storages]
        merged = heapq.merge(*streams, key=lambda m: m[0]) if len(streams) > 1 else streams[0] if streams else iter(())
        n = 0
        try:
            for ts, _seq, conn, raw in merged:
                if decompress is not None:
                    raw = decompress(raw)
                counts[conn.topic] = counts.get(conn.topic, 0) + 1
                n += 1
                yield conn.topic, conn.msgtype, ts, raw
        except BagError:
            raise
        except Exception as exc:  # noqa: BLE001 - corrupt pages/chunks surface here
            raise BagError(f'{self.path}: corrupt data after {n} messages ({exc})') from None
        if start_ns is None and end_ns is None:
            self._compare_counts(counts)

    def _compare_counts(self, counts: Mapping[str, int]) -> None:
        problems = []
        for name, got in sorted(counts.items()):
            info = self.topics[name]
            info.read = got
            if info.count is not None and info.count != got:
                problems.append(f'{name}: read {got} of {info.count} messages stated by metadata')
        for p in problems:
            if p not in self.warnings:
                self.warnings.append(p)
        if problems and self.strict:
            raise BagError(f'{self.path}: message count mismatch: {"; ".join(problems)}')

    def count_messages(self) -> Dict[str, int]:
        """Read every readable message once; returns {topic: count read}."""
        for _ in self.iter_raw():
            pass
        return {n: t.read for n, t in self.topics.items() if t.read is not None}

    # ---- typed access
    def typestore(self) -> Typestore:
        """Type store with the bag's own message definitions, Jazzy for the rest."""
        if self._store is None:
            self._store = build_typestore(self._storages, self.warnings)
        return self._store

    def deserialize(self, typename: str, raw: bytes) -> object:
        """Deserialize with the bag's embedded definition, falling back to Jazzy's
        when the embedded one does not fit the data (noted in warnings)."""
        typename = normalize_typename(typename)
        stores = [('bag', self.typestore()), ('jazzy', jazzy_typestore())]
        if self._type_choice.get(typename) == 'jazzy':
            stores.reverse()
        errors = []
        for label, store in stores:
            if typename not in store.fielddefs:
                errors.append(f'{label}: unknown type')
                continue
            try:
                msg = store.deserialize_cdr(bytes(raw), typename)
            except Exception as exc:  # noqa: BLE001
                errors.append(f'{label}: {exc}')
                continue
            if label == 'jazzy' and self._type_choice.get(typename) != 'jazzy':
                self._type_choice[typename] = 'jazzy'
                self.warnings.append(f'embedded definition of {typename} does not fit the data; '
                                     'used the Jazzy definition')
            return msg
        raise EncodingError(f'cannot deserialize {typename}: {"; ".join(errors)}')

    # ---- sensor streams
    def sensor_topics(self, mapping: Optional[Mapping[str, str]] = None) -> Dict[str, str]:
        """{sensor: topic} of the accelerometer topics (block or imu encoding)."""
        accel = {n: t for n, t in self.topics.items() if t.encoding in ('block', 'imu')}
        found: Dict[str, str] = {}
        mapping = dict(mapping or {})
        for sensor, topic in mapping.items():
            if topic not in self.topics:
                raise BagError(f'{self.path}: topic {topic} given for sensor {sensor} is not in the bag')
            if topic not in accel:
                raise BagError(f'{self.path}: topic {topic} given for sensor {sensor} has type '
                               f'{self.topics[topic].type}, not PointCloud2 (block) or Imu')
            found[sensor] = topic
        for sensor in SENSORS:
            if sensor in found:
                continue
            if SENSOR_TOPICS[sensor] in accel:
                found[sensor] = SENSOR_TOPICS[sensor]
                continue
            taken = set(found.values())
            cands = [n for n in accel if n not in taken and sensor in n.lower().split('/')]
            if not cands:
                cands = [n for n in accel if n not in taken and sensor in n.lower()]
            if len(cands) == 1:
                found[sensor] = cands[0]
        if not found:
            listing = ', '.join(f'{n} ({t.type})' for n, t in sorted(self.topics.items())) or 'no topics'
            raise BagError(f'{self.path}: no accelerometer topics (PointCloud2 block or Imu named like '
                           f'{", ".join(SENSOR_TOPICS.values())}); bag has {listing}')
        return found

    def read_sensor_streams(self, mapping: Optional[Mapping[str, str]] = None) -> Dict[str, SensorStream]:
        """Decode the accelerometer topics into one SensorStream per sensor.

        Undecodable messages are skipped and counted in ``warnings``
        (BagError when strict); non-increasing sample times are reported. A stream whose
        driver left header.stamp at 0 is stamped from the bag's receive times on a steady
        sample clock (``bag.unstamped``), with a warning.
        """
        chosen = self.sensor_topics(mapping)
        by_topic = {t: s for s, t in chosen.items()}
        enc = {t: self.topics[t].encoding for t in by_topic}
        raws: Dict[str, list] = {t: [] for t in by_topic}
        bad: Dict[str, List[str]] = {t: [] for t in by_topic}
        pieces: Dict[str, List[Tuple[np.ndarray, np.ndarray]]] = {t: [] for t in by_topic}
        frames: Dict[str, List[str]] = {t: [] for t in by_topic}
        restampers = {t: Restamper(enc[t]) for t in by_topic}

        def decode_chunk(topic: str) -> None:
            """Decode the raw messages gathered for ``topic`` and let their bytes go."""
            if enc[topic] == 'imu':
                times, accel, fr = self._decode_imus(raws[topic], bad[topic])
            else:
                times, accel, fr, skipped = decode_blocks_arrays(raws[topic])
                bad[topic] += [reason for _i, reason in skipped]
            raws[topic] = []
            pieces[topic].append((times, accel))
            frames[topic] += [f for f in fr if f not in frames[topic]]

        # decoded in chunks as they are read: the raw bytes of a whole bag are never all held
        for topic, _typ, ts, raw in self.iter_raw(topics=list(by_topic)):
            raws[topic] += restampers[topic](raw, ts)
            if len(raws[topic]) >= DECODE_CHUNK:
                decode_chunk(topic)
        out: Dict[str, SensorStream] = {}
        for topic, sensor in by_topic.items():
            raws[topic] += restampers[topic].flush()
            if raws[topic] or not pieces[topic]:
                decode_chunk(topic)
            times = np.concatenate([t for t, _a in pieces[topic]])
            accel = np.concatenate([a for _t, a in pieces[topic]]).reshape(-1, 3)
            pieces[topic] = []
            fr = frames[topic]
            frame = fr[0] if fr else ''
            if bad[topic]:
                self.undecodable += len(bad[topic])
                msg = f'{topic}: {len(bad[topic])} undecodable message(s) skipped (first: {bad[topic][0]})'
                self.warnings.append(msg)
                if self.strict:
                    raise BagError(f'{self.path}: {msg}')
            if restampers[topic].restamped:
                self.warnings.append(f'{topic}: {restampers[topic].restamped} message(s) without a header stamp '
                                     '(0): stamped from the bag receive times on a steady sample clock, about '
                                     'one transport delay late (bag.unstamped)')
            rate = 0.0
            if len(times) > 1:
                steps = np.diff(times)
                back = int(np.count_nonzero(steps <= 0))
                if back:
                    self.warnings.append(f'{topic}: {back} non-increasing sample time step(s) '
                                         '(out-of-order or duplicate stamps)')
                pos = steps[steps > 0]
                if len(pos):
                    rate = 1e9 / float(np.median(pos))
            out[sensor] = SensorStream(sensor, frame, times, accel, rate)
        return out

    @staticmethod
    def _decode_imus(raws: List[bytes], bad: List[str]):
        try:
            return decode_imu_arrays(raws)
        except EncodingError:
            good, times, accs, frames = [], [], [], []
            for r in raws:
                try:
                    t, a, f = decode_imu_arrays([r])
                except EncodingError as exc:
                    bad.append(str(exc))
                    continue
                times.append(t)
                accs.append(a)
                frames += [x for x in f if x not in frames]
                good.append(r)
            if not times:
                return np.zeros(0, np.int64), np.zeros((0, 3)), []
            return np.concatenate(times), np.concatenate(accs), frames

    def read_truth(self, topic: str = TRUTH_TOPIC) -> List[dict]:
        """The simulator's truth records (JSON strings), in time order; [] when absent."""
        if topic not in self.topics:
            return []
        records = []
        bad = 0
        for _t, _typ, _ts, raw in self.iter_raw(topics=[topic]):
            try:
                rec = json.loads(decode_string(raw))
            except (EncodingError, ValueError):
                bad += 1
                continue
            if isinstance(rec, dict):
                records.append(rec)
            else:
                bad += 1
        if bad:
            self.warnings.append(f'{topic}: {bad} message(s) are not JSON objects and were skipped')
        return records


# --------------------------------------------------------------------------- opening
def _open_bag_dir(path: Path, recover: bool, tmpdirs: list, warnings: List[str]):
    """Open one rosbag2 directory: (storage_id, topics, storages, info, compression_mode)."""
    info = _load_metadata(path)
    metafile = path / 'metadata.yaml'
    storage_id = str(info['storage_identifier'])
    if storage_id not in ('sqlite3', 'mcap'):
        raise BagError(f'{path}: storage {storage_id!r} not supported (sqlite3 or mcap)')
    topics = _topics_from_metadata(info, metafile)
    odd = sorted({t.serialization_format for t in topics.values()} - {'cdr'})
    if odd:
        bad = [n for n, t in topics.items() if t.serialization_format != 'cdr']
        if len(bad) == len(topics):
            raise BagError(f'{path}: unknown serialization format {", ".join(map(repr, odd))} '
                           f'(only cdr can be read) on every topic')
        warnings.append(f'topics {", ".join(bad)} use serialization format {", ".join(odd)}: not readable')
    mode = str(info.get('compression_mode', '') or '').lower()
    mode = '' if mode == 'none' else mode
    fmt = str(info.get('compression_format', '') or '')
    if mode and fmt != 'zstd':
        raise BagError(f'{path}: compression format {fmt!r} not supported (zstd only)')
    files = [path / PurePath(str(x)).name for x in (info['relative_file_paths'] or [])]
    if not files:
        raise BagError(f'{path}: metadata.yaml lists no storage files')
    missing = [f.name for f in files if not f.exists()]
    if missing:
        raise BagError(f'{path}: storage file(s) listed in metadata.yaml are missing: {", ".join(missing)}')
    storages = []
    for f in files:
        if mode == 'file':
            tmp = Path(tempfile.mkdtemp(prefix='racket_impact_bag_'))
            tmpdirs.append(tmp)
            from backports import zstd
            plain = tmp / f.stem
            try:
                with f.open('rb') as src, zstd.open(src, 'rb') as zin, plain.open('wb') as dst:
                    shutil.copyfileobj(zin, dst)
            except Exception as exc:  # noqa: BLE001
                raise BagError(f'{f}: cannot decompress ({exc})') from None
            f = plain
        if storage_id == 'sqlite3':
            storages.append(open_sqlite(f, tmpdirs, warnings))
        else:
            storages.append(open_mcap(f, recover, warnings))
    _check_stored(topics, storages, warnings, path)
    return storage_id, topics, storages, info, ('message' if mode == 'message' else '')


def _check_stored(topics: Dict[str, TopicInfo], storages: List[StorageFile], warnings: List[str], path: Path) -> None:
    stored: Dict[str, int] = {}
    for s in storages:
        for c in s.conns:
            stored[c.topic] = stored.get(c.topic, 0) + s.stored_count(c)
            if c.topic not in topics:
                topics[c.topic] = TopicInfo(c.topic, c.msgtype, None, encoding_of_type(c.msgtype))
                warnings.append(f'{c.topic}: in the storage file but not in metadata.yaml')
    for name, t in topics.items():
        if t.serialization_format != 'cdr':
            continue
        t.stored = stored.get(name, 0)
        if t.count is not None and t.stored != t.count:
            warnings.append(f'{name}: storage holds {t.stored} messages, metadata states {t.count}')


def open_bag(path: Union[str, Path], *, strict: bool = False, recover: bool = False,
             allow_empty: bool = False) -> BagSource:
    """Open a rosbag2 bag directory (sqlite3 or mcap, one or several files).

    A bag whose storage holds no message is refused (BagError) unless
    allow_empty=True.

    A directory of recorder segments (``segment_0000`` ...) is opened with
    :func:`read_segments`.  recover=True also reads mcap files without a
    valid footer (a writer killed before close) by scanning them.
    """
    p = Path(path)
    if not p.exists():
        raise BagError(f'{p}: no such bag (path does not exist)')
    if p.is_file():
        if (p.parent / 'metadata.yaml').exists():
            p = p.parent
        else:
            raise BagError(f'{p}: not a rosbag2 bag directory (no metadata.yaml beside it)')
    if not (p / 'metadata.yaml').exists():
        if any(x.is_dir() and x.name.startswith(SEGMENT_PREFIX) for x in p.iterdir()):
            return read_segments(p, strict=strict, allow_empty=allow_empty)
        raise BagError(f'{p}: missing metadata.yaml (not a rosbag2 bag, or its recorder never closed it)')
    warnings: List[str] = []
    tmpdirs: list = []
    try:
        storage_id, topics, storages, info, cmode = _open_bag_dir(p, recover, tmpdirs, warnings)
    except BaseException:
        for t in tmpdirs:
            shutil.rmtree(t, ignore_errors=True)
        raise
    src = BagSource(p, storage_id, topics, storages, info, warnings, tmpdirs, strict, cmode)
    if not allow_empty and not any(t.stored for t in topics.values()):
        src.close()
        stated = src.message_count
        raise BagError(f'{p}: empty bag: the storage holds no messages' +
                       (f' while metadata.yaml states {stated}' if stated else ''))
    if strict and any('metadata states' in w for w in warnings):
        src.close()
        raise BagError(f'{p}: message count mismatch: {"; ".join(w for w in warnings if "metadata states" in w)}')
    return src


def _open_unclosed_segment(seg: Path, tmpdirs: list, warnings: List[str]):
    """The segment the recorder had open when it stopped (no metadata.yaml): its mcap files
    scanned up to the broken tail, its sqlite3 files recovered to the last commit. Returns
    (storage id, topics found in the files, storage files), or None without a storage file."""
    files = sorted(seg.glob('*.mcap')) + sorted(seg.glob('*.db3'))
    if not files:
        warnings.append(f'{seg.name}: open segment without a storage file')
        return None
    storages = []
    for f in files:
        try:
            storages.append(open_mcap(f, True, warnings) if f.suffix == '.mcap' else open_sqlite(f, tmpdirs, warnings))
        except BagError as exc:
            warnings.append(f'{seg.name}: open segment unreadable ({exc})')
    topics: Dict[str, TopicInfo] = {}
    for storage in storages:
        for c in storage.conns:
            topics.setdefault(c.topic, TopicInfo(c.topic, c.msgtype, None, encoding_of_type(c.msgtype)))
    _check_stored(topics, storages, [], seg)
    warnings.append(f'{seg.name}: no metadata.yaml (open when the recorder stopped); '
                    f'read {sum((t.stored or 0) for t in topics.values())} messages from what was on disk')
    return ('mcap' if files[0].suffix == '.mcap' else 'sqlite3'), topics, storages


def _merge_topics(topics: Dict[str, TopicInfo], more: Mapping[str, TopicInfo]) -> None:
    """Add one segment's topics to ``topics``: counts add up (unknown if either is), stored too."""
    for name, t in more.items():
        if name not in topics:
            topics[name] = TopicInfo(name, t.type, t.count, t.encoding, t.serialization_format, t.stored, None)
        else:
            cur = topics[name]
            cur.count = None if cur.count is None or t.count is None else cur.count + t.count
            cur.stored = (cur.stored or 0) + (t.stored or 0)


def read_segments(directory: Union[str, Path], *, strict: bool = False, allow_empty: bool = True) -> BagSource:
    """Merge the segments ``segment_NNNN`` of a SegmentedRecorder directory.

    Closed segments (with metadata.yaml) are read normally; a segment without
    metadata.yaml (the one open when the recorder stopped) is attempted: its
    mcap file is scanned up to the broken tail, its sqlite3 file recovered to
    the last commit.  What could not be read is listed in ``warnings``.
    """
    d = Path(directory)
    if not d.is_dir():
        raise BagError(f'{d}: no such segment directory')
    segs = sorted(x for x in d.iterdir() if x.is_dir() and x.name.startswith(SEGMENT_PREFIX))
    if not segs:
        raise BagError(f'{d}: no {SEGMENT_PREFIX}NNNN directories')
    warnings: List[str] = []
    tmpdirs: list = []
    storages: List[StorageFile] = []
    topics: Dict[str, TopicInfo] = {}
    storage_id = ''
    start = None
    end = None
    try:
        for seg in segs:
            if (seg / 'metadata.yaml').exists():
                try:
                    sid, ts, st, info, _ = _open_bag_dir(seg, False, tmpdirs, warnings)
                except BagError as exc:
                    warnings.append(f'{seg.name}: skipped ({exc})')
                    continue
                try:
                    s0 = int(info['starting_time']['nanoseconds_since_epoch'])
                    dur = int(info['duration']['nanoseconds'])
                    if int(info.get('message_count', 0)):
                        start = s0 if start is None else min(start, s0)
                        end = s0 + dur if end is None else max(end, s0 + dur)
                except (KeyError, TypeError, ValueError):
                    pass
            else:
                opened = _open_unclosed_segment(seg, tmpdirs, warnings)
                if opened is None:
                    continue
                sid, ts, st = opened
            storage_id = storage_id or sid
            storages += st
            _merge_topics(topics, ts)
    except BaseException:
        for s in storages:
            s.close()
        for t in tmpdirs:
            shutil.rmtree(t, ignore_errors=True)
        raise
    info = {'storage_identifier': storage_id, 'segments': [s.name for s in segs]}
    if start is not None:
        info['starting_time'] = {'nanoseconds_since_epoch': start}
        info['duration'] = {'nanoseconds': end - start}
    src = BagSource(d, storage_id, topics, storages, info, warnings, tmpdirs, strict)
    if not allow_empty and not any(t.stored for t in topics.values()):
        src.close()
        raise BagError(f'{d}: empty recording: no segment holds a readable message')
    return src
