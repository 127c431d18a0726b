"""The storage files of a rosbag2 bag: sqlite3 (a pending write-ahead log or hot journal
recovered on a copy) and mcap (read through rosbags, or, without a valid summary or
footer, scanned record by record up to a broken tail). Used by
``racket_impact_ros.bag.reader``; every failure is a one-line :class:`BagError`."""
from __future__ import annotations

import shutil
import sqlite3
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Dict, Iterable, Iterator, List, Optional, Tuple, Union

from racket_impact_ros.bag.encodings import normalize_typename

if TYPE_CHECKING:
    from rosbags.interfaces import Connection
    from rosbags.rosbag2.storage_mcap import McapReader
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader

MCAP_MAGIC = b'\x89MCAP0\r\n'


class BagError(Exception):
    """A bag cannot be read (or not completely): one line for the user."""


@dataclass
class StorageConnection:
    id: int
    topic: str
    msgtype: str
    msgdef_format: str      # 'msg', 'idl' or ''
    msgdef: str
    native: object = None   # the rosbags Connection, when there is one


class StorageFile:
    """One storage file, opened through rosbags' storage readers (or scanned)."""

    def __init__(self, label: str, reader: Optional[Union[Sqlite3Reader, McapReader]], conns: List[StorageConnection],
                 scanned: Optional[List[Tuple[int, int, bytes]]] = None):
        self.label = label
        self.reader = reader
        self.conns = conns
        self._scanned = scanned      # [(ts, conn_id, raw)] for tolerant scans

    def messages(self, topics: Optional[set], start: Optional[int],
                 stop: Optional[int]) -> Iterator[Tuple[int, StorageConnection, bytes]]:
        """Yield (receive time ns, connection, raw CDR bytes) of the connections on ``topics`` (None: all),
        receive time in [start, stop) ns (None: unbounded), in the storage's order."""
        conns = [c for c in self.conns if topics is None or c.topic in topics]
        if not conns:
            return
        if self._scanned is not None:
            ids = {c.id: c for c in conns}
            for ts, cid, raw in self._scanned:
                if cid in ids and (start is None or ts >= start) and (stop is None or ts < stop):
                    yield ts, ids[cid], raw
            return
        bymap = {id(c.native): c for c in conns}
        for native, ts, raw in self.reader.messages([c.native for c in conns], start, stop):
            yield ts, bymap[id(native)], raw

    def stored_count(self, conn: StorageConnection) -> int:
        """Messages of ``conn`` the file holds (its index's count, or those a scan recovered)."""
        n = getattr(conn.native, 'msgcount', None)
        if n is None and self._scanned is not None:
            n = sum(1 for m in self._scanned if m[1] == conn.id)
        return int(n or 0)

    def close(self) -> None:
        """Close the storage reader (errors while closing are ignored); closing twice is harmless."""
        if self.reader is not None:
            try:
                self.reader.close()
            except Exception:  # noqa: BLE001 - closing a broken file must not mask the real error
                pass
            self.reader = None


def wrap_connections(native_conns: Iterable[Connection]) -> List[StorageConnection]:
    """StorageConnections of rosbags' connections (type names normalised, definition format 'msg', 'idl'
    or '')."""
    from rosbags.interfaces import MessageDefinitionFormat as F
    out = []
    for c in native_conns:
        fmt = {F.MSG: 'msg', F.IDL: 'idl'}.get(c.msgdef.format, '')
        out.append(StorageConnection(c.id, c.topic, normalize_typename(c.msgtype), fmt, c.msgdef.data, c))
    return out


# --------------------------------------------------------------------------- storage opening
def recover_sqlite_copy(db: Path, tmpdir: Path) -> Path:
    """Copy a db3 with its WAL / hot journal and let sqlite recover the copy."""
    dst = tmpdir / db.name
    shutil.copy2(db, dst)
    for suffix in ('-wal', '-journal'):
        side = db.with_name(db.name + suffix)
        if side.exists():
            shutil.copy2(side, dst.with_name(dst.name + suffix))
    con = sqlite3.connect(str(dst))
    try:
        con.execute('SELECT count(*) FROM sqlite_master').fetchall()   # replays WAL / rolls back journal
        con.execute('PRAGMA wal_checkpoint(TRUNCATE)').fetchall()
        con.execute('PRAGMA journal_mode=DELETE').fetchall()
    finally:
        con.close()
    return dst


def open_sqlite(path: Path, tmpdirs: list, warnings: List[str]) -> StorageFile:
    """Open a db3 file; one with a pending WAL or hot journal is read from a recovered copy in a new
    temporary directory (appended to ``tmpdirs``, noted in ``warnings``)."""
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader
    pending = [s for s in ('-wal', '-journal')
               if path.with_name(path.name + s).exists() and path.with_name(path.name + s).stat().st_size > 0]
    target = path
    if pending:
        tmp = Path(tempfile.mkdtemp(prefix='racket_impact_bag_'))
        tmpdirs.append(tmp)
        try:
            target = recover_sqlite_copy(path, tmp)
        except sqlite3.DatabaseError as exc:
            raise BagError(f'{path}: corrupt or truncated sqlite3 database ({exc})') from None
        kind = 'write-ahead log' if '-wal' in pending else 'hot rollback journal'
        warnings.append(f'{path.name} has a pending {kind} (bag still being written, or its recorder '
                        'stopped abruptly): read a recovered copy, committed messages only')
    if path.stat().st_size == 0:
        raise BagError(f'{path}: storage file is empty (truncated bag)')
    reader = Sqlite3Reader(target)
    try:
        reader.open()
    except Exception as exc:  # noqa: BLE001 - ReaderError, apsw errors
        text = str(exc).replace(str(target), path.name)
        raise BagError(f'{path}: corrupt or truncated sqlite3 database ({text})') from None
    return StorageFile(path.name, reader, wrap_connections(reader.connections))


def open_mcap(path: Path, recover: bool, warnings: List[str]) -> StorageFile:
    """Open an mcap file; with ``recover`` one rosbags cannot open is scanned up to its broken tail
    (noted in ``warnings``), without it that is a BagError."""
    from rosbags.rosbag2.storage_mcap import McapReader
    if path.stat().st_size == 0:
        raise BagError(f'{path}: storage file is empty (truncated bag)')
    reader = McapReader(path)
    try:
        reader.open()
        return StorageFile(path.name, reader, wrap_connections(reader.connections))
    except Exception as exc:  # noqa: BLE001
        reason = str(exc)
    if not recover:
        raise BagError(f'{path}: corrupt or truncated mcap file ({reason})')
    conns, msgs, tail = scan_mcap(path)
    warnings.append(f'{path.name}: {reason.rstrip(".")}; recovered {len(msgs)} messages by scanning'
                    + (f' ({tail})' if tail else ''))
    return StorageFile(path.name, None, conns, msgs)


def scan_mcap(path: Path) -> Tuple[List[StorageConnection], list, str]:
    """Tolerant sequential scan of an MCAP file without (valid) summary/footer.

    Reads schema, channel and message records, inside uncompressed or zstd/lz4
    chunks too, and stops at the first truncated or malformed record.  Returns
    (connections, [(ts, conn_id, raw)] sorted by time, description of the tail).
    """
    data = path.read_bytes()
    if data[:8] != MCAP_MAGIC:
        raise BagError(f'{path}: not an mcap file (bad magic)')
    schemas: Dict[int, Tuple[str, str, str]] = {}
    conns: Dict[int, StorageConnection] = {}
    msgs: list = []
    tail = ''

    def records(buf: bytes, pos: int, end: int, in_chunk: bool):
        nonlocal tail
        while pos < end:
            if pos + 9 > end:
                tail = f'broken tail of {end - pos} bytes ignored'
                return
            op = buf[pos]
            size = int.from_bytes(buf[pos + 1:pos + 9], 'little')
            body = pos + 9
            if body + size > end:
                tail = f'truncated record at byte {pos} ignored'
                return
            yield op, buf[body:body + size]
            pos = body + size
            if op == 0x02 and not in_chunk:     # footer
                return

    def read_str(b: bytes, p: int) -> Tuple[str, int]:
        n = int.from_bytes(b[p:p + 4], 'little')
        return b[p + 4:p + 4 + n].decode('utf-8', errors='replace'), p + 4 + n

    def handle(op: int, rec: bytes):
        if op == 0x03:
            sid = int.from_bytes(rec[0:2], 'little')
            name, p = read_str(rec, 2)
            enc, p = read_str(rec, p)
            n = int.from_bytes(rec[p:p + 4], 'little')
            schemas[sid] = (name, enc, rec[p + 4:p + 4 + n].decode('utf-8', errors='replace'))
        elif op == 0x04:
            cid = int.from_bytes(rec[0:2], 'little')
            sid = int.from_bytes(rec[2:4], 'little')
            topic, p = read_str(rec, 4)
            name, enc, text = schemas.get(sid, ('', '', ''))
            conns[cid] = StorageConnection(cid, topic, normalize_typename(name),
                               {'ros2msg': 'msg', 'ros2idl': 'idl'}.get(enc, ''), text)
        elif op == 0x05:
            cid = int.from_bytes(rec[0:2], 'little')
            ts = int.from_bytes(rec[6:14], 'little')
            msgs.append((ts, cid, bytes(rec[22:])))

    try:
        for op, rec in records(data, 8, len(data), False):
            if op == 0x06:
                comp, p = read_str(rec, 28)
                csize = int.from_bytes(rec[p:p + 8], 'little')
                payload = rec[p + 8:p + 8 + csize]
                if comp == 'zstd':
                    from backports import zstd
                    payload = zstd.decompress(payload)
                elif comp == 'lz4':
                    import lz4.frame
                    payload = lz4.frame.decompress(payload)
                elif comp:
                    tail = f'chunk compression {comp!r} not supported; stopped there'
                    break
                for iop, irec in records(payload, 0, len(payload), True):
                    handle(iop, irec)
            else:
                handle(op, rec)
    except Exception as exc:  # noqa: BLE001 - malformed record inside the data
        tail = f'malformed record ignored ({exc})'
    known = [m for m in msgs if m[1] in conns]
    known.sort(key=lambda m: m[0])
    return list(conns.values()), known, tail
